"""PulseAudio killed and restarted under a running daemon (issue 15, item 12): the dead streams
are noticed and reported, reopened with back-off, and a spoken command is heard afterwards. The
test runs its own PulseAudio server (not the shared null sink other tests use)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from pfea_cli.audio.capture import MicSource
from pfea_cli.audio.playback import SpeakerSink
from pfea_cli.config import Config
from pfea_cli.daemon.loop import Daemon
from tests.support.voice import (
    PULSE_DEVICE,
    ScriptedHandler,
    instruction_wav,
    piper,
    stems,
    wait_for,
    whisper,
)

ROOT = Path(__file__).resolve().parents[2]


def server(pulse_dir: Path, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PFEA_PULSE_DIR": str(pulse_dir)}
    return subprocess.run(
        ["bash", str(ROOT / ".ci" / "pulse.sh"), *args], env=env, capture_output=True, timeout=30
    )


def kill_server(env: dict[str, str]) -> None:
    subprocess.run(["pulseaudio", "-k"], env={**os.environ, **env}, timeout=10)


@pytest.fixture
def own_pulse(tmp_path_factory, monkeypatch):
    if shutil.which("pulseaudio") is None:
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail("CI needs pulseaudio (apt-get install pulseaudio pulseaudio-utils)")
        pytest.skip("pulseaudio not installed")
    d = Path(f"/tmp/pfea-pulse-restart-{os.getpid()}")  # short: a socket path is <= 107 bytes
    d.mkdir(exist_ok=True)
    started = server(d)
    assert started.returncode == 0, started.stderr.decode()
    env = {"XDG_RUNTIME_DIR": str(d), "PULSE_SERVER": f"unix:{d}/pulse/native"}
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    if "sounddevice" in sys.modules:  # PortAudio read the environment when it started
        sd = sys.modules["sounddevice"]
        sd._terminate()
        sd._initialize()
    yield d, env
    kill_server(env)
    shutil.rmtree(d, ignore_errors=True)


def test_killing_and_restarting_pulseaudio_is_survived(tmp_path, own_pulse) -> None:
    pulse_dir, env = own_pulse
    handler = ScriptedHandler(("I placed the apple on the plate.",))
    d = Daemon(
        Config(),
        MicSource(PULSE_DEVICE, stall_s=2.0).open(),
        whisper("tiny.en"),
        piper(),
        SpeakerSink(PULSE_DEVICE),
        handler,
    )
    runner = threading.Thread(target=d.run, name="daemon-under-test")
    runner.start()
    try:
        wait_for(lambda: d.status.state == "listening", 15.0, "calibration")
        kill_server(env)
        wait_for(lambda: d.status.audio != "ok", 15.0, "the dead microphone to be noticed")
        assert d.status.errors >= 1 and "input device" in d.status.last_error
        assert server(pulse_dir).returncode == 0
        wait_for(lambda: d.status.audio == "ok", 40.0, "the microphone to be reopened")
        # pfea says it lost the device; its own words come back and are taken for none
        wait_for(lambda: d.idle and d.status.state == "listening", 60.0, "listening again")
        wav = instruction_wav(tmp_path / "cmd.wav", "Pick up the apple.")
        subprocess.run(
            ["paplay", "--device=pfea", str(wav)], env={**os.environ, **env}, check=True, timeout=30
        )
        wait_for(lambda: handler.commands, 90.0, "the command after the restart")
        assert stems("apple") <= stems(handler.commands[0]), handler.commands
        assert d.wait_idle(30.0)
        said = " ".join(d.speech.spoken)
        assert "lost the sound device" in said, d.speech.spoken  # told once output was back
    finally:
        d.shutdown()
        runner.join(20.0)
    assert not runner.is_alive()
