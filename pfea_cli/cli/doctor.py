"""`pfea doctor`: one line per check of what the current config needs, and `preflight`, the quick
subset `pfea listen` runs before it starts."""

from __future__ import annotations

import os
from contextlib import nullcontext
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape

from pfea_cli import config as config_mod
from pfea_cli.cli import common as cli_common
from pfea_cli.cli.common import JsonFlag, UserError, plain
from pfea_cli.doctor import report
from pfea_cli.doctor.report import AREAS, Check, Context

console = cli_common.console
STYLE = {"ok": "green", "warn": "yellow", "fail": "red", "skip": "dim"}

Only = Annotated[
    str,
    typer.Option("--only", help=f"comma-separated areas to check: {','.join(AREAS)} (all)"),
]


def doctor(as_json: JsonFlag = False, only: Only = "") -> None:
    """Check what works here for the current config: audio devices and input level, ASR and TTS
    weights, the [llm] endpoint, the arm, the camera and its calibration, config values. Exit 0
    when nothing the config needs is broken (no ✗), 1 otherwise. Read-only."""
    try:
        areas = report.parse_only(only)
    except report.DoctorError as exc:
        raise UserError(str(exc), usage=True) from None
    source = cli_common.STATE.config_path or os.environ.get("PFEA_CONFIG") or ""
    try:
        cfg = config_mod.load(source or None)
    except config_mod.ConfigError as exc:
        from pfea_cli.doctor.values import file_error

        checks = [file_error(str(exc), source)]
    else:
        ctx = Context(
            cfg,
            str(Path(source).resolve()) if source else "built-in defaults",
            explicit=frozenset(areas if only.strip() else ()),
            debug=cli_common.STATE.debug,
        )
        checks = []
        for area in areas:
            busy = nullcontext() if as_json else console.status(f"checking {plain(area)} ...")
            with busy:
                found = report.run(ctx, [area])
            checks += found
            if not as_json:
                for c in found:
                    console.print(line(c), soft_wrap=True, highlight=False)
    if as_json:
        cli_common.print_json([c.as_dict() for c in checks])
    else:
        if len(checks) == 1 and checks[0].name == "file":
            console.print(line(checks[0]), soft_wrap=True, highlight=False)
        console.print(summary(checks), soft_wrap=True, highlight=False)
    raise typer.Exit(report.exit_code(checks))


def line(c: Check) -> str:
    """One check as one line of Rich markup (what was found is escaped: it quotes device names,
    server messages and paths)."""
    style = STYLE[c.status]
    text = f"[{style}]{c.mark}[/{style}] {c.area:<6} {c.name:<15} {escape(c.found)}"
    if c.fix:
        label = "fix" if c.status in ("fail", "warn") else "to use it"
        text += f" [{style}]— {label}: {escape(c.fix)}[/{style}]"
    return text


def summary(checks: list[Check]) -> str:
    counts = {s: sum(c.status == s for c in checks) for s in STYLE}
    parts = [f"{counts['ok']} ✓", f"{counts['warn']} !", f"{counts['fail']} ✗"]
    parts.append(f"{counts['skip']} – (not used by this config)")
    verdict = (
        "[red]something this config needs is broken[/red]"
        if counts["fail"]
        else "[green]nothing this config needs is broken[/green]"
    )
    return ", ".join(parts) + f": {verdict}"


def preflight(
    device: str | None = None,
    output_device: str | None = None,
    voice: str | None = None,
    wav: Path | None = None,
    out: Path | None = None,
) -> None:
    """`pfea listen`'s start: the quick checks (no streams, no network, no model loaded). What is
    missing is said in one line; a ✗ stops here, with exit code 1, instead of in mid-start."""
    cfg = cli_common.load_config()
    for section, key, value in (
        ("audio", "device", device),
        ("audio", "output_device", output_device),
        ("tts", "voice", voice),
    ):
        if value:
            cfg = config_mod.replace(cfg, section, **{key: value})
    ctx = Context(cfg, quick=True, mic=wav is None, speaker=out is None)
    checks = report.run(ctx, AREAS)
    problems = report.problems_line(checks)
    if not problems:
        return
    failed = report.exit_code(checks)
    if failed:
        cli_common.console_err.print(f"[red]pfea doctor:[/red] {plain(problems)}", soft_wrap=True)
    else:
        cli_common.console_err.print(f"[yellow]pfea doctor:[/yellow] {plain(problems)}")
    if failed:
        raise typer.Exit(1)
