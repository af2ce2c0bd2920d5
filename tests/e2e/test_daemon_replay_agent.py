"""WAV replay end to end with the real agent: a spoken instruction (Piper + room noise +
silences) -> endpoint -> Whisper -> AgentSession in the simulator -> Piper replies in a WAV,
which transcribe back to the step messages."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from pfea_cli.audio.capture import read_wav, resample
from pfea_cli.cli.main import app
from tests.support.voice import instruction_wav, stems, utterance, whisper

pytest.importorskip("pfea_cli.rigs.session")


@pytest.mark.slow
def test_replay_places_the_fruits_and_speaks_each_step(tmp_path) -> None:
    wav = instruction_wav(tmp_path / "instruction.wav", "Place the fruits onto the plate.")
    cfg = tmp_path / "config.toml"
    cfg.write_text('[asr]\nmodel = "tiny.en"\ncache_dir = "/tmp/pfea-test-cache"\n')
    out = tmp_path / "replies.wav"
    r = CliRunner().invoke(
        app, ["--config", str(cfg), "replay", str(wav), "--scene", "4", "--out", str(out), "--json"]
    )
    assert r.exit_code == 0, r.output
    result = json.loads(r.output[r.output.index("{") :])  # pybullet prints a banner first
    assert result["success"] is True and result["errors"] == 0
    assert stems("place", "fruits", "plate") <= stems(result["transcripts"][0]["text"])
    steps = [line for line in result["replies"] if line.startswith("Step ")]
    assert len(steps) >= 2
    said, rate = read_wav(out)
    heard = stems(whisper("tiny.en").transcribe(utterance(resample(said, rate, 16000))).text)
    fruits = stems(*steps) & {"apple", "banana", "orange", "pear"}
    # 'pear' and 'pair' sound the same; every other fruit placed must be heard by name
    assert fruits - {"pear"} <= heard, heard
    assert "plate" in heard
