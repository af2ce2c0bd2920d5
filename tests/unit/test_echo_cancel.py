"""The echo canceller's reference must run ahead of the microphone: the adaptive filter models
the echo as the reference delayed. Taken behind (as it was), an echo that arrives with no delay
came before its reference and pfea's voice went down by a few dB only."""

from __future__ import annotations

import numpy as np
import pytest

from pfea_cli.audio.echo import EchoCanceller, Reference
from pfea_cli.audio.endpoint import level_dbfs
from pfea_cli.messages import AudioChunk

RATE = 16000


def _attenuation_db(delay_s: float) -> float:
    """Cancel 4 s of band-limited noise heard `delay_s` after it played; dB over the last 2 s."""
    rng = np.random.default_rng(3)
    played = np.convolve(rng.standard_normal(4 * RATE), np.ones(4) / 4, "same") * 0.05
    ref = Reference(RATE)
    t0 = 100.0
    for i in range(0, len(played), 2048):  # as the speaker reports its blocks
        ref.add(t0 + i / RATE, played[i : i + 2048].astype(np.float32))
    lag = round(delay_s * RATE)
    heard = np.concatenate([np.zeros(lag), played])[: len(played)] * 0.8
    aec = EchoCanceller(ref)
    before, after = [], []
    for i in range(0, len(heard), 512):
        chunk = AudioChunk(heard[i : i + 512].astype(np.float32), RATE, i / RATE)
        out = aec.cancel(chunk, t0 + i / RATE)
        if i >= 2 * RATE:
            before.append(level_dbfs(chunk.samples))
            after.append(level_dbfs(out.samples))
    return float(np.median(np.array(after) - np.array(before)))


@pytest.mark.parametrize("delay_s", [0.0, 0.005, 0.06])
def test_an_echo_heard_at_once_or_later_is_taken_down(delay_s) -> None:
    assert _attenuation_db(delay_s) < -20.0
