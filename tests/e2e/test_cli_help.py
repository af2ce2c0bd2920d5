"""`pfea COMMAND --help` for every command: config sections survive ("[agent] brain" is TOML, not
markup) and every "default:" names a value."""

from __future__ import annotations

import re

import pytest
import typer.main
from typer.testing import CliRunner

from pfea_cli.cli.main import COMMANDS, app

ROOT = typer.main.get_command(app)
SECTION = re.compile(r"\[[^\[\]\s]+\]")
EMPTY_DEFAULT = re.compile(r"default:\s*(?:$|[)\];,])")


def flat(text: str) -> str:
    return " ".join(text.split())


def help_texts(command) -> list[str]:
    """What the source wrote: the command's docstring and each parameter's help."""
    return [command.help or "", *(getattr(p, "help", None) or "" for p in command.params)]


def test_every_command_is_registered_once() -> None:
    names = [name for name, _ in COMMANDS]
    assert len(names) == len(set(names))
    assert set(ROOT.commands) == set(names)


@pytest.mark.parametrize("name", ["", *ROOT.commands])
def test_help_keeps_sections_and_names_each_default(name: str) -> None:
    args = [name, "--help"] if name else ["--help"]
    r = CliRunner().invoke(app, args, terminal_width=100)
    assert r.exit_code == 0, r.output
    shown = flat(r.output)
    command = ROOT.commands[name] if name else ROOT
    for text in help_texts(command):
        for section in SECTION.findall(text):
            assert section in shown, f"'{section}' of {text!r} is missing from:\n{r.output}"
    assert not EMPTY_DEFAULT.search(shown), f"a default names nothing:\n{r.output}"
    assert "None" not in shown.replace("Nonetheless", ""), r.output  # no sentinel leaks


def test_run_help_shows_the_built_in_brain() -> None:
    r = CliRunner().invoke(app, ["run", "--help"], terminal_width=200)
    assert 'default: [agent] brain = "auto"' in flat(r.output)
