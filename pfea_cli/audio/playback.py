"""Audio sinks: the speaker (sounddevice) and a WAV file that collects everything pfea says."""

from __future__ import annotations

import logging
import threading
import time
import wave
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from pfea_cli.audio.capture import (
    AudioError,
    abandon,
    device_arg,
    resample,
    sounddevice_module,
)
from pfea_cli.audio.echo import SteadyClock
from pfea_cli.messages import AudioChunk

log = logging.getLogger(__name__)


class Sink(Protocol):
    def play(self, audio: AudioChunk) -> None:
        """Play (or record) one piece of speech; returns when it has been heard."""

    def interrupt(self) -> None:
        """Cut the current playback short (callable from another thread)."""

    def close(self) -> None: ...


def write_wav(path: str | Path, samples: np.ndarray, rate: int) -> Path:
    """16-bit mono PCM."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    pcm = np.clip(np.asarray(samples, dtype=np.float32), -1.0, 1.0)
    with wave.open(str(p), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(rate)
        w.writeframes((pcm * 32767.0).astype("<i2").tobytes())
    return p


class WavSink:
    """Appends every spoken reply (with `gap_s` of silence between) and writes one WAV on close."""

    def __init__(self, path: str | Path, rate: int = 16000, gap_s: float = 0.25) -> None:
        self.path = Path(path)
        self.rate = rate
        self.gap = np.zeros(round(gap_s * rate), dtype=np.float32)
        self.parts: list[np.ndarray] = []
        self._lock = threading.Lock()

    def play(self, audio: AudioChunk) -> None:
        with self._lock:
            if self.parts:
                self.parts.append(self.gap)
            self.parts.append(resample(audio.samples, audio.rate, self.rate))

    def interrupt(self) -> None:
        pass

    @property
    def samples(self) -> np.ndarray:
        with self._lock:
            return np.concatenate(self.parts) if self.parts else np.zeros(0, np.float32)

    def close(self) -> None:
        write_wav(self.path, self.samples, self.rate)
        log.info("wrote %s (%.2f s)", self.path, len(self.samples) / self.rate)


class SpeakerSink:
    """The default (or named) output device, through one stream kept open for the session.

    A callback stream that plays silence when there is nothing to say: opening and closing a
    stream per sentence costs seconds through PulseAudio's ALSA plugin, and blocking writes
    underrun whenever the simulator takes the CPU. play() blocks until the sentence has been
    played; interrupt() cuts it short.
    """

    STALL_S = 3.0
    """No callback for this long while there is audio to play: the stream is dead."""

    def __init__(self, device: str = "", rate: int = 22050, on_state: Any = None) -> None:
        self.device = device
        self.on_state = on_state or (lambda state, detail: None)
        self.reference: Any = None
        """An audio.echo.Reference that is told what was played and when (for barge-in)."""
        self._frames = 0
        self._clock = SteadyClock(rate)
        self._called_at = 0.0
        self._failed_at: float | None = None
        self._lost_at: float | None = None
        self._backoff = 0.5
        self.rate = rate
        """Stream rate; speech at other rates is resampled (Piper and espeak-ng speak 22050)."""
        self._buf = np.zeros(0, dtype=np.float32)
        self._lock = threading.Lock()
        self._drained = threading.Event()
        self._stop = threading.Event()
        self._stream: Any = None

    def _callback(self, outdata: np.ndarray, frames: int, when: Any, _status: Any) -> None:
        self._called_at = now = time.monotonic()
        with self._lock:
            n = min(frames, len(self._buf))
            outdata[:n, 0] = self._buf[:n]
            outdata[n:, 0] = 0.0
            self._buf = self._buf[n:]
            if not len(self._buf):
                self._drained.set()
        if self.reference is not None:
            # the block is heard when it reaches the DAC, a device latency from now
            self._clock.tick(self._frames, now + when.outputBufferDacTime - when.currentTime)
            if n:
                self.reference.add(self._clock.at(self._frames), outdata[:n, 0])
        self._frames += frames

    def _open(self) -> None:
        sd = sounddevice_module()
        try:
            self._stream = sd.OutputStream(
                samplerate=self.rate,
                channels=1,
                dtype="float32",
                # ~0.1 s callbacks into a 0.4 s device queue: small callbacks (PortAudio's
                # default, ~9 ms) starve while the simulator holds the CPU
                blocksize=2048,
                latency=0.4,
                device=device_arg(self.device),
                callback=self._callback,
            )
            self._stream.start()
        except (sd.PortAudioError, ValueError) as exc:
            self._stream = None
            raise AudioError(
                f"cannot play on output device {self.device or '(default)'!r}: "
                f"{exc}; list devices with `pfea devices`"
            ) from None

    def _reopen(self) -> None:
        """Open the stream, waiting out the back-off after a failure (then one quick error)."""
        now = time.monotonic()
        if self._failed_at is not None and now - self._failed_at < self._backoff:
            raise AudioError(
                f"the output device is unavailable; trying again in "
                f"{self._backoff - (now - self._failed_at):.1f} s"
            )
        try:
            try:
                self._open()
            except AudioError:
                from pfea_cli.audio.capture import reinitialize

                reinitialize()  # the sound server came back as a new device
                self._open()
        except AudioError:
            self._failed_at, self._backoff = time.monotonic(), min(2 * self._backoff, 8.0)
            raise
        self._called_at = time.monotonic()
        if self._lost_at is not None:
            self.on_state("back", f"the output device is back after {now - self._lost_at:.0f} s")
        self._failed_at, self._lost_at, self._backoff = None, None, 0.5

    def _dead(self) -> None:
        log.error("the output device stalled; reopening it")
        stream, self._stream = self._stream, None
        with self._lock:
            self._buf = self._buf[:0]
        abandon(stream, "output")
        self._failed_at = self._lost_at = time.monotonic()
        self.on_state("lost", "the output device stalled")
        raise AudioError("the output device stalled; the sentence was dropped (reopening it)")

    def warm(self) -> None:
        """Open the output stream now (it plays silence until there is speech)."""
        if self._stream is None:
            self._reopen()

    def play(self, audio: AudioChunk) -> None:
        if self._stream is None:
            self._reopen()
        samples = resample(audio.samples, audio.rate, self.rate)
        self._stop.clear()
        with self._lock:
            self._buf = np.concatenate([self._buf, samples])
            self._drained.clear()
        started = time.monotonic()
        while not self._drained.wait(0.05):
            if self._stop.is_set():
                with self._lock:
                    self._buf = self._buf[:0]
                return
            if time.monotonic() - max(self._called_at, started) > self.STALL_S:
                self._dead()
        # what left the buffer is still in the device's queue for this long
        self._stop.wait(float(self._stream.latency))

    def interrupt(self) -> None:
        self._stop.set()
        with self._lock:
            self._buf = self._buf[:0]
            self._drained.set()

    def close(self) -> None:
        self.interrupt()
        if self._stream is not None:
            try:
                self._stream.stop()
                self._stream.close()
            except Exception as exc:  # never mask why we are shutting down
                log.warning("closing the output stream: %s", exc)
            self._stream = None


def default_sink(
    output_device: str, out: str | Path | None = None, rate: int = 16000, gap_s: float = 0.25
) -> Any:
    return WavSink(out, rate, gap_s) if out else SpeakerSink(output_device)
