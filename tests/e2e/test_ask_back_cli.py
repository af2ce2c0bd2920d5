"""Asking back through `pfea run`: --yes takes the first reading; without a terminal nobody can
answer, so nothing moves (the agent loop's questions are tests/integration/test_ask_back.py)."""

from __future__ import annotations


def test_pfea_run_takes_yes_or_refuses_without_a_terminal():
    from typer.testing import CliRunner

    from pfea_cli.cli.main import app

    yes = CliRunner().invoke(app, ["run", "--scene", "5", "--yes", "Put the apple on the plate"])
    assert yes.exit_code == 0, yes.output
    assert "Which plate" in yes.output and "yes (--yes)" in yes.output
    # No terminal and no --yes: nobody can answer, so it asks nothing and moves nothing.
    no = CliRunner().invoke(app, ["run", "--scene", "5", "--json", "Put the apple on the plate"])
    assert no.exit_code == 1
    out = no.output[no.output.index("{") :]
    import json

    data = json.loads(out)
    assert not data["success"] and all(not a["results"] for a in data["attempts"])
    assert "which plate" in data["message"].lower()
