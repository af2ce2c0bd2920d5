"""`pfea oracle` prints a task's verdict; `pfea sim-bench` times a pick and place (the oracles
themselves are tests/integration/test_oracles.py)."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from pfea_cli.cli.main import app

pytestmark = pytest.mark.slow


def test_cli_oracle_prints_the_verdict() -> None:
    r = CliRunner().invoke(app, ["oracle", "u10a", "--seed", "0"])
    assert r.exit_code == 0, r.output
    out = " ".join(r.output.split())
    assert "placed the hexagon block in the box" in out and "goal holds" in out
    r = CliRunner().invoke(app, ["oracle", "p99"])
    assert r.exit_code == 2 and "no task 'p99'" in r.output


def test_cli_sim_bench_times_a_pick_and_place() -> None:
    r = CliRunner().invoke(app, ["sim-bench", "--scene", "3", "--trials", "1", "--json"])
    assert r.exit_code == 0, r.output
    data = json.loads(r.stdout)
    trial = data["trials"][0]
    assert data["call"] == ["pick_place", "red block", "red bowl"] and trial["ok"]
    assert trial["steps"] > 0 and trial["renders"] >= 1 and 0 < trial["render_s"] < trial["wall_s"]
