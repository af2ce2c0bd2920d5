"""Issue 15 items 1 and 3 (CLI half): text from users, ASR and LLMs is shown as it is, never read
as Rich markup; everything pfea prints as JSON is strict JSON."""

from __future__ import annotations

import ast
import io
import json
import math
from pathlib import Path
from types import SimpleNamespace

import pytest
from rich.console import Console

from pfea_cli.cli import common as cli_common
from pfea_cli.cli.common import json_safe, plain, strict_json
from pfea_cli.cli.voice import status_line

CLI = Path(cli_common.__file__).parent

NASTY = [
    "[/x] dance",
    "put the apple [red] on the plate",
    "[bold]loud[/bold] [link=file:///etc/passwd]x[/link]",
    "ends with a backslash \\",
    "\\[already escaped]",
    "an emoji code :red_apple: stays text",
    "[/]",
    "[",
]


def render(markup: str) -> str:
    out = io.StringIO()
    Console(file=out, width=500, emoji=False, force_terminal=False).print(markup, highlight=False)
    return out.getvalue().rstrip("\n")


@pytest.mark.parametrize("text", NASTY)
def test_plain_text_renders_exactly_as_given(text):
    assert render(f"[italic]{plain(text)}[/italic] after") == f"{text} after"
    if not text.endswith("\\"):  # (Rich's escape doubles a backslash that ends the markup)
        assert render(f"[cyan]pfea[/cyan] {plain(text)}") == f"pfea {text}"


def test_control_characters_are_shown_not_sent_to_the_terminal():
    shown = render(plain("a\x1b[2Jb\x07c\x9bd"))
    assert shown == "a\\x1b[2Jb\\x07c\\x9bd"


def test_the_consoles_keep_emoji_codes_as_text():
    assert cli_common.console._emoji is False and cli_common.console_err._emoji is False


def test_status_line_shows_heard_and_said_text_literally():
    s = SimpleNamespace(
        state="listening",
        threshold_dbfs=-40.0,
        noise_dbfs=-60.0,
        heard="[/x] dance",
        last_reply="I can't do [red] things",
    )
    line = render(status_line(s))
    assert "heard: [/x] dance" in line and "said: I can't do [red] things" in line
    # a status read from a socket is data too
    assert "[/x]" in render(status_line(SimpleNamespace(**{**vars(s), "state": "[/x]"})))


ALLOWED = {
    # numbers, fixed words and markup the command itself builds
    "status",
    "recorder.frames",
    "os.cpu_count()",
    "gui['ok']",
    "load",  # load averages formatted as numbers
    "len(result.attempts)",
    "ms",
    "len(commands)",
    "len(plan.jobs)",
    "noise",
    "bench.LEAD_S",
    "bench.TRAIL_S",
    "r.asked",
    "r.asked_right",
    "bias",
    "len(records)",
    "kind",
    "run.detected",
    "run.tried",
    "emu.command_port",
    "emu.state_port",
    "len(emu.requests)",
    "result.frames",
    "n",
    "task.scene",
    "seed",
    "mark",
    "args",
    "trials",
    "summary['ok']",
    "r['seed']",
    "status.commands",
    "status.errors",
    "done",
    "s['commands']",
    "s['utterances']",
    "s['errors']",
    "why",
    "lat",
}
"""Interpolations into Rich markup that are not plain(...): numbers or markup built here."""

RICH_CALLS = ("print", "update", "input", "log", "add_row", "status")
"""(cli_common.fail and UserError messages are escaped where they are printed.)"""


def _unescaped(tree: ast.AST) -> list[tuple[int, str]]:
    found: list[tuple[int, str]] = []

    def visit(node: ast.AST, line: int) -> None:
        if isinstance(node, ast.Call) and ast.unparse(node.func).endswith("plain"):
            return
        if isinstance(node, ast.FormattedValue) and node.format_spec is None:
            expr = ast.unparse(node.value)
            if expr not in ALLOWED and not (
                isinstance(node.value, ast.Call) and ast.unparse(node.value.func).endswith("plain")
            ):
                found.append((line, expr))
        for child in ast.iter_child_nodes(node):
            visit(child, line)

    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and ast.unparse(node.func).split(".")[-1] in RICH_CALLS:
            for arg in node.args:
                visit(arg, node.lineno)
    return found


def test_every_interpolation_into_rich_markup_is_escaped():
    problems = [
        f"{path.name}:{line}: {expr}"
        for path in sorted(CLI.glob("*.py"))
        for line, expr in _unescaped(ast.parse(path.read_text()))
    ]
    assert not problems, (
        "wrap these in plain(...) (cli/common.py) before Rich sees them, or add a number-valued "
        "expression to ALLOWED:\n" + "\n".join(problems)
    )


def test_strict_json_never_writes_nan_or_infinity():
    value = {
        "inf": math.inf,
        "nan": [math.nan, -math.inf],
        "big": 10**30,
        "huge": 16**3900,
        "ok": (1, 2.5, True, None, "x"),
    }
    text = strict_json(value)
    data = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-strict JSON {c}"))
    assert data["inf"] is None and data["nan"] == [None, None]
    assert data["big"] == str(10**30) and data["huge"].startswith("0x")
    assert data["ok"] == [1, 2.5, True, None, "x"]
    assert json_safe(3) == 3 and json_safe(-2.0) == -2.0


def test_no_cli_module_dumps_json_itself():
    for path in sorted(CLI.glob("*.py")):
        if path.name == "common.py":
            continue
        text = path.read_text()
        assert "json.dumps" not in text and "print_json(json" not in text, (
            f"{path.name}: print JSON with cli_common.print_json / strict_json (strict JSON)"
        )
