"""The checks' vocabulary (a `Check` per line), the areas, running them, and the exit code.

A check is ✓ (works), ! (works, but look at this; or not used by this config and not working),
✗ (the config needs it and it does not work: the check names the exact fix) or – (not used by
this config, not checked). Exit code 1 when any check is ✗.
"""

from __future__ import annotations

import importlib
import logging
import os
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from pfea_cli.config import Config

log = logging.getLogger(__name__)

MARKS = {"ok": "✓", "warn": "!", "fail": "✗", "skip": "–"}
"""Status -> the mark printed before the line."""

AREAS: dict[str, str] = {
    "config": "pfea_cli.doctor.values",
    "audio": "pfea_cli.doctor.audio",
    "asr": "pfea_cli.doctor.asr",
    "tts": "pfea_cli.doctor.tts",
    "llm": "pfea_cli.doctor.llm",
    "arm": "pfea_cli.doctor.arm",
    "camera": "pfea_cli.doctor.camera",
}
"""`--only` name -> the module whose `checks(ctx)` covers it, in the order they are printed."""


class DoctorError(ValueError):
    """`--only` names an area pfea does not know."""


@dataclass(frozen=True)
class Check:
    area: str
    name: str
    status: str
    """'ok', 'warn', 'fail' or 'skip' (see MARKS)."""
    found: str
    """What was found, one line (device names, levels, paths and sizes, latencies ...)."""
    fix: str = ""
    """The exact fix (a command, or the config key to set); always set for 'fail'."""
    needed: bool = True
    """Whether the current config uses what this check looks at."""
    data: Mapping[str, Any] = field(default_factory=dict)
    """The measured values behind `found` (for --json)."""

    @property
    def mark(self) -> str:
        return MARKS[self.status]

    def as_dict(self) -> dict[str, Any]:
        return {
            "area": self.area,
            "check": self.name,
            "status": self.status,
            "mark": self.mark,
            "needed": self.needed,
            "found": self.found,
            "fix": self.fix or None,
            **({"data": dict(self.data)} if self.data else {}),
        }


def ok(area: str, name: str, found: str, needed: bool = True, **data: Any) -> Check:
    return Check(area, name, "ok", found, "", needed, data)


def warn(
    area: str, name: str, found: str, fix: str = "", needed: bool = True, **data: Any
) -> Check:
    return Check(area, name, "warn", found, fix, needed, data)


def fail(area: str, name: str, found: str, fix: str, needed: bool = True, **data: Any) -> Check:
    """✗ where the config needs it; where it does not, the same finding is only a '!'."""
    return Check(area, name, "fail" if needed else "warn", found, fix, needed, data)


def skip(area: str, name: str, found: str, fix: str = "") -> Check:
    return Check(area, name, "skip", found, fix, False)


@dataclass(frozen=True)
class Context:
    """What every check is given."""

    cfg: Config
    source: str = "built-in defaults"
    """Where `cfg` came from (the config file's path)."""
    quick: bool = False
    """Only what costs no time: no stream opened, no network, no model loaded (`pfea listen`)."""
    explicit: frozenset[str] = frozenset()
    """Areas named with --only: checked even where the config does not use them."""
    env: Mapping[str, str] = field(default_factory=lambda: dict(os.environ))
    """Environment variables (API keys)."""
    mic: bool = True
    """The microphone will be used (`pfea listen --wav` needs none)."""
    speaker: bool = True
    """The speaker will be used (`pfea listen --out` needs none)."""
    debug: bool = False
    """A check that raises is re-raised instead of reported."""

    def wants(self, area: str, needed: bool) -> bool:
        """Check what the config needs, and whatever --only names."""
        return needed or area in self.explicit


def parse_only(only: str) -> tuple[str, ...]:
    """'audio,llm' -> ('audio', 'llm'); empty: every area."""
    if not only.strip():
        return tuple(AREAS)
    names = tuple(n.strip() for n in only.split(",") if n.strip())
    unknown = [n for n in names if n not in AREAS]
    if unknown:
        raise DoctorError(
            f"unknown area {', '.join(repr(n) for n in unknown)} in --only; "
            f"known: {','.join(AREAS)}"
        )
    return tuple(n for n in AREAS if n in names)


def area_checks(area: str) -> Callable[[Context], list[Check]]:
    checks: Callable[[Context], list[Check]] = importlib.import_module(AREAS[area]).checks
    return checks


def run(ctx: Context, areas: Iterable[str]) -> list[Check]:
    """Every check of `areas`, in order. A check that raises is reported as ✗, not raised: the
    doctor's job is to say what is wrong, and it must not be the thing that fails."""
    out: list[Check] = []
    for area in areas:
        try:
            out += area_checks(area)(ctx)
        except Exception as exc:
            if ctx.debug:
                raise
            log.debug("doctor: %s checks raised", area, exc_info=True)
            out.append(
                fail(
                    area,
                    "doctor",
                    f"the {area} checks themselves failed: {type(exc).__name__}: {exc}",
                    "run `pfea --debug doctor --only " + area + "` and report the traceback",
                )
            )
    return out


def split_fix(message: str, default_fix: str = "") -> tuple[str, str]:
    """pfea's one-line errors read 'what is wrong; how to fix it': (what, how)."""
    what, sep, how = message.partition("; ")
    return (what, how) if sep and how else (message, default_fix)


def exit_code(checks: Iterable[Check]) -> int:
    return 1 if any(c.status == "fail" for c in checks) else 0


def problems_line(checks: Iterable[Check]) -> str:
    """One line naming every ✗ and every '!' the config needs, each with its fix (for `pfea
    listen`); empty when there is none."""
    bad = [c for c in checks if c.status == "fail" or (c.status == "warn" and c.needed)]
    return " | ".join(
        f"{c.mark} {c.area} {c.name}: {c.found}" + (f" (fix: {c.fix})" if c.fix else "")
        for c in bad
    )
