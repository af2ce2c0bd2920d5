"""Audio sources: the microphone (sounddevice) and a WAV file replayed through the same path.

Both yield `AudioChunk`s of mono float32 at `audio.rate` with stream times counted from their
samples, so the endpointer cannot tell them apart. sounddevice (PortAudio) is imported only when
a device is used.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
import wave
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from pfea_cli.messages import AudioChunk

log = logging.getLogger(__name__)


class AudioError(RuntimeError):
    """A device or file cannot be opened or read; the message says how to fix it."""


class Source(Protocol):
    rate: int

    def chunks(self) -> Iterator[AudioChunk]:
        """Chunks until the source ends or close() is called."""

    def close(self) -> None: ...


def read_wav(path: str | Path) -> tuple[np.ndarray, int]:
    """Mono float32 samples and the file's rate (16-bit or 32-bit PCM, channels averaged)."""
    p = Path(path)
    if not p.is_file():
        raise AudioError(f"WAV file {p} not found")
    try:
        with wave.open(str(p), "rb") as w:
            width, channels, rate = w.getsampwidth(), w.getnchannels(), w.getframerate()
            raw = w.readframes(w.getnframes())
    except (wave.Error, EOFError) as exc:
        raise AudioError(
            f"{p} is not a PCM WAV file ({exc}); convert it with "
            f"`ffmpeg -i IN -ac 1 -ar 16000 OUT.wav`"
        ) from None
    kinds = {1: (np.uint8, 128.0, 128.0), 2: (np.int16, 0.0, 32768.0), 4: (np.int32, 0.0, 2**31)}
    if width not in kinds:
        raise AudioError(f"{p}: {8 * width}-bit samples are not supported; use 16-bit PCM")
    dtype, offset, scale = kinds[width]
    x = (np.frombuffer(raw, dtype=dtype).astype(np.float32) - offset) / scale
    if channels > 1:
        x = x.reshape(-1, channels).mean(axis=1)
    return x.astype(np.float32), rate


def resample(samples: np.ndarray, src: int, dst: int) -> np.ndarray:
    """Band-limited resampling (polyphase, via scipy when present, else linear interpolation)."""
    if src == dst or len(samples) == 0:
        return np.asarray(samples, dtype=np.float32)
    try:
        from math import gcd

        from scipy.signal import resample_poly

        g = gcd(src, dst)
        return resample_poly(samples, dst // g, src // g).astype(np.float32)
    except ImportError:  # scipy comes with librosa/funasr; the fallback keeps pfea installable
        n = round(len(samples) * dst / src)
        t = np.arange(n) * (src / dst)
        return np.interp(t, np.arange(len(samples)), samples).astype(np.float32)


def chunked(samples: np.ndarray, rate: int, chunk_s: float, start_s: float = 0.0):
    n = max(1, round(chunk_s * rate))
    for i in range(0, len(samples), n):
        yield AudioChunk(samples[i : i + n], rate, start_s=start_s + i / rate)


class WavSource:
    """A WAV file as a stream. `speed` 1.0 paces it like a microphone; 0 delivers it at once."""

    def __init__(
        self,
        path: str | Path,
        rate: int = 16000,
        chunk_s: float = 0.032,
        speed: float = 0.0,
        tail_s: float = 0.0,
    ) -> None:
        samples, file_rate = read_wav(path)
        self.samples = resample(samples, file_rate, rate)
        if tail_s > 0:  # silence after the file, so the endpointer's 2 s can elapse
            self.samples = np.concatenate(
                [self.samples, np.zeros(round(tail_s * rate), np.float32)]
            )
        self.rate = rate
        self.chunk_s = chunk_s
        self.speed = speed
        self._closed = threading.Event()

    @property
    def seconds(self) -> float:
        return len(self.samples) / self.rate

    def chunks(self) -> Iterator[AudioChunk]:
        t0 = time.monotonic()
        for chunk in chunked(self.samples, self.rate, self.chunk_s):
            if self._closed.is_set():
                return
            if self.speed > 0:
                due = t0 + (chunk.start_s + chunk.seconds) / self.speed
                delay = due - time.monotonic()
                if delay > 0:
                    self._closed.wait(delay)
            yield chunk

    def close(self) -> None:
        self._closed.set()


def device_arg(device: str) -> Any:
    if device == "":
        return None
    return int(device) if device.isdigit() else device


@dataclass(frozen=True)
class DeviceInfo:
    index: int
    name: str
    inputs: int
    outputs: int
    default_rate: float
    is_default_input: bool
    is_default_output: bool


def list_devices() -> list[DeviceInfo]:
    sd = sounddevice_module()
    default_in, default_out = sd.default.device
    out = []
    for i, d in enumerate(sd.query_devices()):
        out.append(
            DeviceInfo(
                i,
                d["name"],
                d["max_input_channels"],
                d["max_output_channels"],
                d["default_samplerate"],
                i == default_in,
                i == default_out,
            )
        )
    return out


def sounddevice_module() -> Any:
    try:
        import sounddevice as sd
    except OSError as exc:  # PortAudio missing: sounddevice raises OSError at import
        raise AudioError(
            f"PortAudio is not available ({exc}); install it with `apt-get install libportaudio2`"
        ) from None
    return sd


class MicSource:
    """The microphone via `sounddevice.InputStream` (16 kHz mono float32, PortAudio callback)."""

    def __init__(self, device: str = "", rate: int = 16000, chunk_s: float = 0.032) -> None:
        self.rate = rate
        self.device = device
        self.blocksize = max(1, round(chunk_s * rate))
        self._q: queue.Queue[np.ndarray | None] = queue.Queue()
        self._stream: Any = None
        self._closed = False
        self.overflows = 0

    def _callback(self, indata: np.ndarray, frames: int, _time: Any, status: Any) -> None:
        if status and status.input_overflow:
            self.overflows += 1
        self._q.put(indata[:, 0].copy())

    def open(self) -> MicSource:
        sd = sounddevice_module()
        try:
            self._stream = sd.InputStream(
                samplerate=self.rate,
                channels=1,
                dtype="float32",
                blocksize=self.blocksize,
                device=device_arg(self.device),
                callback=self._callback,
            )
            self._stream.start()
        except (sd.PortAudioError, ValueError) as exc:
            raise AudioError(
                f"cannot open input device {self.device or '(default)'!r}: {exc}; "
                f"list devices with `pfea devices` and pass --device"
            ) from None
        log.info("recording from %s at %d Hz", self._stream.device, self.rate)
        return self

    def chunks(self) -> Iterator[AudioChunk]:
        if self._stream is None:
            self.open()
        n = 0
        while True:
            try:
                block = self._q.get(timeout=0.5)
            except queue.Empty:
                if self._closed:
                    return
                continue
            if block is None:
                return
            yield AudioChunk(block, self.rate, start_s=n / self.rate)
            n += len(block)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        if self._stream is not None:
            try:
                self._stream.stop()
                self._stream.close()
            except Exception as exc:  # closing must never mask the reason we are shutting down
                log.warning("closing the input stream: %s", exc)
        self._q.put(None)
        if self.overflows:
            log.warning("%d input overflows (the loop fell behind the microphone)", self.overflows)

    def __enter__(self) -> MicSource:
        return self.open()

    def __exit__(self, *exc: object) -> None:
        self.close()
