"""Echo cancellation: take what pfea itself plays out of what the microphone hears, so the user
can talk over pfea (barge-in) and pfea does not hear itself.

The speaker records every block it hands to the device with the time (time.monotonic()) that
block reaches the DAC (PortAudio's outputBufferDacTime, accurate to a few ms on PulseAudio); the
microphone knows when each of its blocks was captured (inputBufferAdcTime). The reference for a
microphone chunk is what was playing at the same moments and `lead_s` after them, so that each
echo comes after its reference, inside the adaptive filter; the filter (`pyaec`, a port of
speexdsp's multi-delay block frequency-domain canceller with its residual-echo suppressor, in its
wheel) learns the room's echo path. Chunks captured while nothing played pass through untouched.
"""

from __future__ import annotations

import importlib.util
import logging
import threading
from collections import deque

import numpy as np

from pfea_cli.audio.capture import AudioError
from pfea_cli.audio.endpoint import level_dbfs
from pfea_cli.messages import AudioChunk

log = logging.getLogger(__name__)

CANCELLERS = ("speex", "none")


class SteadyClock:
    """time.monotonic() of a stream's frame, from the times its callbacks report: the median of
    the last offsets, so one late callback does not shift the whole block (the echo canceller
    needs both streams placed to a millisecond)."""

    def __init__(self, rate: int, keep: int = 63) -> None:
        self.rate = rate
        self._offsets: deque[float] = deque(maxlen=keep)
        self._offset = 0.0

    hold_s = 0.004

    def tick(self, frame: int, at: float) -> None:
        """Frame number `frame` of the stream was at the device at time `at`."""
        self._offsets.append(at - frame / self.rate)
        median = float(np.median(self._offsets))
        # the callbacks' times jitter by a few ms, and a median over them steps by that much
        # now and then: each step moves the whole stream, and the echo canceller must learn
        # the echo path again. The offset holds until it is clearly off.
        if len(self._offsets) < 8 or abs(median - self._offset) > self.hold_s:
            self._offset = median

    def at(self, frame: float) -> float:
        return self._offset + frame / self.rate


class Reference:
    """What the speaker played, at the microphone's rate, by the time it was heard."""

    def __init__(self, rate: int, keep_s: float = 5.0) -> None:
        self.rate = rate
        self._blocks: deque[tuple[float, np.ndarray]] = deque()
        self._lock = threading.Lock()
        self._keep_s = keep_s

    def add(self, at: float, samples: np.ndarray) -> None:
        """`samples` (at `rate`) reached the DAC from time.monotonic() `at` on."""
        if not len(samples) or not np.any(samples):
            return
        with self._lock:
            self._blocks.append((at, np.asarray(samples, np.float32).copy()))
            while self._blocks and self._blocks[0][0] < at - self._keep_s:
                self._blocks.popleft()

    def window(self, start: float, n: int) -> np.ndarray | None:
        """`n` samples of what played from time `start` on; None when nothing did."""
        out = np.zeros(n, np.float32)
        end = start + n / self.rate
        hit = False
        with self._lock:
            blocks = list(self._blocks)
        for at, x in blocks:
            b_end = at + len(x) / self.rate
            if b_end <= start or at >= end:
                continue
            i0 = round((at - start) * self.rate)  # block offset in the window
            lo, hi = max(0, i0), min(n, i0 + len(x))
            if hi > lo:
                out[lo:hi] = x[lo - i0 : hi - i0]
                hit = True
        return out if hit else None


class EchoCanceller:
    """Speex-style adaptive echo cancellation of microphone chunks against a Reference."""

    frame = 256

    def __init__(self, reference: Reference, tail_s: float = 0.25, lead_s: float = 0.02) -> None:
        from pyaec import Aec

        self.reference = reference
        self.lead_s = lead_s
        self._aec = Aec(self.frame, round(tail_s * reference.rate), reference.rate, True)
        self.cancelled_s = 0.0
        self._gains: deque[float] = deque(maxlen=30)
        self.learning = False
        """pfea is speaking and the canceller has not learnt the echo path yet, since it started
        (its output is pfea's voice, distorted: a recogniser finds 'stop' in it)."""
        self._learnt = False
        self.residual_dbfs: float | None = None
        """Expected level of what is left of pfea's voice in the last chunk (None: nothing
        played): the endpointer's gate is raised above it, so only the user's voice counts."""

    def cancel(self, chunk: AudioChunk, captured_at: float) -> AudioChunk:
        """`chunk` with the echo of what played taken out (`captured_at`: time.monotonic() of
        its first sample)."""
        n = len(chunk.samples)
        # the reference runs `lead_s` ahead of the microphone: the filter models the echo as
        # the reference delayed, so what played must reach it before its echo does (taken
        # behind, as it was, the echo came first and the canceller took pfea's voice down by
        # only 1-10 dB)
        ref = self.reference.window(captured_at + self.lead_s, n)
        self.residual_dbfs = None
        self.learning = False
        if ref is None or n % self.frame:
            return chunk
        mic = _pcm(chunk.samples)
        far = _pcm(ref)
        out = np.empty(n, np.int16)
        for i in range(0, n, self.frame):
            part = self._aec.cancel_echo(mic[i : i + self.frame], far[i : i + self.frame])
            out[i : i + self.frame] = part
        self.cancelled_s += n / chunk.rate
        cleaned = out.astype(np.float32) / 32768.0
        # how far the canceller brings pfea's voice down: the median over recent chunks is
        # pfea alone (the user talks over it now and then, not most of the time)
        ref_db = level_dbfs(ref)
        self._gains.append(level_dbfs(cleaned) - ref_db)
        gain = float(np.median(self._gains))
        # a canceller that has not (yet) learnt the echo path raises no gate: the text check
        # and the stop spotting still keep pfea's own voice from being a command
        self.residual_dbfs = ref_db + gain if gain <= -10.0 else None
        self._learnt = self._learnt or self.residual_dbfs is not None
        self.learning = not self._learnt  # once learnt, the echo path stays (the user talking
        # over pfea raises the recent gain for a moment: that is no new room)
        return AudioChunk(cleaned, chunk.rate, chunk.start_s)


def _pcm(x: np.ndarray) -> list[int]:
    return (np.clip(x, -1.0, 1.0) * 32767.0).astype(np.int16).tolist()


def open_canceller(kind: str, reference: Reference | None) -> EchoCanceller | None:
    """The canceller `[audio] echo_cancel` names, when there is a reference to cancel."""
    if kind == "none" or reference is None:
        return None
    if kind != "speex":
        raise AudioError(
            f"unknown audio.echo_cancel '{kind}'; choose one of: {', '.join(CANCELLERS)}"
        )
    if importlib.util.find_spec("pyaec") is None:
        raise AudioError("audio.echo_cancel = 'speex' needs pyaec; `pip install pyaec`")
    return EchoCanceller(reference)
