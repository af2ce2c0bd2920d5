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
    assert out["confusions"] == [] and out["category_confusions"] == []
    bad = CliRunner().invoke(app, ["perception-bench", "--engine", "nope", "--scenes", "2"])
    assert bad.exit_code == 1 and "unknown perception engine 'nope'" in bad.output


def test_perception_bench_counts_confusions(tmp_path):
    from typer.testing import CliRunner

    from pfea_cli.cli.main import app

    config = tmp_path / "off.toml"
    config.write_text('[perception]\nrecognise = "off"\n')  # colour/shape words only
    res = CliRunner().invoke(
        app,
        ["--config", str(config), "perception-bench", "--engine", "tabletop-seg", "--scenes", "4"],
    )
    assert res.exit_code == 0, res.output
    assert "confusions: " in res.output and "apple as red object" in res.output
    assert "object" in res.output.split("fruit", 1)[1].splitlines()[0]  # fruit seen as: object
