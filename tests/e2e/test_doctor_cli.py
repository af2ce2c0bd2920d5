"""`pfea doctor` and `pfea listen`'s start through the real typer app: the default simulated set-up
has nothing broken, --json is one object per check, an injected failure is a ✗ with its fix and
exit code 1, and `pfea listen` says what is missing in one line before it starts anything."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from pfea_cli.cli.doctor import preflight
from pfea_cli.cli.main import app
from pfea_cli.doctor.report import AREAS
from tests.support.cli import flat


def run(*args: str):
    return CliRunner().invoke(app, list(args), terminal_width=300)


def test_the_default_simulated_setup_has_nothing_broken(pulse, monkeypatch) -> None:
    monkeypatch.delenv("PFEA_CONFIG", raising=False)
    r = run("doctor")
    assert r.exit_code == 0, r.output
    lines = r.output.strip().splitlines()
    checks, summary = lines[:-1], lines[-1]
    assert all(line[0] in "✓!–" for line in checks), r.output
    assert {line.split()[1] for line in checks} == set(AREAS)
    assert "0 ✗" in summary and "nothing this config needs is broken" in summary
    for unused in ("llm    endpoint", "camera realsense", "camera calibration", "arm    jaka"):
        assert any(line.startswith(f"– {unused}") for line in checks), unused


def test_json_is_one_object_per_check(pulse, tmp_path) -> None:
    r = run("doctor", "--json", "--only", "config,tts,arm,camera")
    assert r.exit_code == 0, r.output
    checks = json.loads(r.output)
    areas = [c["area"] for c in checks]
    assert areas == ["config", "tts", "tts", "arm", "arm", "camera", "camera"]
    keys = {"area", "check", "status", "mark", "needed", "found", "fix"}
    assert all(keys <= set(c) for c in checks)
    status = {c["check"]: c["status"] for c in checks}
    assert status["realsense"] == "warn"  # asked for with --only, not installed: only a '!'
    assert status["calibration"] == "skip" and status["simulator"] == "ok"


def test_an_injected_failure_is_a_cross_with_its_fix_and_exit_one(tmp_path) -> None:
    cfg = tmp_path / "config.toml"
    cfg.write_text(f'[asr]\nmodel = "{tmp_path / "whisper"}"\n[audio]\nrate = 44100\n')
    r = run("--config", str(cfg), "doctor", "--only", "asr,config")
    assert r.exit_code == 1, r.output
    out = r.output.splitlines()
    assert any(
        line.startswith("✗ asr    weights") and 'fix: set [asr] model = "base"' in line
        for line in out
    ), r.output
    assert any(
        line.startswith("✗ config audio.rate") and "fix: set [audio] rate = 16000" in line
        for line in out
    ), r.output


def test_a_config_file_that_does_not_load_is_a_cross() -> None:
    r = run("--config", "/nonexistent/pfea.toml", "doctor", "--json")
    assert r.exit_code == 1
    (c,) = json.loads(r.output)
    assert c["area"] == "config" and c["status"] == "fail" and "not found" in c["found"]


def test_only_an_unknown_area_is_a_usage_error() -> None:
    r = run("doctor", "--only", "audio,mic")
    assert r.exit_code == 2
    assert "unknown area 'mic' in --only; known: config,audio,asr" in flat(r.output)


def test_listen_stops_at_once_with_one_line_naming_the_fix(tmp_path) -> None:
    cfg = tmp_path / "config.toml"
    cfg.write_text(
        f'[asr]\nmodel = "{tmp_path / "whisper"}"\n'
        f'[daemon]\nsocket_path = "{tmp_path / "pfea.sock"}"\n'
    )
    wav = tmp_path / "in.wav"
    r = run("--config", str(cfg), "listen", "--wav", str(wav), "--out", str(tmp_path / "o.wav"))
    assert r.exit_code == 1, r.output
    (line,) = r.output.strip().splitlines()
    assert line.startswith("pfea doctor: ✗ asr weights:")
    assert 'fix: set [asr] model = "base"' in line and "audio" not in line  # --wav / --out


def test_listen_says_what_falls_back_and_goes_on(tmp_path, capsys, monkeypatch) -> None:
    from pfea_cli.cli import common as cli_common

    (tmp_path / "gone.toml").write_text(f'engine = "piper"\nmodel = "{tmp_path / "x.onnx"}"\n')
    (tmp_path / "espeak.toml").write_text('engine = "espeak"\n')
    cfg = tmp_path / "config.toml"
    cfg.write_text(f'[tts]\nvoices_dir = "{tmp_path}"\n[asr]\nmodel = "tiny.en"\n')
    monkeypatch.setattr(cli_common.STATE, "config_path", str(cfg))
    preflight(voice="gone", wav=tmp_path / "in.wav", out=tmp_path / "out.wav")  # no exit
    err = capsys.readouterr().err
    assert err.startswith("pfea doctor: ! tts voice: gone (piper") and len(err.splitlines()) == 1
    assert "pfea speaks with 'espeak' instead" in err
