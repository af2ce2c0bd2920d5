"""The paper's noise trigger: chunks in, utterances out.

For the first `calibration_s` the level of the input is measured; the threshold is that noise
level plus a margin, never below a floor. Speech starts when a frame is louder than the threshold
and ends when the level has stayed below it for `silence_end_s`. A small state machine:

    CALIBRATING -> QUIET -> SPEAKING <-> TRAILING -> QUIET (utterance out)

Pure: no clock, no threads, no devices. Time is stream time, counted from the samples fed in, so a
WAV file and a microphone give the same result. Incoming chunks of any size are re-framed into
frames of `chunk_s`, the unit of every decision (bounds are accurate to one frame).
"""

from __future__ import annotations

import enum
import logging
from collections import deque

import numpy as np

from pfea_cli.config import AudioSettings
from pfea_cli.messages import AudioChunk, Utterance

log = logging.getLogger(__name__)

SILENCE_DBFS = -120.0
"""Level reported for digital silence (log of zero)."""


class State(enum.Enum):
    CALIBRATING = "calibrating"
    QUIET = "quiet"
    SPEAKING = "speaking"
    TRAILING = "trailing"


def level_dbfs(samples: np.ndarray) -> float:
    """RMS level of float samples in [-1, 1], dB relative to full scale."""
    if len(samples) == 0:
        return SILENCE_DBFS
    rms = float(np.sqrt(np.mean(np.square(samples, dtype=np.float64))))
    return max(SILENCE_DBFS, 20.0 * np.log10(rms)) if rms > 0 else SILENCE_DBFS


class Endpointer:
    """Noise-threshold endpointing over a stream of `AudioChunk`s (one stream, one instance)."""

    def __init__(self, settings: AudioSettings) -> None:
        if settings.chunk_s <= 0 or settings.calibration_s <= 0:
            raise ValueError("audio.chunk_s and audio.calibration_s must be positive seconds")
        self.settings = settings
        self.rate = settings.rate
        self.frame_len = max(1, round(settings.chunk_s * self.rate))
        self._pending = np.zeros(0, dtype=np.float32)
        self._t = 0.0
        """Stream time of the first pending sample."""
        self._t_known = False
        self.state = State.CALIBRATING
        self.noise_dbfs: float | None = None
        self.threshold_dbfs: float = settings.threshold_floor_dbfs
        self.level: float = SILENCE_DBFS
        """Level of the last frame, dBFS (for status displays)."""
        self._calib: list[float] = []
        self._quiet_levels: deque[float] = deque(
            maxlen=max(1, round(settings.calibration_s / settings.chunk_s))
        )
        self._quiet_s = 0.0
        self._pre: deque[np.ndarray] = deque()
        self._pre_len = 0
        self._buf: list[np.ndarray] = []
        self._start_s = 0.0
        self._trigger_s = 0.0
        self._speech_end_s = 0.0
        self._trail_len = 0
        self._loud_s = 0.0
        self._held = False
        self._ready: list[Utterance] = []
        self._release_pending = False
        self._open_at = 0.0

    # -- gate ------------------------------------------------------------------------------------

    def hold(self, closed: bool) -> None:
        """Close the gate (pfea is speaking) or open it again after `echo_tail_s` of stream time.

        While closed nothing triggers. Speech in progress when the gate closes is ended there and
        handed on by the next feed() (if long enough): it was said before pfea began to talk, and
        it may well be "stop".
        """
        if closed and not self._held:
            self._held = True
            if self.state in (State.SPEAKING, State.TRAILING):
                end = self._speech_end_s if self.state is State.TRAILING else self._t
                utt = self._finish(end)
                if utt is not None:
                    self._ready.append(utt)
        elif not closed and self._held:
            self._held = False
            self._release_pending = True

    @property
    def gated(self) -> bool:
        return self._held or self._release_pending or self._t < self._open_at

    # -- feeding ---------------------------------------------------------------------------------

    def feed(self, chunk: AudioChunk) -> list[Utterance]:
        """Add one chunk; return the utterances it completed (usually none)."""
        if chunk.rate != self.rate:
            raise ValueError(
                f"chunk rate {chunk.rate} Hz != audio.rate {self.rate} Hz; resample before feeding"
            )
        if not self._t_known:
            self._t = chunk.start_s
            self._t_known = True
        samples = np.asarray(chunk.samples, dtype=np.float32).reshape(-1)
        self._pending = np.concatenate([self._pending, samples]) if len(self._pending) else samples
        out, self._ready = self._ready, []
        n = self.frame_len
        while len(self._pending) >= n:
            frame, self._pending = self._pending[:n], self._pending[n:]
            utt = self._frame(frame, self._t)
            self._t += n / self.rate
            if utt is not None:
                out.append(utt)
        return out

    def flush(self) -> Utterance | None:
        """End of stream: hand on speech still in progress (if long enough)."""
        if self.state in (State.SPEAKING, State.TRAILING):
            end = self._speech_end_s if self.state is State.TRAILING else self._t
            return self._finish(end)
        return None

    # -- the state machine ------------------------------------------------------------------------

    def _frame(self, frame: np.ndarray, t: float) -> Utterance | None:
        s = self.settings
        level = level_dbfs(frame)
        self.level = level
        dt = len(frame) / self.rate

        if self._release_pending:
            self._release_pending = False
            self._open_at = t + s.echo_tail_s
        if self._held or t < self._open_at:
            self._remember_pre(frame)
            return None

        if self.state is State.CALIBRATING:
            self._calib.append(level)
            self._remember_pre(frame)
            if len(self._calib) * dt >= s.calibration_s - 1e-9:
                self._set_noise(float(np.median(self._calib)), "calibrated")
                self._calib.clear()
                self.state = State.QUIET
            return None

        loud = level > self.threshold_dbfs
        if self.state is State.QUIET:
            if not loud:
                self._remember_pre(frame)
                self._quiet_levels.append(level)
                self._quiet_s += dt
                if s.recalibrate_after_s > 0 and self._quiet_s >= s.recalibrate_after_s:
                    self._set_noise(float(np.median(self._quiet_levels)), "re-calibrated")
                    self._quiet_s = 0.0
                return None
            self.state = State.SPEAKING
            self._trigger_s = t
            self._start_s = t - self._pre_len / self.rate
            self._buf = list(self._pre) + [frame]
            self._loud_s = dt
            self._pre.clear()
            self._pre_len = 0
            return None

        self._buf.append(frame)
        if loud:
            self._loud_s += dt
        if self.state is State.SPEAKING:
            if not loud:
                self.state = State.TRAILING
                self._speech_end_s = t
                self._trail_len = len(frame)
        elif loud:  # TRAILING, speech resumed
            self.state = State.SPEAKING
            self._trail_len = 0
        else:
            self._trail_len += len(frame)
            if self._trail_len / self.rate >= s.silence_end_s - 1e-9:
                return self._finish(self._speech_end_s)

        if self.state is State.SPEAKING and t + dt - self._trigger_s >= s.max_utterance_s:
            log.info("utterance reached audio.max_utterance_s=%.1f s; cut", s.max_utterance_s)
            utt = self._finish(t + dt)
            # Noise that never drops below the threshold looks like endless speech: re-measure.
            self.state = State.CALIBRATING
            return utt
        return None

    def _finish(self, end_s: float) -> Utterance | None:
        s = self.settings
        # Keep a little audio after the last loud frame (as much as the pre-roll): ASR engines
        # clip word endings that touch the edge of their input.
        keep = round((end_s - self._start_s + s.pre_roll_s) * self.rate)
        samples = np.concatenate(self._buf)[: max(0, keep)] if self._buf else np.zeros(0)
        # Judge by time spent above the threshold, not the span: a few knocks within 2 s of each
        # other span seconds but are only a few frames loud.
        loud_s = self._loud_s
        self._reset_to_quiet()
        if loud_s < s.min_utterance_s:
            log.debug("ignored %.3f s of bursts (< audio.min_utterance_s)", loud_s)
            return None
        return Utterance(
            samples=samples.astype(np.float32), rate=self.rate, start_s=self._start_s, end_s=end_s
        )

    def _reset_to_quiet(self) -> None:
        self.state = State.QUIET
        self._buf = []
        self._trail_len = 0
        self._quiet_s = 0.0

    def _remember_pre(self, frame: np.ndarray) -> None:
        self._pre.append(frame)
        self._pre_len += len(frame)
        limit = round(self.settings.pre_roll_s * self.rate)
        while self._pre and self._pre_len - len(self._pre[0]) >= limit:
            self._pre_len -= len(self._pre.popleft())

    def _set_noise(self, noise: float, what: str) -> None:
        s = self.settings
        self.noise_dbfs = noise
        self.threshold_dbfs = max(noise + s.threshold_margin_db, s.threshold_floor_dbfs)
        log.info("%s: noise %.1f dBFS, threshold %.1f dBFS", what, noise, self.threshold_dbfs)
