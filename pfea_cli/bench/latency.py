"""`pfea latency-bench`: how soon pfea answers, stage by stage, through the real daemon.

Spoken commands (Piper's voice, pink room noise at 20 dB SNR, or the user's WAVs) are played into
the daemon in real time, one at a time, each after the previous command and its replies are
done; between them the room's noise goes on, as from a microphone. The daemon is the real one
(endpointer -> ASR -> agent -> TTS, its hearing ahead included); only its microphone and speaker
are replaced by this paced source and a recording sink.

The clock is the audio: every moment is measured in stream seconds, the samples fed to the
daemon so far (plus the wall time since the last chunk, less than one chunk), so the end of
speech is a sample index and not a guess. Per command: end of speech -> the endpoint fired ->
the transcript was ready -> the plan was ready -> the first reply reached the speaker.
"""

from __future__ import annotations

import os
import statistics
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pfea_cli.bench.asr import LEAD_S, RATE, Synth, VoiceSpec, compose, pink, speech_rms
from pfea_cli.config import Config
from pfea_cli.messages import AudioChunk, Utterance

COMMANDS: tuple[str, ...] = (
    "Put the apple on the plate",
    "Put the banana on the plate",
    "Pick up the pear and put it on the plate",
    "Put the orange on the plate",
    "Move the cup onto the plate",
    "Put the apple in the cup",
    "Put the banana next to the cup",
    "Put the pear on the plate, please",
)
"""Said in scene 4 (fruits, a plate, a cup); later ones find the earlier done, and still reply."""
SNR_DB = 20.0
STAGES = ("endpoint", "transcript", "plan", "first_audio")


@dataclass
class Clip:
    name: str
    samples: np.ndarray
    """16 kHz mono, with its own lead and trail."""
    speech_end_s: float
    """Where the speech ends within `samples`, seconds."""
    noise_rms: float


def speech_end(samples: np.ndarray, noise_rms: float) -> float:
    """End of speech: the last 10 ms frame louder than the noise and within 30 dB of the
    speech's own level."""
    n = RATE // 100
    frames = samples[: len(samples) // n * n].reshape(-1, n)
    e = np.mean(frames.astype(np.float64) ** 2, axis=1)
    floor = max(noise_rms**2 * 2.0, speech_rms(samples) ** 2 * 1e-3)
    loud = np.nonzero(e > floor)[0]
    return float((loud[-1] + 1) * n / RATE) if len(loud) else 0.0


def generated_clips(cfg: Config, cache_dir: Path, n: int) -> list[Clip]:
    synth = Synth(cfg, cache_dir)
    spec = VoiceSpec("piper-joe", "joe")
    clips = []
    for k in range(n):
        text = COMMANDS[k % len(COMMANDS)]
        clean = synth.speech(spec, text)
        voice = clean / (np.max(np.abs(clean)) + 1e-9) * 0.3
        noise_rms = speech_rms(voice) / 10 ** (SNR_DB / 20)
        samples = compose(clean, SNR_DB, "pink", seed=k)
        end = LEAD_S + speech_end(voice, noise_rms)
        clips.append(Clip(text, samples, end, noise_rms))
    return clips


def wav_clip(path: Path) -> Clip:
    from pfea_cli.audio.capture import read_wav, resample

    samples, rate = read_wav(path)
    x = resample(samples, rate, RATE)
    quiet = x[: RATE // 2] if len(x) > RATE else x[:0]
    noise_rms = float(np.sqrt(np.mean(quiet**2))) if len(quiet) else 1e-4
    tail = np.zeros(round(3.0 * RATE), np.float32)
    rng = np.random.default_rng(0)
    tail += (rng.standard_normal(len(tail)) * noise_rms).astype(np.float32)
    return Clip(path.name, np.concatenate([x, tail]), speech_end(x, noise_rms), noise_rms)


class PacedSource:
    """The clips in real time, one per turn, room noise between; `idle()` says when the next
    may start. Records the stream time of every chunk it hands on (the bench's clock)."""

    rate = RATE

    def __init__(self, clips: Sequence[Clip], idle: Callable[[], bool], chunk_s: float = 0.032):
        self.clips = list(clips)
        self.idle = idle
        self.n = max(1, round(chunk_s * RATE))
        self.starts: list[float] = []
        """Stream time at which each clip began."""
        self._closed = threading.Event()
        self._lock = threading.Lock()
        self.t0 = time.monotonic()
        """time.monotonic() of stream time 0."""
        self.done = threading.Event()

    def stream_time(self, mono: float) -> float:
        """Stream seconds at time.monotonic() `mono`: the samples the microphone had recorded
        by then (the audio clock), whether or not the daemon had read them yet."""
        return mono - self.t0

    def _noise(self, seconds: float, rms: float, rng: np.random.Generator) -> np.ndarray:
        return (pink(round(seconds * RATE), rng) * rms).astype(np.float32)

    def chunks(self) -> Iterator[AudioChunk]:
        rng = np.random.default_rng(1)
        rms = self.clips[0].noise_rms if self.clips else 1e-3
        t = 0.0
        due = self.t0 = time.monotonic()
        for clip in self.clips:
            # room noise until the daemon is done with the previous command (at least 1 s)
            waited = 0.0
            while (waited < 1.0 or not self.idle()) and waited < 120.0:
                yield from self._paced(self._noise(0.5, rms, rng), t, due)
                t, due, waited = t + 0.5, due + 0.5, waited + 0.5
                if self._closed.is_set():
                    return
            self.starts.append(t)
            yield from self._paced(clip.samples, t, due)
            t += len(clip.samples) / RATE
            due += len(clip.samples) / RATE
        while not self.idle() and not self._closed.is_set():
            yield from self._paced(self._noise(0.5, rms, rng), t, due)
            t, due = t + 0.5, due + 0.5
        self.done.set()

    def _paced(self, samples: np.ndarray, t: float, due: float) -> Iterator[AudioChunk]:
        for i in range(0, len(samples), self.n):
            if self._closed.is_set():
                return
            part = samples[i : i + self.n]
            end_due = due + (i + len(part)) / RATE
            delay = end_due - time.monotonic()
            if delay > 0:
                self._closed.wait(delay)
            yield AudioChunk(part, RATE, start_s=t + i / RATE)

    def close(self) -> None:
        self._closed.set()


@dataclass
class Probe:
    """Moments (time.monotonic()) the wrapped stages reached, for the turn under way."""

    source: PacedSource | None = None
    fired: list[tuple[float, float]] = field(default_factory=list)
    """(time.monotonic() the daemon acted on the endpoint, the utterance's end_s)."""
    transcribed: list[tuple[float, float]] = field(default_factory=list)
    """(time.monotonic(), the utterance's end_s) per transcription."""
    planned: list[float] = field(default_factory=list)
    played: list[float] = field(default_factory=list)

    def transcriber(self, inner: Any) -> Any:
        probe = self

        class Timed:
            name = inner.name

            def transcribe(self, utt: Utterance, hints: Any = None) -> Any:
                t = inner.transcribe(utt, hints)
                probe.transcribed.append((time.monotonic(), utt.end_s))
                return t

        return Timed()

    def sink(self, inner: Any) -> Any:
        probe = self

        class Timed:
            def play(self, audio: AudioChunk) -> None:
                probe.played.append(time.monotonic())
                inner.play(audio)

            def interrupt(self) -> None:
                inner.interrupt()

            def close(self) -> None:
                inner.close()

        return Timed()

    def hear(self, daemon: Any) -> None:
        """Record each endpoint as the daemon's hear() is called."""
        inner = daemon.hear

        def hear(utt: Utterance, fired_at: float | None = None) -> None:
            self.fired.append((time.monotonic(), utt.end_s))
            inner(utt, fired_at)

        daemon.hear = hear

    def handler(self, inner: Any) -> Any:
        """The agent session, its plan times recorded (made ahead, or reported in the turn)."""
        probe = self

        class Timed:
            def __getattr__(self, name: str) -> Any:
                return getattr(inner, name)

            def prepare(self, text: str) -> Any:
                prepared = inner.prepare(text)
                if getattr(prepared, "plan", None) is not None:
                    probe.planned.append(time.monotonic())
                return prepared

            def handle(self, text: str, report: Any, ask: Any = None, prepared: Any = None) -> Any:
                def timed(message: str) -> None:
                    if getattr(message, "kind", "") == "plan":
                        probe.planned.append(time.monotonic())
                    report(message)

                return inner.handle(text, timed, ask=ask, prepared=prepared)

        return Timed()


def turn_times(probe: Probe, source: PacedSource, clips: Sequence[Clip]) -> list[dict]:
    """Per clip: seconds after the end of speech at which each stage was reached."""
    st = source.stream_time
    rows = []
    for k, clip in enumerate(clips[: len(source.starts)]):
        end = source.starts[k] + clip.speech_end_s
        nxt = source.starts[k + 1] if k + 1 < len(source.starts) else float("inf")
        fired = [(st(m), u_end) for m, u_end in probe.fired if end - 1.5 < u_end < nxt]
        if not fired:
            rows.append({"clip": clip.name, "heard": False})
            continue
        e, utt_end = fired[-1]
        row = {"clip": clip.name, "heard": True, "endpoint": e - end}
        # the transcription of this utterance (ahead or at the endpoint), not of other audio
        ts = [st(m) for m, u_end in probe.transcribed if abs(u_end - utt_end) < 1e-3]
        ps = [st(m) for m in probe.planned if end - 1.5 < st(m) < nxt]
        played = [st(m) for m in probe.played if e - 1e-3 <= st(m) < nxt]
        row["transcript"] = ts[-1] - end if ts else None
        row["plan"] = ps[0] - end if ps else None
        row["first_audio"] = played[0] - end if played else None
        rows.append(row)
    return rows


def percentile(xs: Sequence[float], q: float) -> float:
    s = sorted(xs)
    if not s:
        return float("nan")
    k = (len(s) - 1) * q / 100
    lo, hi = int(k), min(int(k) + 1, len(s) - 1)
    return s[lo] + (s[hi] - s[lo]) * (k - lo)


def summary(rows: Sequence[dict]) -> dict[str, Any]:
    heard = [r for r in rows if r.get("heard")]
    out: dict[str, Any] = {"commands": len(rows), "heard": len(heard)}
    stages = {}
    for stage in STAGES:
        xs = [r[stage] for r in heard if r.get(stage) is not None]
        stages[f"speech_end_to_{stage}_s"] = _stats(xs)
    out["stages"] = stages
    gaps = [r["first_audio"] - r["endpoint"] for r in heard if r.get("first_audio") is not None]
    out["endpoint_to_first_audio_s"] = _stats(gaps)
    out["load_avg"] = [round(x, 2) for x in os.getloadavg()]
    out["cpus"] = os.cpu_count()
    return out


def _stats(xs: Sequence[float]) -> dict[str, Any]:
    return {
        "p50": round(percentile(xs, 50), 3),
        "p95": round(percentile(xs, 95), 3),
        "mean": round(statistics.fmean(xs), 3) if xs else float("nan"),
        "n": len(xs),
    }
