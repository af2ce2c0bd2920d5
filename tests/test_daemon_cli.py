"""The voice commands through the real typer app (agent replaced by a scripted handler)."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner
from voice_fixtures import ScriptedHandler, instruction_wav, stems

from pfea_cli.audio.capture import read_wav
from pfea_cli.cli import voice as cli_voice
from pfea_cli.cli.main import app


@pytest.fixture
def cfg_file(tmp_path):
    p = tmp_path / "config.toml"
    p.write_text(
        f'[daemon]\nsocket_path = "{tmp_path / "pfea.sock"}"\n[asr]\nmodel = "tiny.en"\n'
        f'cache_dir = "/tmp/pfea-test-cache"\n'
    )
    return p


def run(cfg_file, *args):
    return CliRunner().invoke(app, ["--config", str(cfg_file), *args])


def flat(output: str) -> str:
    """rich wraps long lines at the terminal width; compare words, not line breaks."""
    return " ".join(output.split())


def test_say_writes_a_wav(tmp_path, cfg_file) -> None:
    out = tmp_path / "hello.wav"
    r = run(cfg_file, "say", "I placed the apple on the plate.", "--out", str(out))
    assert r.exit_code == 0, r.output
    assert "piper:" in r.output and "real time" in r.output
    samples, rate = read_wav(out)
    assert rate == 22050 and 1.0 < len(samples) / rate < 5.0


def test_unknown_voice_is_one_line(cfg_file) -> None:
    r = run(cfg_file, "say", "hi", "--voice", "nobody")
    assert r.exit_code == 1
    assert "no voice 'nobody'" in flat(r.output) and "known voices: " in flat(r.output)
    assert "Traceback" not in r.output


def test_clients_without_a_daemon(cfg_file) -> None:
    for cmd in (["status"], ["send", "pick up the apple"], ["stop"], ["shutdown"]):
        r = run(cfg_file, *cmd)
        assert r.exit_code == 1
        assert "no pfea daemon at" in flat(r.output) and "pfea listen" in flat(r.output)


def test_replay_json_and_listen_wav(tmp_path, cfg_file, monkeypatch) -> None:
    handler = ScriptedHandler(("I put the banana in the bowl.",))
    monkeypatch.setattr(cli_voice, "_agent", lambda cfg, scene, seed, frames="": handler)
    wav = instruction_wav(tmp_path / "in.wav", "Put the banana in the bowl.")
    out = tmp_path / "replies.wav"
    r = run(cfg_file, "replay", str(wav), "--scene", "4", "--json", "--out", str(out))
    assert r.exit_code == 0, r.output
    result = json.loads(r.output)
    assert result["success"] is True and result["replies"] == list(handler.steps)
    assert stems("banana", "bowl") <= stems(result["transcripts"][0]["text"])
    assert read_wav(out)[0].size > 0

    said = tmp_path / "said.wav"
    r = run(cfg_file, "listen", "--wav", str(wav), "--out", str(said))
    assert r.exit_code == 0, r.output
    assert "stopped: 1 commands, 0 errors" in r.output
    assert len(handler.commands) == 2 and read_wav(said)[0].size > 0
