"""`pfea doctor`'s audio checks on the PulseAudio null sink (.ci/pulse.sh): its devices, the level
of noise played into it as the endpointer would measure it, digital silence, a device name that
is not there, and a machine with no audio device at all."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pfea_cli.audio.playback import write_wav
from pfea_cli.config import AudioSettings, Config, replace
from pfea_cli.doctor import audio
from pfea_cli.doctor.report import Context
from tests.support.voice import PULSE_DEVICE


def _by_name(checks):
    return {c.name: c for c in checks}


def test_the_null_sink_devices_are_found(pulse) -> None:
    cfg = replace(Config(), "audio", device=PULSE_DEVICE, output_device=PULSE_DEVICE)
    c = _by_name(audio.checks(Context(cfg, quick=True)))
    assert list(c) == ["input device", "output device"]
    assert c["input device"].status == "ok" and c["output device"].status == "ok"
    assert c["input device"].found.startswith("pulse ([audio] device = 'pulse')")


def test_noise_in_the_room_sets_the_threshold_the_endpointer_would(pulse, tmp_path) -> None:
    rng = np.random.default_rng(0)
    noise = write_wav(tmp_path / "noise.wav", rng.standard_normal(16000 * 20) * 0.01, 16000)
    player = subprocess.Popen(["paplay", "--device=pfea", str(noise)], env={**os.environ, **pulse})
    try:
        c = audio.input_level(AudioSettings(device=PULSE_DEVICE))
    finally:
        player.terminate()
        player.wait(10)
    assert c.status == "ok", c
    assert -43.0 < c.data["noise_dbfs"] < -37.0  # noise at -40 dBFS RMS, through the sink
    assert c.data["threshold_dbfs"] == pytest.approx(c.data["noise_dbfs"] + 10.0, abs=0.11)
    assert "the endpointer would start recording above" in c.found


def test_digital_silence_is_a_warning_naming_the_fix(pulse) -> None:
    c = audio.input_level(AudioSettings(device=PULSE_DEVICE))  # nothing plays into the sink
    assert c.status == "warn" and "digital silence" in c.found
    assert c.data["threshold_dbfs"] == -50.0  # the floor
    assert "unmute the microphone" in c.fix and "[audio] device" in c.fix


def test_a_device_that_is_not_there_lists_the_ones_that_are(pulse) -> None:
    cfg = replace(Config(), "audio", device="no-such-mic", output_device=PULSE_DEVICE)
    c = _by_name(audio.checks(Context(cfg)))
    assert c["input device"].status == "fail" and "'no-such-mic'" in c["input device"].found
    assert c["input device"].fix.startswith("set [audio] device to one of: ")
    assert "pulse" in c["input device"].fix
    assert c["input level"].status == "skip"


def test_a_wav_in_and_out_needs_no_device() -> None:
    c = audio.checks(Context(Config(), mic=False, speaker=False, quick=True))
    assert [x.status for x in c] == ["skip", "skip"]


def test_no_audio_device_at_all(tmp_path) -> None:
    """A PulseAudio that is not running and no sound card: PortAudio sees nothing."""
    if Path("/dev/snd").exists():
        pytest.skip("this machine has sound cards: PortAudio sees them whatever pulse does")
    env = {**os.environ, "PULSE_SERVER": f"unix:{tmp_path}/none", "XDG_RUNTIME_DIR": str(tmp_path)}
    cmd = [sys.executable, "-m", "pfea_cli.cli.main", "doctor", "--only", "audio", "--json"]
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 1, r.stderr
    c = {x["check"]: x for x in json.loads(r.stdout)}
    assert c["input device"]["status"] == "fail"
    assert c["input device"]["found"] == "no input device: PortAudio sees none"
    assert "connect a microphone" in c["input device"]["fix"]
    assert c["output device"]["status"] == "fail"
