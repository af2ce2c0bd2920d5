"""Helpers for tests that go through the typer app."""

from __future__ import annotations

from typer.testing import CliRunner


def flat(output: str) -> str:
    """rich wraps long lines at the terminal width; compare words, not line breaks."""
    return " ".join(output.split())


def cli(cfg_path, *args) -> str:
    """`pfea --config cfg_path *args`, which must exit 0; its output."""
    from pfea_cli.cli.main import app

    result = CliRunner().invoke(app, ["--config", str(cfg_path), *args])
    assert result.exit_code == 0, result.output
    return result.output
