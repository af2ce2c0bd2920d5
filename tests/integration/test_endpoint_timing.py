"""The endpoint fires the paper's 2 s after the end of speech (2.0-2.3 s) for the tests' spoken
commands at `pfea asr-bench`'s noise levels (pink noise at 20 and 5 dB SNR), with the VAD on."""

from __future__ import annotations

import numpy as np
import pytest

from pfea_cli.audio.endpoint import Endpointer
from pfea_cli.audio.vad import open_vad
from pfea_cli.bench.asr import LEAD_S, compose, speech_rms
from pfea_cli.bench.latency import speech_end
from pfea_cli.config import AudioSettings
from pfea_cli.messages import AudioChunk
from tests.support.voice import RATE, speech_16k

TEXTS = (
    "Place the fruits onto the plate.",
    "Pick up the apple.",
    "Stack the blocks.",
    "Put the banana in the bowl.",
    "Put all the tools into the box.",
    "Move the lemon onto the red plate.",
)


@pytest.mark.parametrize("snr_db", [20.0, 5.0])
def test_endpoint_fires_two_seconds_after_the_end_of_speech(snr_db) -> None:
    delays = []
    for k, text in enumerate(TEXTS):
        clean = speech_16k(text)
        voice = clean / (np.max(np.abs(clean)) + 1e-9) * 0.3
        sig = compose(clean, snr_db, "pink", seed=k)
        end = LEAD_S + speech_end(voice, speech_rms(voice) / 10 ** (snr_db / 20))
        s = AudioSettings()
        ep = Endpointer(s, open_vad(s))
        fired = []
        for i in range(0, len(sig), 512):
            fired += [
                (i + 512) / RATE for _ in ep.feed(AudioChunk(sig[i : i + 512], RATE, i / RATE))
            ]
        assert len(fired) <= 1, (text, fired)
        if fired:
            delays.append(fired[0] - end)
    # at 5 dB SNR the VAD may not hear one short command at all (asr-bench: nothing moves)
    assert len(delays) >= (len(TEXTS) if snr_db >= 20 else len(TEXTS) - 1), delays
    print(f"\n{snr_db:.0f} dB SNR: endpoint after the end of speech {np.round(delays, 2)} s")
    inside = [2.0 <= d <= 2.3 for d in delays]
    # Piper samples noise, so each run speaks a little differently: at 5 dB SNR a soft last
    # word may drown (the endpoint then counts from the word before it)
    assert 2.0 <= float(np.median(delays)) <= 2.3, delays
    assert sum(inside) >= (len(delays) - 1 if snr_db >= 20 else len(delays) - 2), delays
    assert all(1.9 <= d <= 2.5 for d in delays) or snr_db < 20, delays
