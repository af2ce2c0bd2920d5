"""The echo canceller's reference must run ahead of the microphone: the adaptive filter models
the echo as the reference delayed. Taken behind (as it was), an echo that arrives with no delay
came before its reference and pfea's voice went down by a few dB only."""

from __future__ import annotations

from collections import deque
from types import SimpleNamespace

import numpy as np
import pytest

from pfea_cli.audio.echo import EchoCanceller, Reference, SteadyClock
from pfea_cli.audio.endpoint import level_dbfs
from pfea_cli.daemon import turns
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


def test_the_stream_clock_holds_through_callback_jitter_and_follows_a_real_jump() -> None:
    """A median over jittering callback times steps by a few ms now and then; each step moved
    the reference against the microphone and the canceller had to learn the echo again."""
    clock = SteadyClock(RATE)
    rng = np.random.default_rng(0)
    seen = set()
    for k in range(200):
        clock.tick(k * 512, 50.0 + k * 512 / RATE + rng.uniform(0.0, 0.003))
        if k >= 8:
            seen.add(round(clock.at(0.0), 6))
    assert len(seen) == 1  # jitter under hold_s never moves it
    for k in range(200, 300):  # the device latency really changed by 20 ms
        clock.tick(k * 512, 50.02 + k * 512 / RATE)
    assert clock.at(0.0) == pytest.approx(50.02, abs=0.004)


class _Speech:
    speaking = True


class _Hearing:
    def __init__(self) -> None:
        self.events: list = []

    def on_event(self, ev) -> None:
        self.events.append(ev)


def _spotter(residual_dbfs: float | None):
    echo = SimpleNamespace(residual_dbfs=residual_dbfs, learning=False)
    return SimpleNamespace(
        echo=echo, recent_audio=deque(), spotted_at=-1e9, speech=_Speech(),
        hearing=_Hearing(), endpointer=SimpleNamespace(segment=0),
        cfg=SimpleNamespace(audio=SimpleNamespace(echo_margin_db=6.0)),
    )  # fmt: skip


def _feed(d, level: float, seconds: float, start: float = 0.0) -> None:
    n = 512
    for k in range(round(seconds * RATE / n)):
        x = np.full(n, 10 ** (level / 20), np.float32) * np.sign(np.sin(np.arange(n)))
        turns.spot_stop(d, AudioChunk(x, RATE, start + k * n / RATE))


def test_only_pfeas_residual_echo_is_not_recognised_for_stop() -> None:
    """What the canceller leaves of pfea's voice is distorted speech, in which a recogniser
    finds words ('stop' among them): a window with nothing louder is not recognised."""
    d = _spotter(-40.0)
    _feed(d, -45.0, 2.0)
    assert d.hearing.events == []


def test_someone_louder_than_the_residual_is_recognised_alone() -> None:
    d = _spotter(-40.0)
    _feed(d, -45.0, 1.0)
    _feed(d, -20.0, 0.3, start=1.0)  # the user says 'stop'
    assert d.hearing.events
    samples = d.hearing.events[-1].utterance.samples
    loud = np.abs(samples) > 10 ** (-30 / 20)
    assert loud.any() and not (np.abs(samples[~loud]) > 0).any()  # pfea's part is silenced


def test_with_no_residual_estimate_every_window_is_recognised() -> None:
    d = _spotter(None)  # the canceller has not learnt the echo path yet
    _feed(d, -45.0, 1.0)
    assert d.hearing.events


def test_while_the_canceller_learns_nothing_is_recognised_for_stop() -> None:
    """pfea's first words after start, before the echo path is learnt: what comes out is its
    own voice, distorted, and a recogniser found 'stop' in it (2 of 10 probe runs)."""
    d = _spotter(None)
    d.echo.learning = True
    _feed(d, -20.0, 1.0)
    assert d.hearing.events == []
