"""Home Assistant's voice stack end to end: `pfea replay` with both engines on the real Wyoming
servers (wyoming-faster-whisper, wyoming-piper on loopback, local weights), and `pfea serve
--wyoming` as a process, answering the wyoming client library, stopped and started again."""

from __future__ import annotations

import json
import signal
import subprocess
import time

import pytest
from typer.testing import CliRunner

from pfea_cli.audio.capture import read_wav, resample
from pfea_cli.cli.main import app
from tests.support.cli import flat
from tests.support.voice import instruction_wav, stems, utterance, whisper
from tests.support.wyoming_servers import Server, describe, free_port, handle, serve_command

pytestmark = pytest.mark.slow


def wyoming_config(tmp_path, asr_uri: str, tts_uri: str):
    (tmp_path / "voices").mkdir()
    (tmp_path / "voices" / "ha.toml").write_text(f'engine = "wyoming"\nuri = "{tts_uri}"\n')
    cfg = tmp_path / "config.toml"
    cfg.write_text(
        f'[asr]\nengine = "wyoming"\nuri = "{asr_uri}"\ntimeout_s = 60.0\n'
        f'[tts]\nvoice = "ha"\nvoices_dir = "{tmp_path / "voices"}"\nfallback_voice = ""\n'
        "timeout_s = 60.0\n"
    )
    return cfg


def test_replay_with_both_engines_on_wyoming(tmp_path, wyoming_asr, wyoming_tts) -> None:
    cfg = wyoming_config(tmp_path, wyoming_asr.uri, wyoming_tts.uri)
    wav = instruction_wav(tmp_path / "instruction.wav", "Place the fruits onto the plate.")
    out = tmp_path / "replies.wav"
    r = CliRunner().invoke(
        app, ["--config", str(cfg), "replay", str(wav), "--scene", "4", "--out", str(out), "--json"]
    )
    assert r.exit_code == 0, r.output
    result = json.loads(r.output[r.output.index("{") :])  # pybullet prints a banner first
    assert result["success"] is True and result["errors"] == 0, result
    (heard,) = result["transcripts"]
    assert heard["engine"] == "wyoming/faster-whisper"
    assert stems("place", "fruits", "plate") <= stems(heard["text"]), heard
    steps = [line for line in result["replies"] if line.startswith("Step ")]
    assert len(steps) >= 2
    said, rate = read_wav(out)  # spoken by wyoming-piper
    spoken = stems(whisper("tiny.en").transcribe(utterance(resample(said, rate, 16000))).text)
    fruits = stems(*steps) & {"apple", "banana", "orange", "pear"}
    assert fruits - {"pear"} <= spoken and "plate" in spoken, spoken  # 'pear' sounds like 'pair'


def test_replay_with_the_asr_server_down_is_one_line(tmp_path) -> None:
    uri = f"tcp://127.0.0.1:{free_port()}"
    cfg = tmp_path / "config.toml"
    cfg.write_text(f'[asr]\nengine = "wyoming"\nuri = "{uri}"\n')
    wav = instruction_wav(tmp_path / "in.wav", "Stop.")
    r = CliRunner().invoke(app, ["--config", str(cfg), "replay", str(wav)])
    assert r.exit_code == 1 and "Traceback" not in r.output
    assert f"error: Wyoming speech-to-text server {uri}: cannot connect (refused)" in flat(r.output)
    assert "start it or fix [asr] uri" in flat(r.output)


def test_serve_handles_transcripts_and_comes_back_after_a_restart(tmp_path) -> None:
    cfg = tmp_path / "config.toml"
    cfg.write_text("")
    port = free_port()
    uri = f"tcp://127.0.0.1:{port}"
    with Server(serve_command(cfg, uri), port, tmp_path / "serve.log") as server:
        server.start()
        assert describe(port).handle[0].name == "pfea"
        kind, text, _ = handle(port, "Put the apple on the red plate.")
        assert kind == "handled" and "the apple is on the red plate" in text.lower(), text
        kind, text, _ = handle(port, "sing a song")
        assert kind == "not-handled" and text.startswith("I can't sing a song"), text
        proc = server.proc
        assert proc is not None
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=60) == 0, server.tail()
        server.proc = None
        log = server.tail(4000)
        assert "heard: Put the apple on the red plate. -> handled:" in flat(log)
        assert "stopped: 2 commands" in log
        with pytest.raises(OSError):  # down: Home Assistant gets a connection error
            handle(port, "stop")

        server.start()  # the same port again, a fresh scene: the apple is back on the table
        kind, text, _ = handle(port, "Put the apple on the red plate.")
        assert kind == "handled" and "the apple is on the red plate" in text.lower(), text
        assert handle(port, "stop")[:2] == ("handled", "Stopping.")


def test_serve_with_a_bad_uri_fails_at_once_in_one_line(tmp_path) -> None:
    cfg = tmp_path / "config.toml"
    cfg.write_text("")
    t0 = time.monotonic()
    proc = subprocess.run(
        serve_command(cfg, "0.0.0.0:10700"), capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert proc.stderr.strip().splitlines()[-1] == (  # after pybullet's build-time banner
        "error: --wyoming must look like tcp://HOST:PORT or unix:///PATH, not '0.0.0.0:10700'"
    )
    assert time.monotonic() - t0 < 60  # before any scene is built
