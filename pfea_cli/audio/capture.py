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
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from pfea_cli.messages import AudioChunk

log = logging.getLogger(__name__)


def abandon(stream: Any, what: str) -> None:
    """Abort and close a PortAudio stream that died; a dead server makes closing fail too."""
    if stream is None:
        return
    try:
        stream.abort()
        stream.close()
    except Exception as exc:
        log.debug("closing the dead %s stream: %s", what, exc)


class AudioError(RuntimeError):
    """A device or file cannot be opened or read; the message says how to fix it."""


class Source(Protocol):
    rate: int

    def chunks(self) -> Iterator[AudioChunk]:
        """Chunks until the source ends or close() is called."""

    def close(self) -> None: ...


def read_wav(path: str | Path) -> tuple[np.ndarray, int]:
    """Mono float32 samples and the file's rate. Any format libsndfile reads (WAV 8/16/24/32-bit
    and float, FLAC, OGG ...), channels averaged; a broken file is one AudioError line."""
    import soundfile as sf

    p = Path(path)
    if not p.is_file():
        raise AudioError(f"audio file {p} not found")
    fix = "convert it with `ffmpeg -i IN -ac 1 -ar 16000 OUT.wav`"
    if p.stat().st_size == 0:
        raise AudioError(f"{p} is empty (0 bytes); record it again")
    try:
        data, rate = sf.read(str(p), dtype="float32", always_2d=True)
    except (sf.LibsndfileError, RuntimeError, TypeError, ValueError, OverflowError) as exc:
        reason = " ".join(str(exc).replace(f"Error opening {str(p)!r}: ", "").split())
        reason = reason.rstrip(".") or type(exc).__name__
        raise AudioError(f"{p} cannot be read as audio ({reason[:160]}); {fix}") from None
    if not rate or rate <= 0:
        raise AudioError(f"{p} says its sample rate is {rate} Hz; {fix}")
    if data.size == 0:
        raise AudioError(f"{p} holds no audio samples (empty or cut short); record it again")
    x = data.mean(axis=1) if data.shape[1] > 1 else data[:, 0]
    if not np.all(np.isfinite(x)):
        raise AudioError(f"{p} holds samples that are not numbers (NaN/inf); {fix}")
    return np.ascontiguousarray(x, dtype=np.float32), int(rate)


def resample(samples: np.ndarray, src: int, dst: int) -> np.ndarray:
    """Band-limited resampling (soxr, high quality)."""
    x = np.asarray(samples, dtype=np.float32)
    if src == dst or len(x) == 0:
        return x
    if src <= 0 or dst <= 0:
        raise AudioError(f"cannot resample {src} Hz -> {dst} Hz; rates must be positive")
    import soxr

    return np.asarray(soxr.resample(x, src, dst, quality="HQ"), dtype=np.float32)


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


def reinitialize() -> None:
    """Make PortAudio enumerate the devices again (after the sound server came back)."""
    sd = sounddevice_module()
    try:
        sd._terminate()
        sd._initialize()
    except Exception as exc:  # PortAudio itself unusable: the next open says why
        log.debug("re-initialising PortAudio: %s", exc)


def sounddevice_module() -> Any:
    try:
        import sounddevice as sd
    except OSError as exc:  # PortAudio missing: sounddevice raises OSError at import
        raise AudioError(
            f"PortAudio is not available ({exc}); install it with `apt-get install libportaudio2`"
        ) from None
    return sd


class MicSource:
    """The microphone via `sounddevice.InputStream` (16 kHz mono float32, PortAudio callback).

    A stream that stops delivering (PulseAudio killed or restarted, a USB microphone pulled) is
    noticed after `stall_s`, reported through `on_state('lost' / 'back')`, and reopened with
    back-off until the device returns; stream time goes on counting the samples delivered."""

    def __init__(
        self,
        device: str = "",
        rate: int = 16000,
        chunk_s: float = 0.032,
        stall_s: float = 2.0,
        on_state: Any = None,
    ) -> None:
        self.rate = rate
        self.device = device
        self.blocksize = max(1, round(chunk_s * rate))
        self.stall_s = stall_s
        self.on_state = on_state or (lambda state, detail: None)
        self._q: queue.Queue[np.ndarray | None] = queue.Queue()
        self._stream: Any = None
        self._closed = False
        self._wake = threading.Event()
        self.overflows = 0
        self.reopened = 0
        self._counted = 0
        from pfea_cli.audio.echo import SteadyClock  # echo.py imports this module

        self.clock = SteadyClock(rate)

    def _callback(self, indata: np.ndarray, frames: int, when: Any, status: Any) -> None:
        if status and status.input_overflow:
            self.overflows += 1
        # when the block's first sample was captured (for the echo canceller's reference)
        self.clock.tick(
            self._counted, time.monotonic() + when.inputBufferAdcTime - when.currentTime
        )
        self._counted += frames
        self._q.put(indata[:, 0].copy())

    def captured_at(self, stream_s: float) -> float:
        """time.monotonic() at which the sample at stream time `stream_s` was captured."""
        return self.clock.at(stream_s * self.rate)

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
            self._stream = None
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
        last = time.monotonic()
        while True:
            try:
                block = self._q.get(timeout=0.25)
            except queue.Empty:
                if self._closed:
                    return
                if time.monotonic() - last > self.stall_s:
                    self._recover(time.monotonic() - last)
                    last = time.monotonic()
                continue
            if block is None:
                return
            last = time.monotonic()
            yield AudioChunk(block, self.rate, start_s=n / self.rate)
            n += len(block)

    def _recover(self, silent_s: float) -> None:
        """Close the dead stream and open it again, waiting longer after each failure."""
        lost = time.monotonic() - silent_s
        detail = f"no audio from the input device for {silent_s:.1f} s"
        log.error("%s; reopening it", detail)
        self.on_state("lost", detail)
        self._drop_stream()
        delay = 0.5
        while not self._closed:
            try:
                try:
                    self.open()
                except AudioError:
                    reinitialize()  # the server came back as a new device: enumerate again
                    self.open()
                self.reopened += 1
                self.on_state(
                    "back", f"the input device is back after {time.monotonic() - lost:.0f} s"
                )
                return
            except AudioError as exc:
                log.info("input device still unavailable (%s); retrying in %.1f s", exc, delay)
            self._wake.wait(delay)
            delay = min(2 * delay, 8.0)

    def _drop_stream(self) -> None:
        stream, self._stream = self._stream, None
        abandon(stream, "input")

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._wake.set()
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
