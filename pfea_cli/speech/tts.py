"""Text to speech: voices (voices/*.toml), the Speaker protocol, engines by name, and the queue
that speaks in the background so reporting a step never holds the arm up."""

from __future__ import annotations

import dataclasses
import importlib
import logging
import queue
import re
import threading
import time
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

from pfea_cli.config import TtsSettings
from pfea_cli.messages import AudioChunk
from pfea_cli.resources import data_path

log = logging.getLogger(__name__)


class TtsError(RuntimeError):
    """A voice cannot be loaded or cannot speak; the message says how to fix it."""


@dataclass(frozen=True)
class Voice:
    """One voices/*.toml file."""

    name: str
    engine: str
    """'piper', 'espeak', 'cosyvoice', 'wyoming'."""
    model: str = ""
    """piper: .onnx path (empty: the embedded joe voice); cosyvoice: local model directory."""
    speaker: str = ""
    """piper: speaker id; espeak: voice name ('en-us'); cosyvoice: SFT speaker id."""
    rate: int = 0
    """Output samples per second; 0: the model's own rate."""
    speed: float = 1.0
    """Speaking rate relative to normal (> 1 is faster)."""
    url: str = ""
    """cosyvoice: FastAPI server base URL ('http://127.0.0.1:50000'); empty: in-process."""
    mode: str = "sft"
    """cosyvoice: 'sft' (a trained speaker) or 'zero_shot' (clone `prompt_wav`)."""
    prompt_wav: str = ""
    """cosyvoice zero-shot: WAV of the voice to clone (relative to the voice file)."""
    prompt_text: str = ""
    """cosyvoice zero-shot: what is said in `prompt_wav`."""
    uri: str = ""
    """wyoming: the text-to-speech server, 'tcp://HOST:PORT' (wyoming-piper listens on 10200)."""
    voice: str = ""
    """wyoming: a voice the server offers (its info lists them); empty: the server's default."""
    path: str = ""
    """The file this voice was read from."""


class Speaker(Protocol):
    name: str

    def synthesize(self, text: str) -> AudioChunk:
        """The whole utterance as mono float32 at the engine's rate."""


ENGINES: dict[str, tuple[str, str]] = {
    "piper": ("pfea_cli.speech.piper", "PiperSpeaker"),
    "espeak": ("pfea_cli.speech.espeak", "EspeakSpeaker"),
    "cosyvoice": ("pfea_cli.speech.cosyvoice", "build_cosyvoice"),
    "wyoming": ("pfea_cli.speech.wyoming", "WyomingSpeaker"),
}


def voices_dir(settings: TtsSettings) -> Path:
    """`[tts] voices_dir`, else the voices pfea ships."""
    return Path(settings.voices_dir).expanduser() if settings.voices_dir else data_path("voices")


def list_voices(settings: TtsSettings) -> list[str]:
    return sorted(p.stem for p in voices_dir(settings).glob("*.toml"))


def load_voice(name: str, settings: TtsSettings) -> Voice:
    p = Path(name)
    if p.suffix != ".toml":
        p = voices_dir(settings) / f"{name}.toml"
    if not p.is_file():
        known = ", ".join(list_voices(settings)) or "none"
        raise TtsError(f"no voice '{name}' ({p} not found); known voices: {known}")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise TtsError(f"{p}: {exc}") from None
    fields = {f.name for f in dataclasses.fields(Voice)} - {"name", "path"}
    unknown = sorted(set(data) - fields)
    if unknown:
        raise TtsError(
            f"{p}: unknown key(s) {', '.join(unknown)}; known: {', '.join(sorted(fields))}"
        )
    if data.get("engine") not in ENGINES:
        raise TtsError(f"{p}: engine must be one of {', '.join(sorted(ENGINES))}")
    voice = Voice(name=p.stem, path=str(p), **data)
    if voice.prompt_wav and not Path(voice.prompt_wav).is_absolute():
        voice = dataclasses.replace(voice, prompt_wav=str(p.parent / voice.prompt_wav))
    return voice


def build_speaker(voice: Voice, settings: TtsSettings | None = None) -> Speaker:
    module, attr = ENGINES[voice.engine]
    factory = getattr(importlib.import_module(module), attr)
    return factory(voice, settings or TtsSettings())


def open_speaker(name: str, settings: TtsSettings) -> Speaker:
    """The named voice, else `tts.fallback_voice` when the voice exists but its engine cannot
    load (with a warning saying why). A misspelt voice name is an error, not a fallback."""
    voice = load_voice(name, settings)
    try:
        return build_speaker(voice, settings)
    except TtsError as exc:
        fallback = settings.fallback_voice
        if not fallback or fallback == name:
            raise
        log.warning("voice '%s' unavailable (%s); falling back to '%s'", name, exc, fallback)
        return build_speaker(load_voice(fallback, settings), settings)


_SENTENCE_END = re.compile(r"(?<=[.!?;])\s+(?=\S)")


def sentences(text: str) -> list[str]:
    """Split after . ! ? ; followed by a space ('Plan: 1) Put the pear on the plate. 2) ...')."""
    return [s.strip() for s in _SENTENCE_END.split(text) if s.strip()]


@dataclass(frozen=True)
class Played:
    """One sentence pfea played: what and when (time.monotonic())."""

    text: str
    start: float
    end: float


class SpeechQueue:
    """Speaks queued text on background threads, in order, with no gaps between sentences.

    `say()` returns at once. One thread synthesises sentence by sentence (from a cache of
    pre-synthesised phrases when it has them) and runs ahead of a second thread that plays them,
    so the next sentence is ready when the last one ends. `on_speaking(True/False)` brackets
    each text's playback; errors are logged and reported via `on_error`, never raised into the
    caller (a broken voice must not stop the arm). A thread that died is started again by
    revive() (the daemon's watchdog calls it).
    """

    def __init__(
        self,
        speaker: Speaker,
        sink,
        on_speaking: Callable[[bool], None] | None = None,
        on_error: Callable[[str], None] | None = None,
    ) -> None:
        self.speaker = speaker
        self.sink = sink
        self.on_speaking = on_speaking or (lambda _s: None)
        self.on_error = on_error or (lambda _m: None)
        self._texts: queue.Queue[tuple[int, int, str] | None] = queue.Queue()
        self._audio: queue.Queue[tuple[int, int, str, AudioChunk | None] | None] = queue.Queue()
        self._idle = threading.Event()
        self._idle.set()
        self._lock = threading.Lock()
        self._synth_lock = threading.Lock()
        self._pending: set[int] = set()
        self._next_id = 0
        self._gen = 0
        self.cache: dict[str, AudioChunk] = {}
        """Sentence -> its audio, synthesised ahead (fixed phrases, a prepared first reply)."""
        self.speaking = False
        self.spoken: list[str] = []
        self.played: list[Played] = []
        """The last sentences played (for telling pfea's own voice from the user's)."""
        self.synth_s = 0.0
        self.audio_s = 0.0
        self.first_audio_at: float | None = None
        """time.monotonic() when the first reply started playing (for latency reports)."""
        self.restarts = 0
        self._threads: list[threading.Thread] = []
        self._start()

    def _start(self) -> None:
        self._threads = [
            threading.Thread(target=self._synth_loop, name="pfea-synth", daemon=True),
            threading.Thread(target=self._play_loop, name="pfea-speech", daemon=True),
        ]
        for t in self._threads:
            t.start()

    def revive(self) -> bool:
        """Start the threads again if one died; True when one had."""
        if all(t.is_alive() for t in self._threads):
            return False
        self.restarts += 1
        log.error("a speech thread died; starting them again (restart %d)", self.restarts)
        self.interrupt()
        self._texts.put(None)
        self._audio.put(None)
        for t in self._threads:
            t.join(timeout=2.0)
        self._texts, self._audio = queue.Queue(), queue.Queue()
        self._start()
        return True

    def say(self, text: str) -> None:
        text = text.strip()
        if not text:
            return
        with self._lock:
            self._next_id += 1
            ident = self._next_id
            self._pending.add(ident)
            self._idle.clear()
            gen = self._gen
        self._texts.put((gen, ident, text))

    def prepare(self, text: str) -> None:
        """Synthesise `text` now into the cache, so saying it later starts at once."""
        for part in sentences(text):
            if part not in self.cache:
                self.cache[part] = self._synthesize(part)

    def wait(self, timeout: float | None = None) -> bool:
        """Block until everything queued has been spoken."""
        return self._idle.wait(timeout)

    def played_between(self, start: float, end: float) -> list[str]:
        """Sentences whose playback overlapped [start, end] (time.monotonic())."""
        now = time.monotonic()
        with self._lock:
            return [p.text for p in self.played if p.start <= end and (p.end or now) >= start]

    def interrupt(self) -> None:
        """Drop what is queued and cut the current sentence short."""
        with self._lock:
            self._gen += 1
            self._pending.clear()
            self._idle.set()
        self.sink.interrupt()

    def close(self, timeout: float = 30.0) -> None:
        self.wait(timeout)
        self._texts.put(None)
        for t in self._threads:
            t.join(timeout=5.0)

    def _current(self, gen: int) -> bool:
        with self._lock:
            return gen == self._gen

    def _done(self, ident: int) -> None:
        with self._lock:
            self._pending.discard(ident)
            if not self._pending:
                self._idle.set()

    def _synthesize(self, part: str) -> AudioChunk:
        with self._synth_lock:  # engines (Piper's phonemizer) are not safe to share
            t0 = time.perf_counter()
            audio = self.speaker.synthesize(part)
            self.synth_s += time.perf_counter() - t0
        return audio

    def _synth_loop(self) -> None:
        while (item := self._texts.get()) is not None:
            gen, ident, text = item
            try:
                for part in sentences(text):
                    if not self._current(gen):
                        break
                    audio = self.cache.get(part) or self._synthesize(part)
                    self._audio.put((gen, ident, part, audio))
                self._audio.put((gen, ident, text, None))  # the text's end
            except Exception as exc:  # report and go on: the next text may well work
                log.error("could not speak %r: %s", text, exc)
                self._safe(self.on_error, f"could not speak: {exc}")
                self._audio.put((gen, ident, "", None))
        self._audio.put(None)

    def _play_loop(self) -> None:
        while (item := self._audio.get()) is not None:
            gen, ident, part, audio = item
            if audio is None:  # the end of a text (part: the text; '' when it failed)
                if part and self._current(gen):
                    self.spoken.append(part)
                self._bracket(False)
                self._done(ident)
                continue
            if not self._current(gen):  # interrupted: drop what was synthesised ahead
                self._bracket(False)
                continue
            self._bracket(True)
            if self.first_audio_at is None:
                self.first_audio_at = time.monotonic()
            log.info("speaking (%.2f s): %s", audio.seconds, part)
            played = Played(part, time.monotonic(), 0.0)
            with self._lock:
                self.played = [*self.played[-19:], played]
            try:
                self.sink.play(audio)
                self.audio_s += audio.seconds
            except Exception as exc:
                log.error("could not play %r: %s", part, exc)
                self._safe(self.on_error, f"could not play: {exc}")
            with self._lock:
                self.played[-1] = Played(part, played.start, time.monotonic())
        self._bracket(False)

    def _bracket(self, speaking: bool) -> None:
        if self.speaking != speaking:
            self.speaking = speaking
            self._safe(self.on_speaking, speaking)

    @staticmethod
    def _safe(callback: Callable, arg: object) -> None:
        try:
            callback(arg)
        except Exception:  # a display's error must not silence the voice
            log.exception("speech callback failed")
