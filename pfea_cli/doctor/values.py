"""Config values: the file in use and every value that is out of range, one line each with the
key to set. config.py checks types and names; these are the ranges a value must lie in to work."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pfea_cli import config_check
from pfea_cli.config_toml import toml_value
from pfea_cli.doctor.report import Check, Context, fail, ok
from pfea_cli.robots.jaka import MOTIONS as JAKA_MOTIONS
from pfea_cli.speech.asr import ENGINES

AREA = "config"
BRAINS = ("auto", "rules", "openai")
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


def _one_of(section: str, key: str, known: tuple[str, ...]) -> Rule:
    return Rule(
        section,
        key,
        lambda s: getattr(s, key) in known,
        "to one of: " + ", ".join(f'"{k}"' for k in known),
    )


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
    Rule("camera", "cx", lambda c: 0 < c.cx < c.width, "to a pixel inside [camera] width"),
    Rule("camera", "cy", lambda c: 0 < c.cy < c.height, "to a pixel inside [camera] height"),
    Rule("camera", "near_m", lambda c: 0 < c.near_m < c.far_m, "to a value in (0, far_m) m"),
    Rule("camera", "up", _look_at_ok, "to a direction not along target - eye (and eye != target)"),
    _one_of("arm", "kind", ("sim", "jaka")),
    Rule("arm", "workspace_max", _box, "above [arm] workspace_min on every axis"),
    Rule("arm", "home", _home_inside, "to a point inside [arm] workspace_min .. workspace_max"),
    Rule("jaka", "host", lambda j: bool(j.host.strip()), "to the controller's IP address"),
    Rule("jaka", "state_port", lambda j: j.state_port != j.command_port, "unlike command_port"),
    _one_of("jaka", "motion", JAKA_MOTIONS),
    Rule(
        "jaka",
        "gripper_output_type",
        lambda j: j.gripper_output_type in (0, 1),
        "to 0 (cabinet) or 1 (tool)",
    ),
    Rule("jaka", "gripper_close_value", lambda j: j.gripper_close_value in (0, 1), "to 0 or 1"),
    _one_of("perception", "engine", PERCEPTION_ENGINES),
    Rule(
        "perception",
        "max_height_m",
        lambda p: 0 <= p.min_height_m < p.max_height_m,
        "above [perception] min_height_m (>= 0)",
    ),
    _one_of("agent", "brain", BRAINS),
    _one_of("agent", "fallback", ("", "rules", "openai")),
    _one_of("llm", "structured", ("auto", "json_schema", "json_object", "off")),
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
    Rule("audio", "rate", lambda a: a.rate == 16000, "= 16000 (both ASR engines take 16 kHz)"),
    Rule(
        "audio",
        "max_utterance_s",
        lambda a: 0 <= a.min_utterance_s < a.max_utterance_s,
        "above [audio] min_utterance_s (>= 0)",
    ),
    _one_of("asr", "engine", ASR_ENGINES),
    Rule("asr", "confirm_logprob", lambda a: a.confirm_logprob <= 0, "to a value <= 0"),
    Rule(
        "asr",
        "device",
        lambda a: a.device in ("cpu", "auto") or a.device.startswith("cuda"),
        '= "cpu" (or "cuda")',
    ),
    Rule(
        "tts",
        "voices_dir",
        lambda t: not t.voices_dir or Path(t.voices_dir).is_dir(),
        'to a directory that exists (or "" for the voices pfea ships)',
    ),
    Rule("daemon", "stop_words", lambda d: bool(d.stop_words), 'to words such as ["stop"]'),
)
"""What a value must be beyond its range (config_check.RANGES, which loading already
enforces): known names, consistent pairs, directories that exist."""


def checks(ctx: Context) -> list[Check]:
    cfg = ctx.cfg
    out = _ranges(cfg)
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
        n = len(config_check.RANGES) + len(RULES) + 1
        found = f"{ctx.source}: {n} ranges and rules checked, every value within"
        out.append(ok(AREA, "values", found, rules=n))
    return out


def _ranges(cfg: Any) -> list[Check]:
    """The one range table (config_check.RANGES) over a config built in code; a config file
    out of range does not load at all, and the CLI reports that as one line."""
    out = []
    for f in dataclasses.fields(cfg):
        try:
            config_check.check(f.name, getattr(cfg, f.name))
        except config_check.ConfigError as exc:
            key = str(exc).split(" ", 1)[0]
            out.append(fail(AREA, key, f"{exc}", f"set [{f.name}] {key.split('.', 1)[1]} in range"))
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
