"""Audio sinks: the speaker (sounddevice) and a WAV file that collects everything pfea says."""

from __future__ import annotations

import logging
import threading
import wave
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from pfea_cli.audio.capture import AudioError, _device_arg, _sounddevice, resample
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
    """The default (or named) output device. Blocks while playing; interrupt() stops it."""

    def __init__(self, device: str = "") -> None:
        self.device = device
        self._stop = threading.Event()

    def play(self, audio: AudioChunk) -> None:
        sd = _sounddevice()
        self._stop.clear()
        # 0.1 s writes into a high-latency stream: a busy machine (the simulator shares the
        # cores) must not starve the device between writes; check for interrupts in between.
        blocksize = max(1, audio.rate // 10)
        try:
            with sd.OutputStream(
                samplerate=audio.rate,
                channels=1,
                dtype="float32",
                device=_device_arg(self.device),
                latency="high",
            ) as stream:
                data = np.asarray(audio.samples, dtype=np.float32).reshape(-1, 1)
                for i in range(0, len(data), blocksize):
                    if self._stop.is_set():
                        break
                    stream.write(data[i : i + blocksize])
        except (sd.PortAudioError, ValueError) as exc:
            raise AudioError(
                f"cannot play on output device {self.device or '(default)'!r}: "
                f"{exc}; list devices with `pfea devices`"
            ) from None

    def interrupt(self) -> None:
        self._stop.set()

    def close(self) -> None:
        self.interrupt()


def default_sink(
    output_device: str, out: str | Path | None = None, rate: int = 16000, gap_s: float = 0.25
) -> Any:
    return WavSink(out, rate, gap_s) if out else SpeakerSink(output_device)
