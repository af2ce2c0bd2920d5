"""The `pfea` command: thin typer front end. Commands live in cli_*.py modules, one per area, each
with `register(app)`; they parse flags, load config, call one library function and render it."""

from __future__ import annotations

import logging
import sys

import typer
from rich.markup import escape

from pfea_cli.cli import common as cli_common

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="pfea: talk to a robot arm. Voice-first PFEA agent (planner, converter, evaluator).",
    pretty_exceptions_enable=False,
)


@app.callback()
def _root(
    config: str = typer.Option(
        "", "--config", help="config TOML (default: $PFEA_CONFIG or built-in)"
    ),
    debug: bool = typer.Option(False, "--debug", help="show tracebacks and debug logs"),
) -> None:
    cli_common.STATE.config_path = config or None
    cli_common.STATE.debug = debug
    logging.basicConfig(
        level=logging.DEBUG if debug else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )


def _register_all() -> None:
    import importlib

    for name in (
        "sim",
        "agent",
        "voice",
        "jaka",
        "bench",
        "perception",
        "calibrate",
    ):
        try:
            module = importlib.import_module(f"pfea_cli.cli.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"pfea_cli.cli.{name}":
                continue  # that area is not built yet
            raise
        module.register(app)
    for command in app.registered_commands:
        if command.callback is not None:
            command.callback = cli_common.guard(command.callback)


_register_all()


def main() -> None:
    try:
        app()
    except cli_common.UserError as exc:
        cli_common.console_err.print(f"[red]error:[/red] {escape(str(exc))}", highlight=False)
        sys.exit(2 if exc.usage else 1)


if __name__ == "__main__":
    main()
