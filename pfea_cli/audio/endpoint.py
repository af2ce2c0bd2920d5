"""The paper's noise trigger: chunks in, utterances out.

For the first `calibration_s` the level of the input is measured; the threshold is that noise
level plus a margin, never below a floor. Speech starts when a frame is louder than the threshold
and ends when the level has stayed below it for `silence_end_s`. A small state machine:

    CALIBRATING -> QUIET -> SPEAKING <-> TRAILING -> QUIET (utterance out)

Two additions keep the paper's trigger as it is and make it usable in a room: a frame counts as
loud only when a voice-activity model (`speech_prob`, optional) also calls it speech, so a fan or
a drill neither starts an utterance nor becomes one; and within the trailing silence speech
resumes only `resume_margin_db` above the threshold for `resume_s` (hysteresis), so noise at the
threshold cannot restart the 2 s. While the silence runs, events hand the audio so far on early
(`take_events`): a short burst for the stop check, any speech for speculative recognition.

Pure: no clock, no threads, no devices. Time is stream time, counted from the samples fed in, so a
WAV file and a microphone give the same result. Incoming chunks of any size are re-framed into
frames of `chunk_s`, the unit of every decision (bounds are accurate to one frame).
"""

from __future__ import annotations

import enum
import logging
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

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


@dataclass(frozen=True)
class Event:
    """Something the daemon may act on before an utterance ends."""

    kind: str
    """'start' (speech began: take the camera frame now), 'stop-check' (a short burst has been
    quiet for `stop_check_after_s`), 'speculate' (quiet for `speculate_after_s`)."""
    utterance: Utterance | None
    """The audio so far, cut as the final utterance would be ('start': None)."""
    segment: int
    """Counts starts and resumptions: an event of an older segment is stale."""


def level_dbfs(samples: np.ndarray) -> float:
    """RMS level of float samples in [-1, 1], dB relative to full scale."""
    if len(samples) == 0:
        return SILENCE_DBFS
    rms = float(np.sqrt(np.mean(np.square(samples, dtype=np.float64))))
    return max(SILENCE_DBFS, 20.0 * np.log10(rms)) if rms > 0 else SILENCE_DBFS


class Endpointer:
    """Noise-threshold endpointing over a stream of `AudioChunk`s (one stream, one instance)."""

    def __init__(
        self, settings: AudioSettings, speech_prob: Callable[[np.ndarray], float] | None = None
    ) -> None:
        """`speech_prob(frame)`: the VAD's probability (0..1) that a frame is speech."""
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
        self.speech_prob = speech_prob
        self._resume_len = 0
        self._voiced_at = -1e9
        self._closure_ok = False
        self._echo: float | None = None
        self._events: list[Event] = []
        self._sent: set[str] = set()
        self.segment = 0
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

    def feed(self, chunk: AudioChunk, echo_dbfs: float | None = None) -> list[Utterance]:
        """Add one chunk; return the utterances it completed (usually none). `echo_dbfs`: the
        level of pfea's own voice left in this chunk after echo cancellation; while it plays,
        only sound `echo_margin_db` above it counts (the gate rises over the echo)."""
        self._echo = echo_dbfs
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

    def take_events(self) -> list[Event]:
        """Events since the last call (oldest first)."""
        out, self._events = self._events, []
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
        # The VAD sees every frame, so its recurrent state follows the stream.
        prob = self.speech_prob(frame) if self.speech_prob else 1.0
        voiced = prob >= s.vad_threshold
        if self._release_pending:
            self._release_pending = False
            self._open_at = t + s.echo_tail_s
        if self._held or t < self._open_at:
            self._remember_pre(frame)
            return None
        if self.state is State.CALIBRATING:
            self._calibrate(frame, level)
            return None
        if self._echo is not None:  # pfea is speaking: its residual echo is the floor now
            level = min(level, level - (self._echo + s.echo_margin_db - self.threshold_dbfs))
        if self.state is State.QUIET:
            self._quiet(frame, t, level, voiced and level > self.threshold_dbfs)
            return None
        # Silero's own hysteresis: once in speech, a frame stays speech down to 0.15 below; and
        # unvoiced word endings ('t', 's') loud by the paper's rule count for a moment after.
        if voiced:
            self._voiced_at = t
        loud = (prob >= s.vad_threshold - 0.15 and level > self.threshold_dbfs - s.release_db) or (
            level > self.threshold_dbfs and t - self._voiced_at <= s.unvoiced_tail_s + 1e-9
        )
        self._closure_ok = loud and level > self.threshold_dbfs
        return self._speech(frame, t, loud, voiced and level > self.resume_dbfs)

    def _calibrate(self, frame: np.ndarray, level: float) -> None:
        self._calib.append(level)
        self._remember_pre(frame)
        if len(self._calib) * self.frame_len / self.rate >= self.settings.calibration_s - 1e-9:
            self._set_noise(float(np.median(self._calib)), "calibrated")
            self._calib.clear()
            self.state = State.QUIET

    def _quiet(self, frame: np.ndarray, t: float, level: float, loud: bool) -> None:
        s = self.settings
        dt = len(frame) / self.rate
        if not loud:
            # Loud noise the VAD calls not speech is the room's new floor, not an utterance.
            self._remember_pre(frame)
            self._quiet_levels.append(level)
            self._quiet_s += dt
            if s.recalibrate_after_s > 0 and self._quiet_s >= s.recalibrate_after_s:
                self._set_noise(float(np.median(self._quiet_levels)), "re-calibrated")
                self._quiet_s = 0.0
            return
        self.state = State.SPEAKING
        self._trigger_s = t
        self._start_s = t - self._pre_len / self.rate
        self._buf = list(self._pre) + [frame]
        self._loud_s = dt
        self._pre.clear()
        self._pre_len = 0
        self._new_segment()
        self._events.append(Event("start", None, self.segment))

    def _speech(self, frame: np.ndarray, t: float, loud: bool, strong: bool) -> Utterance | None:
        s = self.settings
        n = len(frame)
        dt = n / self.rate
        self._buf.append(frame)
        if loud:
            self._loud_s += dt
        if self.state is State.SPEAKING:
            if not loud:
                self.state = State.TRAILING
                self._speech_end_s = t
                self._trail_len = n
        else:  # TRAILING: resumes only on speech well above the threshold (hysteresis) ...
            self._resume_len = self._resume_len + n if strong else 0
            strong_ish = self._closure_ok
            # ... unless the gap is as short as the closure before a word's last consonant
            closure = strong_ish and self._trail_len / self.rate <= s.unvoiced_tail_s + 1e-9
            if closure or self._resume_len / self.rate >= s.resume_s - 1e-9:
                self.state = State.SPEAKING
                self._trail_len = 0
                self._resume_len = 0
                self._new_segment()
            else:
                self._trail_len += n
                self._tentative()
                if self._trail_len / self.rate >= s.silence_end_s - 1e-9:
                    return self._finish(self._speech_end_s)
        if self.state is State.SPEAKING and t + dt - self._trigger_s >= s.max_utterance_s:
            log.info("utterance reached audio.max_utterance_s=%.1f s; cut", s.max_utterance_s)
            utt = self._finish(t + dt)
            # Noise that never drops below the threshold looks like endless speech: re-measure.
            self.state = State.CALIBRATING
            return utt
        return None

    def _new_segment(self) -> None:
        self.segment += 1
        self._sent.clear()

    def _tentative(self) -> None:
        """Hand the audio so far on early, once per kind and segment: a short burst for the
        stop check, any speech for speculative recognition. The final utterance, if no speech
        resumes, has the same bounds (start_s, end_s) and, past the pre-roll, the same samples."""
        s = self.settings
        trail_s = self._trail_len / self.rate
        due = []
        if 0 < s.stop_check_after_s <= trail_s + 1e-9 and self._loud_s <= s.stop_check_max_s:
            due.append("stop-check")
        if 0 < s.speculate_after_s <= trail_s + 1e-9:
            due.append("speculate")
        for kind in due:
            if kind not in self._sent and self._loud_s >= s.min_utterance_s:
                self._sent.add(kind)
                self._events.append(Event(kind, self._cut(self._speech_end_s), self.segment))

    def _cut(self, end_s: float) -> Utterance:
        # Keep a little audio after the last loud frame (as much as the pre-roll): ASR engines
        # clip word endings that touch the edge of their input.
        keep = round((end_s - self._start_s + self.settings.pre_roll_s) * self.rate)
        samples = np.concatenate(self._buf)[: max(0, keep)] if self._buf else np.zeros(0)
        return Utterance(
            samples=samples.astype(np.float32), rate=self.rate, start_s=self._start_s, end_s=end_s
        )

    def _finish(self, end_s: float) -> Utterance | None:
        utt = self._cut(end_s)
        # Judge by time spent above the threshold, not the span: a few knocks within 2 s of each
        # other span seconds but are only a few frames loud.
        loud_s = self._loud_s
        self._reset_to_quiet()
        if loud_s < self.settings.min_utterance_s:
            log.debug("ignored %.3f s of bursts (< audio.min_utterance_s)", loud_s)
            return None
        return utt

    def _reset_to_quiet(self) -> None:
        self.state = State.QUIET
        self._buf = []
        self._trail_len = 0
        self._resume_len = 0
        self._quiet_s = 0.0

    def _remember_pre(self, frame: np.ndarray) -> None:
        self._pre.append(frame)
        self._pre_len += len(frame)
        limit = round(self.settings.pre_roll_s * self.rate)
        while self._pre and self._pre_len - len(self._pre[0]) >= limit:
            self._pre_len -= len(self._pre.popleft())

    def _set_noise(self, noise: float, what: str) -> None:
        s = self.settings
        margin = s.vad_margin_db if self.speech_prob else s.threshold_margin_db
        self.noise_dbfs = noise
        self.threshold_dbfs = max(noise + margin, s.threshold_floor_dbfs)
        log.info("%s: noise %.1f dBFS, threshold %.1f dBFS", what, noise, self.threshold_dbfs)

    @property
    def resume_dbfs(self) -> float:
        """Level speech must pass to resume within the trailing silence."""
        return self.threshold_dbfs + self.settings.resume_margin_db
