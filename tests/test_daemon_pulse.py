"""Real audio streams: a PulseAudio null sink (.ci/pulse.sh) gives sounddevice a real input (the
sink's monitor) and output (the sink). A WAV is played into the sink while the daemon records
from the monitor; pfea's replies go into the same sink, so its own voice reaches its microphone
and the echo gate is tested for real. Fails under CI=true without the sink; skips elsewhere."""

from __future__ import annotations

import shutil
import subprocess
import sys
import threading
import time

import pytest
from typer.testing import CliRunner
from voice_fixtures import (
    ScriptedHandler,
    instruction_wav,
    piper,
    require_pulse,
    stems,
    whisper,
)

from pfea_cli.audio.capture import MicSource
from pfea_cli.audio.playback import SpeakerSink
from pfea_cli.config import Config, DaemonSettings
from pfea_cli.daemon.loop import Daemon

DEVICE = "pulse"  # the ALSA plugin device that talks to $PULSE_SERVER


@pytest.fixture
def pulse(monkeypatch):
    env = require_pulse()
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    if "sounddevice" in sys.modules:  # PortAudio read the environment when it started
        sd = sys.modules["sounddevice"]
        sd._terminate()
        sd._initialize()
    return env


def play(wav, env) -> None:
    player = shutil.which("paplay")
    assert player, "paplay missing: apt-get install pulseaudio-utils"
    subprocess.run([player, "--device=pfea", str(wav)], env={**env}, check=True, timeout=60)


def wait_for(pred, timeout_s: float, what: str) -> None:
    end = time.monotonic() + timeout_s
    while not pred():
        assert time.monotonic() < end, f"timed out waiting for {what}"
        time.sleep(0.05)


def start(tmp_path, handler) -> tuple[Daemon, threading.Thread, Config]:
    cfg = Config(daemon=DaemonSettings(socket_path=str(tmp_path / "pfea.sock")))
    d = Daemon(
        cfg,
        MicSource(DEVICE).open(),
        whisper("tiny.en"),
        piper(),
        SpeakerSink(DEVICE),
        handler,
        socket_path=cfg.daemon.socket_path,
    )
    t = threading.Thread(target=d.run, name="daemon-under-test")
    t.start()
    wait_for(lambda: d.status.state == "listening", 10.0, "calibration")
    return d, t, cfg


def cli(cfg_path, *args) -> str:
    from pfea_cli.cli.main import app

    result = CliRunner().invoke(app, ["--config", str(cfg_path), *args])
    assert result.exit_code == 0, result.output
    return result.output


def test_listen_on_the_null_sink_carries_out_a_command_and_ignores_its_own_voice(
    tmp_path, pulse
) -> None:
    wav = instruction_wav(tmp_path / "cmd.wav", "Place the fruits onto the plate.")
    handler = ScriptedHandler(("I placed the apple on the plate.", "All fruits are on the plate."))
    d, runner, _ = start(tmp_path, handler)
    try:
        play(wav, pulse)
        wait_for(lambda: handler.commands, 15.0, "the command")
        assert stems("place", "fruits", "plate") <= stems(handler.commands[0])
        assert d.wait_idle(20.0)
        assert d.speech.spoken == list(handler.steps)  # played into the sink the mic records
        time.sleep(2.6)  # long enough for an echo to have ended as an utterance
        assert d.status.utterances == 1, d.record.transcripts
        assert len(handler.commands) == 1
        lat = d.status.latency_s
        assert 0 < lat["endpoint_to_reply"] < 10
        print(f"\nlatency over PulseAudio: {lat}")
    finally:
        d.shutdown()
        runner.join(15.0)
    assert not runner.is_alive()


def test_pfea_stop_and_shutdown_over_the_socket_while_it_moves(tmp_path, pulse) -> None:
    wav = instruction_wav(tmp_path / "cmd.wav", "Stack the blocks.")
    handler = ScriptedHandler(("I stacked the blocks.",), move_s=60.0)
    d, runner, cfg = start(tmp_path, handler)
    cfg_path = tmp_path / "config.toml"
    cfg_path.write_text(f'[daemon]\nsocket_path = "{cfg.daemon.socket_path}"\n')
    try:
        play(wav, pulse)
        assert handler.started.wait(15.0)
        assert "acting" in cli(cfg_path, "status")
        assert "stop sent" in cli(cfg_path, "stop")
        assert handler.stops == 1
        assert d.wait_idle(10.0) and d.record.results == [False]
        assert "shutting down" in cli(cfg_path, "shutdown")
        runner.join(15.0)
        assert not runner.is_alive()
    finally:
        d.shutdown()
        runner.join(15.0)


def test_devices_lists_the_pulse_device(tmp_path, pulse) -> None:
    cfg_path = tmp_path / "config.toml"
    cfg_path.write_text("")
    out = cli(cfg_path, "devices")
    assert "pulse" in out


@pytest.mark.slow
def test_pfea_listen_with_the_agent_over_the_null_sink(tmp_path, pulse) -> None:
    """`pfea listen` as users run it (own process, real agent in the simulator): it hears the
    instruction from the sink's monitor, places the fruits, speaks into the sink without hearing
    itself, and stops on `pfea shutdown`."""
    import json
    import os

    pytest.importorskip("pfea_cli.rigs.session")
    wav = instruction_wav(tmp_path / "cmd.wav", "Place the fruits onto the plate.")
    cfg_path = tmp_path / "config.toml"
    cfg_path.write_text(
        f'[asr]\nmodel = "tiny.en"\ncache_dir = "/tmp/pfea-test-cache"\n'
        f'[daemon]\nsocket_path = "{tmp_path / "pfea.sock"}"\n'
    )
    cmd = [
        sys.executable,
        "-m",
        "pfea_cli.cli.main",
        "--config",
        str(cfg_path),
        "listen",
        "--scene",
        "4",
        "--device",
        DEVICE,
        "--output-device",
        DEVICE,
    ]
    log = tmp_path / "listen.log"  # a file, not a pipe nobody reads: a full pipe blocks pfea
    with open(log, "w") as out:
        proc = subprocess.Popen(
            cmd, env={**os.environ, **pulse}, stdout=out, stderr=subprocess.STDOUT
        )

    def status() -> dict:
        return json.loads(cli(cfg_path, "status", "--json"))

    def up() -> bool:
        assert proc.poll() is None, log.read_text()
        try:
            return status()["state"] == "listening"
        except AssertionError:
            return False

    try:
        wait_for(up, 60.0, "pfea listen to start")
        play(wav, pulse)
        wait_for(lambda: status()["commands"] == 1, 15.0, "the command")
        wait_for(lambda: status()["state"] == "listening", 60.0, "the task and its replies")
        time.sleep(2.6)  # pfea's own voice went into the sink it records: it must not be a command
        s = status()
        assert s["utterances"] == 1 and s["errors"] == 0, s
        assert stems("place", "fruits", "plate") <= stems(s["heard"])
        assert "plate" in s["last_reply"]
        print(f"\npfea listen latency: {s['latency_s']}")
        assert "shutting down" in cli(cfg_path, "shutdown")
        t0 = time.monotonic()
        try:
            assert proc.wait(30.0) == 0, log.read_text()
        except subprocess.TimeoutExpired:
            pytest.fail(f"pfea listen still running 30 s after shutdown:\n{log.read_text()}")
        print(f"shutdown took {time.monotonic() - t0:.1f} s")
    finally:
        if proc.poll() is None:
            proc.terminate()
            proc.wait(10.0)
