"""`pfea asr-bench`: a small run through the CLI (the suite, noise mixing and scoring are
tests/unit/test_asr_bench.py)."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from pfea_cli.cli.main import app


def test_quick_run_through_the_cli(tmp_path) -> None:
    cfg = tmp_path / "config.toml"
    cfg.write_text('[asr]\nmodel = "tiny.en"\n')
    args = ["--config", str(cfg), "asr-bench", "--quick", "--voice", "espeak-1.3x"]
    r = CliRunner().invoke(app, [*args, "--snr", "20", "--cache", str(tmp_path), "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.output.strip().splitlines()[-1])
    rows = out["rows"]
    assert [(r["bias"], r["voice"]) for r in rows] == [
        (True, "espeak-1.3x"),
        (False, "espeak-1.3x"),
        (True, "all"),
        (False, "all"),
    ]
    for row in rows:
        assert row["commands"] == 6 and 0.0 <= row["wer"] <= 1.5 and row["rtf"] > 0
        kinds = ("right", "asked", "wrong", "refused", "dropped")
        assert sum(row[k] for k in kinds) == 6
    assert len(list((tmp_path / "espeak-1.3x").glob("*.wav"))) == 6
