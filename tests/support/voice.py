"""Helpers shared by the voice tests: WAV fixtures made with the embedded voice, cached engines,
a scripted command handler, and the PulseAudio null sink used by the real-stream tests (the
`pulse` fixture over it is in tests/conftest.py)."""

from __future__ import annotations

import functools
import os
import shutil
import subprocess
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from pfea_cli.audio.capture import resample
from pfea_cli.audio.playback import write_wav
from pfea_cli.config import AsrSettings, TtsSettings
from pfea_cli.messages import Utterance

RATE = 16000
CACHE = Path(os.environ.get("PFEA_TEST_CACHE", "/tmp/pfea-test-cache"))


@functools.cache
def piper():
    from pfea_cli.speech.tts import build_speaker, load_voice

    settings = TtsSettings(variation=0.0)  # the same words sound the same in every run
    return build_speaker(load_voice("joe", settings), settings)


@functools.cache
def whisper(model: str = "tiny.en"):
    from pfea_cli.speech.asr import build_transcriber

    return build_transcriber(AsrSettings(model=model, cache_dir=str(CACHE)))


def speech_16k(text: str) -> np.ndarray:
    audio = piper().synthesize(text)
    return resample(audio.samples, audio.rate, RATE)


def instruction(
    text: str,
    lead_s: float = 1.5,
    trail_s: float = 2.6,
    noise_dbfs: float = -55.0,
    gain: float = 0.5,
    seed: int = 0,
) -> np.ndarray:
    """Piper speech with room noise and leading/trailing silence, at 16 kHz."""
    rng = np.random.default_rng(seed)
    voice = speech_16k(text) * gain
    sig = np.concatenate([np.zeros(round(lead_s * RATE)), voice, np.zeros(round(trail_s * RATE))])
    sig = sig + rng.standard_normal(len(sig)) * 10 ** (noise_dbfs / 20)
    return sig.astype(np.float32)


def instruction_wav(path: Path, *texts: str, gap_s: float = 2.6, **kw) -> Path:
    """One WAV with each text spoken in turn, `gap_s` of noise between them."""
    parts = [
        instruction(t, lead_s=1.5 if i == 0 else 0.0, trail_s=gap_s, seed=i, **kw)
        for i, t in enumerate(texts)
    ]
    return write_wav(path, np.concatenate(parts), RATE)


def utterance(samples: np.ndarray) -> Utterance:
    return Utterance(samples.astype(np.float32), RATE, 0.0, len(samples) / RATE)


def words(text: str) -> list[str]:
    return "".join(c.lower() if c.isalnum() else " " for c in text).split()


def stems(*texts: str) -> set[str]:
    """Words without a plural 's': Piper's voice varies from run to run (it samples noise), and
    'fruits' is sometimes heard as 'fruit'."""
    return {w[:-1] if len(w) > 3 and w.endswith("s") else w for t in texts for w in words(t)}


class ScriptedHandler:
    """A command handler for tests: reports fixed steps; `move_s` > 0 simulates a motion that
    stop() cuts short. Records what it was asked to do."""

    def __init__(
        self,
        steps: tuple[str, ...] = ("I placed the apple on the plate.",),
        move_s: float = 0.0,
        fail_on: str = "",
    ) -> None:
        self.steps = steps
        self.move_s = move_s
        self.fail_on = fail_on
        self.commands: list[str] = []
        self.stops = 0
        self.started = threading.Event()
        self._stop = threading.Event()

    def handle(self, text: str, report: Callable[[str], None]) -> bool:
        self.commands.append(text)
        self._stop.clear()
        self.started.set()
        if self.fail_on and self.fail_on in text.lower():
            raise RuntimeError("the planner is unreachable")
        for step in self.steps:
            if self.move_s and self._stop.wait(self.move_s):
                report("Stopped.")
                return False
            report(step)
        return True

    def stop(self) -> None:
        self.stops += 1
        self._stop.set()


# -- PulseAudio null sink ----------------------------------------------------------------------

PULSE_DIR = Path(os.environ.get("PFEA_PULSE_DIR", "/tmp/pfea-pulse"))
"""Where .ci/pulse.sh puts the server's socket (XDG_RUNTIME_DIR for pulseaudio)."""


def pulse_env() -> dict[str, str]:
    return {"XDG_RUNTIME_DIR": str(PULSE_DIR), "PULSE_SERVER": f"unix:{PULSE_DIR}/pulse/native"}


def pulse_ready() -> str:
    """Empty when the null sink 'pfea' is up; else why not."""
    if shutil.which("pactl") is None:
        return "pactl not installed (apt-get install pulseaudio-utils pulseaudio)"
    env = {**os.environ, **pulse_env()}
    try:
        out = subprocess.run(
            ["pactl", "list", "short", "sinks"], env=env, capture_output=True, text=True, timeout=5
        )
    except subprocess.TimeoutExpired:
        return "pactl timed out"
    if out.returncode != 0:
        why = (out.stderr.strip().splitlines() or ["?"])[0]
        return f"no PulseAudio server at {PULSE_DIR} (run .ci/pulse.sh): {why}"
    if "pfea" not in out.stdout.split():
        return "PulseAudio is running but has no null sink 'pfea' (run .ci/pulse.sh)"
    return ""


def require_pulse() -> dict[str, str]:
    """The env for talking to the null sink; fails under CI=true, skips elsewhere."""
    why = pulse_ready()
    if why:
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(f"CI needs the PulseAudio null sink: {why}")
        pytest.skip(f"no PulseAudio null sink: {why}")
    return pulse_env()


PULSE_DEVICE = "pulse"  # the ALSA plugin device that talks to $PULSE_SERVER


def play(wav, env) -> None:
    player = shutil.which("paplay")
    assert player, "paplay missing: apt-get install pulseaudio-utils"
    subprocess.run([player, "--device=pfea", str(wav)], env={**env}, check=True, timeout=60)


def wait_for(pred, timeout_s: float, what: str) -> None:
    end = time.monotonic() + timeout_s
    while not pred():
        assert time.monotonic() < end, f"timed out waiting for {what}"
        time.sleep(0.05)
