"""Endpointer on synthetic signals: bounds, clicks, gaps, gate, max length, re-calibration."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pfea_cli.audio.endpoint import Endpointer, State, level_dbfs
from pfea_cli.config import AudioSettings
from pfea_cli.messages import AudioChunk

RATE = 16000


def noise(seconds: float, dbfs: float, rng: np.random.Generator) -> np.ndarray:
    x = rng.standard_normal(round(seconds * RATE))
    return (x * 10 ** (dbfs / 20)).astype(np.float32)


def speechlike(seconds: float, dbfs: float, rng: np.random.Generator) -> np.ndarray:
    """Voiced-sounding burst: harmonics of 140 Hz with a 4 Hz syllable envelope that never
    drops below the threshold for long (like connected speech)."""
    t = np.arange(round(seconds * RATE)) / RATE
    tone = sum(np.sin(2 * np.pi * 140 * k * t) / k for k in range(1, 6))
    env = 0.6 + 0.4 * np.abs(np.sin(2 * np.pi * 4 * t))
    x = tone * env
    x = x / np.sqrt(np.mean(x**2)) * 10 ** (dbfs / 20)
    return (x + noise(seconds, -60, rng)).astype(np.float32)


def run(signal: np.ndarray, settings: AudioSettings | None = None, chunk: int = 1000):
    ep = Endpointer(settings or AudioSettings())
    out = []
    for i in range(0, len(signal), chunk):
        out += ep.feed(AudioChunk(signal[i : i + chunk], RATE, start_s=i / RATE))
    tail = ep.flush()
    return ep, out + ([tail] if tail else [])


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(7)


def test_level_of_full_scale_sine_is_minus_3_dbfs() -> None:
    t = np.arange(RATE) / RATE
    assert level_dbfs(np.sin(2 * np.pi * 440 * t)) == pytest.approx(-3.01, abs=0.01)
    assert level_dbfs(np.zeros(100)) == -120.0


def test_noise_speech_silence_gives_one_utterance_with_right_bounds(rng) -> None:
    sig = np.concatenate([noise(2.0, -60, rng), speechlike(1.5, -20, rng), noise(3.0, -60, rng)])
    ep, utts = run(sig)
    assert ep.noise_dbfs == pytest.approx(-60, abs=1.0)
    assert ep.threshold_dbfs == pytest.approx(-50, abs=1.0)
    assert len(utts) == 1
    (u,) = utts
    pre = AudioSettings().pre_roll_s
    assert u.start_s == pytest.approx(2.0 - pre, abs=0.05)
    assert u.end_s == pytest.approx(3.5, abs=0.05)
    # the samples really are that stretch of the stream (pre-roll + speech + a short tail)
    first = round(u.start_s * RATE)
    np.testing.assert_array_equal(u.samples[:1000], sig[first : first + 1000])
    assert u.seconds == pytest.approx(1.5 + 2 * pre, abs=0.1)


def test_threshold_never_below_floor() -> None:
    ep, utts = run(np.zeros(RATE * 2, dtype=np.float32))
    assert ep.noise_dbfs == -120.0
    assert ep.threshold_dbfs == AudioSettings().threshold_floor_dbfs
    assert utts == []


def test_short_clicks_are_ignored(rng) -> None:
    parts = [noise(1.5, -60, rng)]
    for _ in range(4):  # 20 ms knocks, 0.5 s apart
        parts += [speechlike(0.02, -10, rng), noise(0.5, -60, rng)]
    parts.append(noise(2.5, -60, rng))
    ep, utts = run(np.concatenate(parts))
    assert utts == []
    assert ep.state is State.QUIET


def test_two_commands_two_and_a_half_seconds_apart_are_two_utterances(rng) -> None:
    sig = np.concatenate(
        [
            noise(1.2, -55, rng),
            speechlike(1.0, -25, rng),
            noise(2.5, -55, rng),
            speechlike(0.8, -25, rng),
            noise(2.5, -55, rng),
        ]
    )
    _, utts = run(sig)
    assert len(utts) == 2
    assert utts[0].end_s == pytest.approx(2.2, abs=0.05)
    assert utts[1].start_s == pytest.approx(4.7 - 0.3, abs=0.05)
    assert utts[1].end_s == pytest.approx(5.5, abs=0.05)


def test_pause_shorter_than_silence_end_keeps_one_utterance(rng) -> None:
    sig = np.concatenate(
        [
            noise(1.0, -60, rng),
            speechlike(0.6, -20, rng),
            noise(1.5, -60, rng),
            speechlike(0.6, -20, rng),
            noise(2.5, -60, rng),
        ]
    )
    _, utts = run(sig)
    assert len(utts) == 1
    assert utts[0].end_s == pytest.approx(3.7, abs=0.05)


def test_chunk_size_does_not_change_the_result(rng) -> None:
    sig = np.concatenate([noise(1.5, -60, rng), speechlike(1.0, -20, rng), noise(2.5, -60, rng)])
    a = run(sig, chunk=160)[1]
    b = run(sig, chunk=4096)[1]
    assert [(u.start_s, u.end_s) for u in a] == [(u.start_s, u.end_s) for u in b]


def test_max_length_cuts_and_recalibrates(rng) -> None:
    settings = dataclasses.replace(AudioSettings(), max_utterance_s=3.0)
    # A fan switches on and stays on: without a cut this would be one endless utterance.
    sig = np.concatenate([noise(1.0, -70, rng), noise(8.0, -30, rng)])
    ep, utts = run(sig, settings)
    assert len(utts) == 1
    assert utts[0].end_s - (utts[0].start_s + settings.pre_roll_s) == pytest.approx(3.0, abs=0.05)
    assert ep.noise_dbfs == pytest.approx(-30, abs=1.0)
    assert ep.state is State.QUIET


def test_recalibration_follows_a_drifting_floor(rng) -> None:
    settings = dataclasses.replace(AudioSettings(), recalibrate_after_s=3.0)
    sig = np.concatenate([noise(1.0, -45, rng), noise(4.0, -70, rng)])
    ep, _ = run(sig, settings)
    assert ep.noise_dbfs == pytest.approx(-70, abs=1.0)
    assert ep.threshold_dbfs == pytest.approx(-50, abs=0.01)  # the floor


def test_gate_closed_while_speaking_plus_tail(rng) -> None:
    ep = Endpointer(AudioSettings())
    sig = np.concatenate([noise(1.0, -60, rng), speechlike(1.0, -20, rng), noise(2.5, -60, rng)])
    out = []
    t = 0
    step = 800
    for i in range(0, len(sig), step):
        now = i / RATE
        # pfea talks from 1.0 s to 1.8 s; its tail (0.3 s) covers the rest of the burst
        ep.hold(1.0 <= now < 1.8)
        out += ep.feed(AudioChunk(sig[i : i + step], RATE, start_s=now))
        t = now
    assert t > 4.0
    assert out == [] and ep.flush() is None


def test_wrong_rate_is_a_clear_error() -> None:
    ep = Endpointer(AudioSettings())
    with pytest.raises(ValueError, match="resample"):
        ep.feed(AudioChunk(np.zeros(10, dtype=np.float32), 8000))


def test_gate_closing_mid_utterance_hands_on_what_was_said(rng) -> None:
    ep = Endpointer(AudioSettings())
    sig = np.concatenate([noise(1.0, -60, rng), speechlike(0.8, -20, rng), noise(3.0, -60, rng)])
    out = []
    step = 800
    for i in range(0, len(sig), step):
        now = i / RATE
        ep.hold(now >= 1.6)  # pfea starts talking 0.6 s into the person's command
        out += ep.feed(AudioChunk(sig[i : i + step], RATE, start_s=now))
    assert len(out) == 1
    assert out[0].end_s == pytest.approx(1.6, abs=0.05)
