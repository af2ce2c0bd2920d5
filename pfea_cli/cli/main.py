"""The `pfea` command: a thin typer front end. Each command is one function in a module of cli/,
one module per area; COMMANDS below is the one list that registers them all. A command parses
flags, loads the config, calls one library function and renders what it returns."""

from __future__ import annotations

import logging
import sys
from collections.abc import Callable
from typing import Annotated, Any

import typer

from pfea_cli.cli import (
    agent,
    asr_bench,
    bench,
    calibrate,
    doctor,
    jaka,
    latency_bench,
    perception,
    serve,
    sim,
    sim_bench,
    snapshot,
    teach,
    voice,
)
from pfea_cli.cli import common as cli_common
from pfea_cli.cli import config as config_cli

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="pfea: talk to a robot arm. Voice-first PFEA agent (planner, converter, evaluator).",
    pretty_exceptions_enable=False,
    # Help texts name config keys as TOML does ("[agent] brain"): plain text, never Rich markup.
    rich_markup_mode=None,
)

COMMANDS: tuple[tuple[str, Callable[..., Any]], ...] = (
    ("doctor", doctor.doctor),
    ("scenes", sim.scenes),
    ("tasks", sim.tasks),
    ("sim-bench", sim_bench.sim_bench),
    ("oracle", sim.oracle),
    ("config", config_cli.config_cmd),
    ("run", agent.run),
    ("asr-bench", asr_bench.asr_bench),
    ("latency-bench", latency_bench.latency_bench),
    ("say", voice.say),
    ("devices", voice.devices),
    ("listen", voice.listen),
    ("replay", voice.replay),
    ("status", voice.status),
    ("send", voice.send),
    ("stop", voice.stop),
    ("shutdown", voice.shutdown),
    ("serve", serve.serve),
    ("jaka-emulator", jaka.jaka_emulator),
    ("bench", bench.bench),
    ("perception-bench", perception.perception_bench),
    ("teach", teach.teach),
    ("snapshot", snapshot.snapshot),
    ("calibrate", calibrate.calibrate),
)
"""Every `pfea` command: its name and the function that runs it, in `pfea --help` order."""


@app.callback()
def _root(
    config: Annotated[
        str | None,
        typer.Option("--config", help="config TOML (default: $PFEA_CONFIG, else the built-in)"),
    ] = None,
    debug: Annotated[bool, typer.Option("--debug", help="show tracebacks and debug logs")] = False,
) -> None:
    cli_common.STATE.config_path = config or None
    cli_common.STATE.debug = debug
    logging.basicConfig(
        level=logging.DEBUG if debug else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )


for _name, _command in COMMANDS:
    # guard: a UserError becomes one red line and exit 1 (2 for usage errors) on every command.
    app.command(_name)(cli_common.guard(_command))


def main() -> None:
    try:
        app()
    except cli_common.UserError as exc:
        cli_common.console_err.print(f"[red]error:[/red] {cli_common.plain(exc)}", highlight=False)
        sys.exit(2 if exc.usage else 1)


if __name__ == "__main__":
    main()
