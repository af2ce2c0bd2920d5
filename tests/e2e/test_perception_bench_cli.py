"""`pfea perception-bench` with the tabletop-seg engine on a rendered scene, and an unknown engine
(the engine itself is tests/integration/test_tabletop_seg.py)."""

from __future__ import annotations

import json


def test_perception_bench_command():
    from typer.testing import CliRunner

    from pfea_cli.cli.main import app

    res = CliRunner().invoke(
        app,
        ["perception-bench", "--engine", "tabletop-seg", "--scenes", "2", "--seeds", "1", "--json"],
    )
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert out["frames"] == 1 and out["categories"]["block"]["recall"] == 1.0
    bad = CliRunner().invoke(app, ["perception-bench", "--engine", "nope", "--scenes", "2"])
    assert bad.exit_code == 1 and "unknown perception engine 'nope'" in bad.output
