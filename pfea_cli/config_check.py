"""What a loaded config must satisfy beyond its types: every number in its range, related
settings in order, the file readable as UTF-8 TOML. Each violation is one ConfigError line that
names the key and what it must be ("arm.max_speed must be > 0 (m/s), got 0.0"), like an unknown
key, instead of a ZeroDivisionError deep in the simulator.

The defaults stay in config.py; this module only knows the limits (tests/unit/test_config.py
checks that every numeric setting has one and that the defaults lie inside them).
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path
from typing import Any


class ConfigError(ValueError):
    """A config file is unreadable, names a key pfea does not know, or a value out of range."""


RANGES: dict[str, str] = {
    "sim.time_step_s": "> 0, <= 0.1",
    "gui.width": ">= 160, <= 7680",
    "gui.height": ">= 120, <= 4320",
    "gui.fps": "> 0, <= 240",
    "gui.pace": ">= 0, <= 100",
    "gui.distance_m": "> 0, <= 10",
    "gui.yaw_deg": ">= -360, <= 360",
    "gui.pitch_deg": ">= -90, <= 90",
    "record.fps": "> 0, <= 120",
    "record.width": ">= 16, <= 7680",
    "record.height": ">= 16, <= 4320",
    "record.hold_s": ">= 0, <= 60",
    "sim.solver_iterations": ">= 1, <= 10000",
    "sim.settle_steps": ">= 0, <= 100000",
    "camera.width": ">= 16, <= 8192",
    "camera.height": ">= 16, <= 8192",
    "camera.fx": "> 0",
    "camera.fy": "> 0",
    "camera.cx": ">= 0",
    "camera.cy": ">= 0",
    "camera.near_m": "> 0",
    "camera.far_m": "> 0",
    "arm.max_speed": "> 0, <= 10",
    "arm.max_joint_speed": "> 0, <= 30",
    "arm.approach_height_m": ">= 0, <= 1",
    "arm.ik_tolerance_m": "> 0, <= 0.05",
    "jaka.command_port": ">= 1, <= 65535",
    "jaka.state_port": ">= 1, <= 65535",
    "jaka.timeout_s": "> 0",
    "jaka.connect_timeout_s": "> 0",
    "jaka.move_timeout_s": "> 0",
    "jaka.poll_interval_s": "> 0, <= 10",
    "jaka.inpos_tolerance_m": "> 0, <= 0.05",
    "jaka.linear_accel": "> 0",
    "jaka.joint_accel": "> 0",
    "jaka.tool_yaw_offset_deg": ">= -360, <= 360",
    "jaka.power_on_timeout_s": "> 0",
    "jaka.gripper_output_index": ">= 0",
    "jaka.gripper_output_type": ">= 0, <= 1",
    "jaka.gripper_close_value": ">= 0, <= 1",
    "jaka.gripper_settle_s": ">= 0",
    "jaka.gripper_sense_input": ">= -1",
    "perception.min_pixels": ">= 1",
    "perception.score_threshold": ">= 0, <= 1",
    "perception.nms_iou": ">= 0, <= 1",
    "perception.ambiguity_ratio": ">= 0, <= 1",
    "perception.clip_min_score": ">= -1, <= 1",
    "perception.min_height_m": ">= 0",
    "perception.max_height_m": "> 0",
    "perception.plane_tolerance_m": "> 0",
    "perception.depth_jump_m": "> 0",
    "perception.robot_radius_m": ">= 0",
    "agent.max_attempts": ">= 1, <= 100",
    "agent.near_miss_max_ratio": ">= 0, <= 1",
    "agent.still_thinking_s": ">= 0",
    "llm.timeout_s": "> 0",
    "llm.deadline_s": "> 0",
    "llm.max_reply_tokens": ">= 16, <= 32768",
    "llm.max_retries": ">= 0, <= 100",
    "llm.backoff_s": ">= 0",
    "llm.temperature": ">= 0, <= 2",
    "audio.rate": ">= 8000, <= 192000",
    "audio.chunk_s": "> 0, <= 1",
    "audio.calibration_s": "> 0",
    "audio.silence_end_s": "> 0",
    "audio.threshold_margin_db": ">= 0",
    "audio.threshold_floor_dbfs": "<= 0",
    "audio.pre_roll_s": ">= 0",
    "audio.min_utterance_s": ">= 0",
    "audio.max_utterance_s": "> 0",
    "audio.recalibrate_after_s": "> 0",
    "audio.echo_tail_s": ">= 0",
    "asr.timeout_s": "> 0",
    "asr.window_s": ">= 1, <= 30",
    "asr.tokens_per_s": "> 0, <= 100",
    "audio.release_db": ">= 0, <= 40",
    "audio.unvoiced_tail_s": ">= 0, <= 5",
    "audio.resume_margin_db": ">= 0, <= 40",
    "audio.resume_s": ">= 0, <= 5",
    "audio.vad_threshold": ">= 0, <= 1",
    "audio.vad_margin_db": ">= 0, <= 40",
    "audio.speculate_after_s": ">= 0, <= 10",
    "audio.stop_check_after_s": ">= 0, <= 5",
    "audio.stop_check_max_s": ">= 0, <= 10",
    "audio.echo_margin_db": ">= 0, <= 60",
    "asr.beam_size": ">= 1, <= 100",
    "asr.drop_no_speech_prob": ">= 0, <= 1",
    "asr.drop_logprob": "<= 0",
    "asr.drop_compression_ratio": "> 0",
    "asr.confirm_logprob": "<= 0",
    "asr.threads": ">= 0",
    "tts.gap_s": ">= 0",
    "tts.timeout_s": "> 0",
    "tts.variation": ">= 0, <= 2",
    "daemon.scene": ">= 1",
    "daemon.socket_timeout_s": "> 0",
    "daemon.ask_timeout_s": "> 0",
    "bench.trials": ">= 1",
    "bench.workers": ">= 0",
    "bench.max_concurrent_llm": ">= 1",
    "bench.episode_timeout_s": "> 0",
}
"""'section.key' -> the conditions its value must meet, comma-separated, all of them."""

ORDERED: tuple[tuple[str, str, str], ...] = (
    ("camera.near_m", "<", "camera.far_m"),
    ("perception.min_height_m", "<", "perception.max_height_m"),
    ("audio.min_utterance_s", "<=", "audio.max_utterance_s"),
)
"""Pairs of settings that must keep their order (each is in RANGES too)."""

UNBOUNDED = frozenset({"daemon.seed"})
"""Numeric settings any integer is right for."""

_OPS = {
    ">": lambda a, b: a > b,
    ">=": lambda a, b: a >= b,
    "<": lambda a, b: a < b,
    "<=": lambda a, b: a <= b,
}
_CONDITION = re.compile(r"^(>=|<=|>|<)\s*(-?[0-9.]+)$")


def conditions(text: str) -> list[tuple[str, float]]:
    """'> 0, <= 1' -> [('>', 0.0), ('<=', 1.0)]."""
    out = []
    for part in text.split(","):
        match = _CONDITION.match(part.strip())
        if match is None:
            raise ValueError(f"bad range condition {part!r} in {text!r}")
        out.append((match.group(1), float(match.group(2))))
    return out


def check(section: str, settings: Any) -> Any:
    """`settings` (one section's dataclass) when every value is finite and in range; else
    ConfigError naming the first key that is not."""
    for f in dataclasses.fields(settings):
        key, value = f"{section}.{f.name}", getattr(settings, f.name)
        items = value if isinstance(value, tuple) else (value,)
        if any(isinstance(v, float) and not math.isfinite(v) for v in items):
            raise ConfigError(f"{key} must be a finite number, got {value!r}")
        if key not in RANGES or isinstance(value, bool):
            continue
        for op, bound in conditions(RANGES[key]):
            if not _OPS[op](value, bound):
                wanted = " and ".join(p.strip() for p in RANGES[key].split(","))
                raise ConfigError(f"{key} must be {wanted}, got {value!r}")
    for low, op, high in ORDERED:
        (s1, k1), (_, k2) = low.split("."), high.split(".")
        if s1 == section and not _OPS[op](getattr(settings, k1), getattr(settings, k2)):
            raise ConfigError(
                f"{low} must be {op} {high}, got {getattr(settings, k1)!r} and "
                f"{getattr(settings, k2)!r}"
            )
    if section == "arm":
        lo, hi = settings.workspace_min, settings.workspace_max
        if not all(a < b for a, b in zip(lo, hi)):
            raise ConfigError(
                f"arm.workspace_min must be below arm.workspace_max on every axis, got "
                f"{list(lo)} and {list(hi)}"
            )
    return settings


def unreadable(path: Path, exc: BaseException) -> str:
    """One line for a config file that cannot be read or parsed, naming the fix."""
    if isinstance(exc, UnicodeDecodeError):
        return f"{path}: not UTF-8 text (byte {exc.start}); save the file as UTF-8"
    if isinstance(exc, RecursionError):
        return f"{path}: values are nested too deeply to read; flatten the lists or tables"
    if isinstance(exc, OSError):
        return f"{path}: cannot read it ({exc.strerror or exc}); check the path and permissions"
    text = " ".join(str(exc).split())
    if "digits" in text and "limit" in text:  # int("1" * 5000) inside tomllib
        return f"{path}: a number has more than 4,300 digits; write a smaller one"
    return f"{path}: {text[:200]}"
