"""config.toml -> frozen dataclasses. The defaults live here and only here.

`config.toml` at the repository root (shipped in the wheel too) documents every setting with these
same defaults (a test keeps the two equal). A user file (`--config FILE` or `PFEA_CONFIG`)
overrides any subset; an unknown section or key, or a value out of its range (config_check.py),
is a one-line ConfigError that names it.
"""

from __future__ import annotations

import dataclasses
import os
import tomllib
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pfea_cli.config_check import ConfigError, check, unreadable
from pfea_cli.config_sim import GuiSettings, RecordSettings, SimSettings
from pfea_cli.config_voice import AsrSettings, AudioSettings, DaemonSettings, TtsSettings


@dataclass(frozen=True)
class CameraSettings:
    width: int = 640
    height: int = 480
    fx: float = 615.0
    """Focal length in pixels (a RealSense D435i colour stream at 640x480 is ~605-615)."""
    fy: float = 615.0
    cx: float = 320.0
    cy: float = 240.0
    near_m: float = 0.05
    far_m: float = 3.0
    eye: tuple[float, float, float] = (0.95, 0.0, 0.95)
    """Camera position in the world (robot base at the origin), metres."""
    target: tuple[float, float, float] = (0.5, 0.0, 0.0)
    """Point the optical axis goes through, metres."""
    up: tuple[float, float, float] = (-1.0, 0.0, 0.0)
    extrinsics_file: str = ""
    """JSON with a calibrated 4x4 camera-to-world matrix; empty: use eye/target/up."""


@dataclass(frozen=True)
class ArmSettings:
    kind: str = "sim"
    """'sim' (PyBullet UR5e + Robotiq 2F-85) or 'jaka' (JAKA Mini 2 over TCP)."""
    workspace_min: tuple[float, float, float] = (0.15, -0.45, 0.0)
    """Lower corner of the box every tool target must lie in, metres (robot base frame)."""
    workspace_max: tuple[float, float, float] = (0.85, 0.45, 0.6)
    clip_to_workspace: bool = False
    """True: clip targets into the workspace; False: refuse them with an error."""
    max_speed: float = 0.8
    """Tool linear speed limit, m/s."""
    max_joint_speed: float = 3.0
    """Joint speed limit, rad/s."""
    home: tuple[float, float, float] = (0.3, 0.0, 0.45)
    """Home tool position, metres: out of the camera's view of the table."""
    approach_height_m: float = 0.12
    """Height above an object's top at which the gripper approaches and lifts."""
    ik_tolerance_m: float = 0.001
    """Inverse kinematics iterates until the tool is this close to the target."""
    require_calibration: bool = True
    """Real arms refuse to move without a hand-eye calibration file."""
    require_dry_run: bool = True
    """Real arms only move after the same programs succeeded in the simulator."""


@dataclass(frozen=True)
class JakaSettings:
    host: str = "192.168.1.100"
    """IP address of the JAKA controller (cabinet)."""
    command_port: int = 10001
    """TCP port for JSON commands."""
    state_port: int = 10000
    """TCP port on which the controller streams its state."""
    timeout_s: float = 5.0
    """Socket timeout for one command's reply, seconds."""
    connect_timeout_s: float = 3.0
    """Seconds to wait for the TCP connection to open."""
    move_timeout_s: float = 30.0
    """Seconds to wait for a move to reach its target."""
    poll_interval_s: float = 0.05
    """Seconds between get_data polls while a move runs."""
    inpos_tolerance_m: float = 0.002
    """A move is done when the controller reports inpos and the tool is this close, metres."""
    motion: str = "linear"
    """'linear' (moveL, straight tool path) or 'joint' (kine_inverse + joint_move)."""
    linear_accel: float = 0.5
    """Tool acceleration for moveL, m/s^2 (sent as mm/s^2)."""
    joint_accel: float = 3.0
    """Joint acceleration for joint_move, rad/s^2 (sent as deg/s^2)."""
    tool_yaw_offset_deg: float = 0.0
    """Angle of the gripper's closing direction from the flange x axis (towards flange y),
    degrees. With the tool pointing down (rx = 180, ry = 0) JAKA's rz = pose yaw + this."""
    power_on_timeout_s: float = 20.0
    """Seconds to wait for power_on / enable_robot to take effect."""
    clear_protective_stop_on_connect: bool = True
    """On (re)connect, send clear_error when a protective stop is latched."""
    disable_on_disconnect: bool = True
    """Send disable_robot (brakes on) when pfea disconnects."""
    stop_disables: bool = False
    """After a stop request (`pfea stop`, a spoken "stop"), also disable the robot."""
    gripper_output_index: int = 0
    """Tool digital output that drives the gripper."""
    gripper_output_type: int = 1
    """JAKA IO type: 0 cabinet, 1 tool."""
    gripper_close_value: int = 1
    """Output level that closes the gripper (the other level opens it)."""
    gripper_settle_s: float = 0.5
    """Seconds to wait after switching the gripper output."""
    gripper_sense_input: int = -1
    """Tool digital input that reads 1 while an object is held; -1: no sensor (a close is
    assumed to grasp)."""


@dataclass(frozen=True)
class PerceptionSettings:
    engine: str = "sim-mask"
    """'sim-mask' (segmentation identity + depth deprojection), 'tabletop-seg', 'owlv2', 'owl-vit',
    'clip'."""
    min_pixels: int = 30
    """Masks smaller than this many pixels are ignored."""
    model: str = ""
    """Hub id or local directory for model-backed engines (owlv2, owl-vit, clip)."""
    score_threshold: float = 0.1
    """owlv2 / owl-vit: boxes scoring below this (0..1) are not candidates."""
    nms_iou: float = 0.3
    """owlv2 / owl-vit: boxes overlapping a better one by more than this IoU (0..1) are dropped."""
    ambiguity_ratio: float = 0.6
    """A second candidate (an owl box, a tabletop-seg reading) scoring at least this fraction of
    the best one makes it ambiguous: pfea asks back instead of picking one."""
    clip_min_score: float = 0.2
    """clip: crops whose image-text cosine similarity (-1..1) is below this do not match."""
    device: str = "cpu"
    """torch device for model-backed engines ('cpu', 'cuda')."""
    min_height_m: float = 0.004
    """tabletop-seg: points at least this far above the fitted table plane are objects, metres."""
    max_height_m: float = 0.25
    """tabletop-seg: points higher than this above the table (the arm) are ignored, metres."""
    plane_tolerance_m: float = 0.005
    """tabletop-seg: RANSAC inlier distance for the table plane, metres."""
    depth_jump_m: float = 0.012
    """tabletop-seg: neighbouring pixels whose depth differs by more than this are different
    surfaces (splits touching objects), metres."""
    robot_radius_m: float = 0.16
    """tabletop-seg: segments reaching within this xy distance of the robot base (the world
    origin) are the robot, not objects, metres."""
    recognise: str = "catalog+taught"
    """tabletop-seg names segments from: 'catalog+taught', 'taught' (your objects only), 'off'."""
    user_catalog: str = ""
    """Objects taught with `pfea teach` (JSON); empty: $XDG_DATA_HOME/pfea/taught.json."""


@dataclass(frozen=True)
class AgentSettings:
    brain: str = "auto"
    """'auto' (rules; the LLM for words they can't read, if [llm] is configured), rules, openai."""
    max_attempts: int = 3
    """Plan-execute-evaluate rounds before pfea gives up and says what is left."""
    prompted: bool = True
    """Include worked examples in the LLM prompts."""
    fallback: str = "rules"
    """Brain that takes over, said out loud, when the LLM is unavailable; empty: none."""
    still_thinking_s: float = 8.0
    """Seconds of thinking before pfea says it is still thinking (then every 30 s); 0: never."""
    near_miss_max_ratio: float = 0.34
    """An unknown word within this edit distance (as a share of its length) of exactly one visible
    object's name, or sounding like it, is read as that object; 0 turns near-miss hearing off."""
    prompts_dir: str = ""
    """Directory with your own prompt templates (planner.md, converter.md, evaluator.md and
    examples/); empty: the prompts pfea ships."""


@dataclass(frozen=True)
class LlmSettings:
    base_url: str = "https://open.bigmodel.cn/api/paas/v4/"
    """[llm] is configured (see [agent] brain) when this is loopback or $api_key_env is set."""
    model: str = "glm-4v-plus"
    api_key_env: str = "PFEA_LLM_API_KEY"
    """Name of the environment variable holding the API key (never the key itself)."""
    vision: bool = True
    """Send the camera image to the planner and evaluator."""
    timeout_s: float = 60.0
    deadline_s: float = 180.0
    """Most seconds one LLM call may take in all, retries included."""
    max_retries: int = 2
    """Retries after a timeout or 5xx, with exponential backoff."""
    backoff_s: float = 1.0
    temperature: float = 0.0
    structured: str = "auto"
    """JSON-schema replies: 'auto' (as the server allows), json_schema, json_object, off."""
    max_reply_tokens: int = 512


@dataclass(frozen=True)
class BenchSettings:
    trials: int = 20
    workers: int = 0
    """Processes; 0: one per CPU core (with `--executor ray --address`: one per cluster CPU)."""
    out_dir: str = "bench-out"
    executor: str = "local"
    """'local' (worker processes here) or 'ray' (Ray actors; the extra pfea-cli[cluster])."""
    ray_address: str = ""
    """Ray cluster to join ('auto', or host:port); empty: start a private Ray here."""
    episode_timeout_s: float = 900.0
    """An episode running longer than this, seconds, is killed and recorded as an error."""
    max_concurrent_llm: int = 4
    """Episodes with an LLM brain running at once (each has at most one API request in
    flight), so a hosted API's rate limit is not flooded."""


@dataclass(frozen=True)
class Config:
    sim: SimSettings = field(default_factory=SimSettings)
    camera: CameraSettings = field(default_factory=CameraSettings)
    arm: ArmSettings = field(default_factory=ArmSettings)
    jaka: JakaSettings = field(default_factory=JakaSettings)
    perception: PerceptionSettings = field(default_factory=PerceptionSettings)
    agent: AgentSettings = field(default_factory=AgentSettings)
    llm: LlmSettings = field(default_factory=LlmSettings)
    audio: AudioSettings = field(default_factory=AudioSettings)
    asr: AsrSettings = field(default_factory=AsrSettings)
    tts: TtsSettings = field(default_factory=TtsSettings)
    daemon: DaemonSettings = field(default_factory=DaemonSettings)
    bench: BenchSettings = field(default_factory=BenchSettings)
    gui: GuiSettings = field(default_factory=GuiSettings)
    record: RecordSettings = field(default_factory=RecordSettings)


def _coerce(value: Any, hint: Any, where: str) -> Any:
    origin = typing.get_origin(hint)
    if dataclasses.is_dataclass(hint):
        if not isinstance(value, dict):
            raise ConfigError(f"[{where}] must be a table")
        return _build(hint, value, where)
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{where} must be a list")
        args = typing.get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(v, args[0], where) for v in value)
        if len(value) != len(args):
            raise ConfigError(f"{where} must have {len(args)} items, got {len(value)}")
        return tuple(_coerce(v, a, where) for v, a in zip(value, args))
    if origin in (typing.Union, types.UnionType):
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where} must be a number, got {value!r}")
        return float(value)
    if hint in (int, str, bool) and not isinstance(value, hint):
        raise ConfigError(f"{where} must be {hint.__name__}, got {value!r}")
    if hint is int and isinstance(value, bool):
        raise ConfigError(f"{where} must be int, got {value!r}")
    return value


def _build(cls: Any, data: dict[str, Any], where: str) -> Any:
    hints = typing.get_type_hints(cls)
    known = {f.name for f in dataclasses.fields(cls)}
    for key in data:
        if key not in known:
            name = f"{where}.{key}" if where else key
            raise ConfigError(
                f"unknown config key '{name}'; known keys here: {', '.join(sorted(known))}"
            )
    kwargs = {k: _coerce(v, hints[k], f"{where}.{k}" if where else k) for k, v in data.items()}
    return check(where, cls(**kwargs)) if where else cls(**kwargs)


def load(path: str | os.PathLike[str] | None = None) -> Config:
    """Load `path`, else $PFEA_CONFIG, else the built-in defaults."""
    chosen = path or os.environ.get("PFEA_CONFIG") or None
    if chosen is None:
        return Config()
    p = Path(chosen)
    if not p.is_file():
        raise ConfigError(f"config file {p} not found; pass --config FILE or unset PFEA_CONFIG")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except (ValueError, RecursionError, OSError) as exc:  # TOML, UTF-8, 5,000-digit ints ...
        raise ConfigError(unreadable(p, exc)) from None
    return _build(Config, data, "")


def replace(cfg: Config, section: str, **changes: Any) -> Config:
    """A copy of `cfg` with some fields of one section changed (CLI flags use this); the
    changed section is range-checked like a loaded one (ConfigError)."""
    updated = check(section, dataclasses.replace(getattr(cfg, section), **changes))
    return dataclasses.replace(cfg, **{section: updated})
