"""`pfea config`: the effective configuration as TOML (config_toml.py writes it)."""

from __future__ import annotations

from typing import Annotated

import typer

from pfea_cli import config as config_mod
from pfea_cli.cli import common as cli_common
from pfea_cli.config_toml import config_toml


def config_cmd(
    dump: Annotated[
        bool, typer.Option("--dump", help="print the effective config as TOML")
    ] = False,
    comments: Annotated[
        bool, typer.Option("--comments", help="with --dump: each key's docstring")
    ] = False,
    defaults: Annotated[
        bool, typer.Option("--defaults", help="with --dump: ignore config files")
    ] = False,
) -> None:
    """Show the configuration (`--dump --comments --defaults` regenerates config.toml)."""
    if not dump:
        cli_common.fail("say what to show: `pfea config --dump [--comments] [--defaults]`", code=2)
    cfg = config_mod.Config() if defaults else cli_common.load_config()
    # Console.out: no markup, highlighting or wrapping, so the text stays valid TOML.
    cli_common.console.out(config_toml(cfg, comments=comments), end="", highlight=False)
