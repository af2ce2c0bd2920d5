"""Config values: the file in use and every value that is out of range, one line each with the
key to set. config.py checks types and names; these are the ranges a value must lie in to work."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pfea_cli.config_toml import toml_value
from pfea_cli.doctor.report import Check, Context, fail, ok
from pfea_cli.robots.jaka import MOTIONS as JAKA_MOTIONS
from pfea_cli.speech.asr import ENGINES

AREA = "config"
BRAINS = ("rules", "openai")
"""The brains rigs/session.py builds (a test keeps the two equal; importing it loads PyBullet)."""
PERCEPTION_ENGINES = ("sim-mask", "tabletop-seg", "owlv2", "owl-vit", "clip")
"""sim-mask and perception/engines.py's FRAME_ENGINES (a test keeps them equal; importing it
loads transformers' tables)."""
ASR_ENGINES = tuple(ENGINES)


@dataclass(frozen=True)
class Rule:
    section: str
    key: str
    holds: Callable[[Any], bool]
    """Given the section's settings object."""
    fix: str
    """What to set, after '[section] key ': '= 16000', 'to a value in (0, 0.5]' ..."""


def _in(
    lo: float, hi: float, lo_open: bool = False, hi_open: bool = False
) -> Callable[[Any], bool]:
    def holds(v: float) -> bool:
        above = v > lo if lo_open else v >= lo
        below = v < hi if hi_open else v <= hi
        return math.isfinite(v) and above and below

    return holds


def _range(
    section: str,
    key: str,
    lo: float,
    hi: float,
    lo_open: bool = False,
    hi_open: bool = False,
    unit: str = "",
) -> Rule:
    test = _in(lo, hi, lo_open, hi_open)
    span = f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
    return Rule(
        section,
        key,
        lambda s: test(getattr(s, key)),
        f"to a value in {span}" + (f" {unit}" if unit else ""),
    )


def _one_of(section: str, key: str, known: tuple[str, ...]) -> Rule:
    return Rule(
        section,
        key,
        lambda s: getattr(s, key) in known,
        "to one of: " + ", ".join(f'"{k}"' for k in known),
    )


def _positive(section: str, key: str, unit: str = "s") -> Rule:
    return _range(section, key, 0.0, math.inf, lo_open=True, unit=unit)


def _box(s: Any) -> bool:
    return all(a < b for a, b in zip(s.workspace_min, s.workspace_max))


def _home_inside(s: Any) -> bool:
    return all(a <= h <= b for a, h, b in zip(s.workspace_min, s.home, s.workspace_max))


def _look_at_ok(c: Any) -> bool:
    z = [t - e for t, e in zip(c.target, c.eye)]
    n = math.sqrt(sum(v * v for v in z))
    if n < 1e-6:
        return False
    cross = (
        z[1] * c.up[2] - z[2] * c.up[1],
        z[2] * c.up[0] - z[0] * c.up[2],
        z[0] * c.up[1] - z[1] * c.up[0],
    )
    return math.sqrt(sum(v * v for v in cross)) > 1e-9


RULES: tuple[Rule, ...] = (
    _range("sim", "time_step_s", 0.0, 0.02, lo_open=True, unit="s"),
    _range("sim", "solver_iterations", 1, 10_000),
    _range("camera", "width", 1, 10_000),
    _range("camera", "height", 1, 10_000),
    _positive("camera", "fx", "px"),
    _positive("camera", "fy", "px"),
    Rule("camera", "cx", lambda c: 0 < c.cx < c.width, "to a pixel inside [camera] width"),
    Rule("camera", "cy", lambda c: 0 < c.cy < c.height, "to a pixel inside [camera] height"),
    Rule("camera", "near_m", lambda c: 0 < c.near_m < c.far_m, "to a value in (0, far_m) m"),
    Rule("camera", "up", _look_at_ok, "to a direction not along target - eye (and eye != target)"),
    _one_of("arm", "kind", ("sim", "jaka")),
    Rule("arm", "workspace_max", _box, "above [arm] workspace_min on every axis"),
    Rule("arm", "home", _home_inside, "to a point inside [arm] workspace_min .. workspace_max"),
    _range("arm", "max_speed", 0.0, 2.0, lo_open=True, unit="m/s"),
    _range("arm", "max_joint_speed", 0.0, 2 * math.pi, lo_open=True, unit="rad/s"),
    _range("arm", "approach_height_m", 0.0, 0.5, lo_open=True, unit="m"),
    _range("arm", "ik_tolerance_m", 0.0, 0.01, lo_open=True, unit="m"),
    Rule("jaka", "host", lambda j: bool(j.host.strip()), "to the controller's IP address"),
    _range("jaka", "command_port", 1, 65535),
    _range("jaka", "state_port", 1, 65535),
    Rule("jaka", "state_port", lambda j: j.state_port != j.command_port, "unlike command_port"),
    _positive("jaka", "timeout_s"),
    _positive("jaka", "connect_timeout_s"),
    _positive("jaka", "move_timeout_s"),
    _range("jaka", "poll_interval_s", 0.0, 1.0, lo_open=True, unit="s"),
    _range("jaka", "inpos_tolerance_m", 0.0, 0.02, lo_open=True, unit="m"),
    _one_of("jaka", "motion", JAKA_MOTIONS),
    _positive("jaka", "linear_accel", "m/s^2"),
    _positive("jaka", "joint_accel", "rad/s^2"),
    _positive("jaka", "power_on_timeout_s"),
    Rule(
        "jaka",
        "gripper_output_type",
        lambda j: j.gripper_output_type in (0, 1),
        "to 0 (cabinet) or 1 (tool)",
    ),
    Rule("jaka", "gripper_close_value", lambda j: j.gripper_close_value in (0, 1), "to 0 or 1"),
    _range("jaka", "gripper_output_index", 0, 64),
    _range("jaka", "gripper_sense_input", -1, 64),
    _one_of("perception", "engine", PERCEPTION_ENGINES),
    _range("perception", "min_pixels", 1, 1_000_000),
    _range("perception", "score_threshold", 0.0, 1.0),
    _range("perception", "nms_iou", 0.0, 1.0),
    _range("perception", "ambiguity_ratio", 0.0, 1.0),
    _range("perception", "clip_min_score", -1.0, 1.0),
    Rule(
        "perception",
        "max_height_m",
        lambda p: 0 <= p.min_height_m < p.max_height_m,
        "above [perception] min_height_m (>= 0)",
    ),
    _positive("perception", "plane_tolerance_m", "m"),
    _positive("perception", "depth_jump_m", "m"),
    _one_of("agent", "brain", BRAINS),
    _range("agent", "max_attempts", 1, 100),
    _one_of("agent", "fallback", ("", *BRAINS)),
    _range("agent", "near_miss_max_ratio", 0.0, 1.0, hi_open=True),
    Rule(
        "agent",
        "prompts_dir",
        lambda a: not a.prompts_dir or Path(a.prompts_dir).is_dir(),
        'to a directory that exists (or "" for the prompts pfea ships)',
    ),
    Rule(
        "llm",
        "base_url",
        lambda s: s.base_url.startswith(("http://", "https://")),
        "to an http:// or https:// URL",
    ),
    Rule("llm", "model", lambda s: bool(s.model.strip()), "to the endpoint's model name"),
    _positive("llm", "timeout_s"),
    _range("llm", "max_retries", 0, 20),
    _range("llm", "backoff_s", 0.0, 60.0, unit="s"),
    _range("llm", "temperature", 0.0, 2.0),
    Rule("audio", "rate", lambda a: a.rate == 16000, "= 16000 (both ASR engines take 16 kHz)"),
    _range("audio", "chunk_s", 0.0, 0.5, lo_open=True, unit="s"),
    _range("audio", "calibration_s", 0.0, 10.0, lo_open=True, unit="s"),
    _range("audio", "silence_end_s", 0.0, 10.0, lo_open=True, unit="s"),
    _range("audio", "threshold_margin_db", 0.0, 60.0, unit="dB"),
    _range("audio", "threshold_floor_dbfs", -120.0, 0.0, hi_open=True, unit="dBFS"),
    _range("audio", "pre_roll_s", 0.0, 5.0, unit="s"),
    Rule(
        "audio",
        "max_utterance_s",
        lambda a: 0 <= a.min_utterance_s < a.max_utterance_s,
        "above [audio] min_utterance_s (>= 0)",
    ),
    _range("audio", "recalibrate_after_s", 0.0, math.inf, unit="s"),
    _range("audio", "echo_tail_s", 0.0, 5.0, unit="s"),
    _one_of("asr", "engine", ASR_ENGINES),
    _range("asr", "beam_size", 1, 20),
    _range("asr", "drop_no_speech_prob", 0.0, 1.0),
    _range("asr", "drop_logprob", -math.inf, 0.0),
    _positive("asr", "drop_compression_ratio", ""),
    Rule("asr", "confirm_logprob", lambda a: a.confirm_logprob <= 0, "to a value <= 0"),
    Rule(
        "asr",
        "device",
        lambda a: a.device in ("cpu", "auto") or a.device.startswith("cuda"),
        '= "cpu" (or "cuda")',
    ),
    _range("asr", "threads", 0, 1024),
    _range("tts", "gap_s", 0.0, 5.0, unit="s"),
    _positive("tts", "timeout_s"),
    Rule(
        "tts",
        "voices_dir",
        lambda t: not t.voices_dir or Path(t.voices_dir).is_dir(),
        'to a directory that exists (or "" for the voices pfea ships)',
    ),
    _positive("daemon", "socket_timeout_s"),
    _positive("daemon", "ask_timeout_s"),
    Rule("daemon", "stop_words", lambda d: bool(d.stop_words), 'to words such as ["stop"]'),
    _range("bench", "trials", 1, 100_000),
    _range("bench", "workers", 0, 1024),
)
"""Every range a value must lie in. A key may have more than one rule."""


def checks(ctx: Context) -> list[Check]:
    cfg = ctx.cfg
    out = []
    for rule in (*RULES, _scene_rule()):
        value = getattr(getattr(cfg, rule.section), rule.key)
        if not rule.holds(getattr(cfg, rule.section)):
            out.append(
                fail(
                    AREA,
                    f"{rule.section}.{rule.key}",
                    f"[{rule.section}] {rule.key} = {toml_value(value)} is out of range",
                    f"set [{rule.section}] {rule.key} {rule.fix}",
                )
            )
    if not out:
        found = f"{ctx.source}: {len(RULES) + 1} ranges checked, every value within"
        out.append(ok(AREA, "values", found, rules=len(RULES) + 1))
    return out


def _scene_rule() -> Rule:
    from pfea_cli.sim.banner import quiet_stdout

    with quiet_stdout():  # sim.scenes loads pybullet, which prints a banner
        from pfea_cli.sim.scenes import scenes

    known = tuple(scenes())
    return Rule(
        "daemon",
        "scene",
        lambda d: d.scene in known,
        f"to one of {', '.join(map(str, known))} (`pfea scenes`)",
    )


def file_error(message: str, source: str) -> Check:
    """The line for a config file that does not load (nothing else can be checked then)."""
    return fail(
        AREA,
        "file",
        message,
        f"fix {source}, or run without it (unset PFEA_CONFIG / drop --config)",
    )
