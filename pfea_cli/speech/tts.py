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


class SpeechQueue:
    """Speaks queued sentences on a background thread, in order.

    `say()` returns at once. `on_speaking(True/False)` brackets each playback so the endpointer
    can close its gate; errors are logged and reported via `on_error`, never raised into the
    caller (a broken voice must not stop the arm).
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
        self._q: queue.Queue[str | None] = queue.Queue()
        self._idle = threading.Event()
        self._idle.set()
        self._cut = threading.Event()
        self._pending = 0
        self._lock = threading.Lock()
        self.speaking = False
        self.spoken: list[str] = []
        self.synth_s = 0.0
        self.audio_s = 0.0
        self.first_audio_at: float | None = None
        """time.monotonic() when the first reply started playing (for latency reports)."""
        self._thread = threading.Thread(target=self._run, name="pfea-speech", daemon=True)
        self._thread.start()

    def say(self, text: str) -> None:
        text = text.strip()
        if not text:
            return
        with self._lock:
            self._pending += 1
            self._idle.clear()
        self._q.put(text)

    def wait(self, timeout: float | None = None) -> bool:
        """Block until everything queued has been spoken."""
        return self._idle.wait(timeout)

    def interrupt(self) -> None:
        """Drop what is queued and cut the current sentence short."""
        try:
            while True:
                if self._q.get_nowait() is not None:
                    self._done()
        except queue.Empty:
            pass
        self._cut.set()
        self.sink.interrupt()

    def close(self, timeout: float = 30.0) -> None:
        self.wait(timeout)
        self._q.put(None)
        self._thread.join(timeout=5.0)

    def _done(self) -> None:
        with self._lock:
            self._pending -= 1
            if self._pending <= 0:
                self._pending = 0
                self._idle.set()

    def _run(self) -> None:
        while True:
            text = self._q.get()
            if text is None:
                return
            self._cut.clear()
            try:
                # Sentence by sentence: the first is heard while the rest is synthesized.
                for part in sentences(text):
                    if self._cut.is_set():
                        break
                    t0 = time.perf_counter()
                    audio = self.speaker.synthesize(part)
                    self.synth_s += time.perf_counter() - t0
                    self.audio_s += audio.seconds
                    if not self.speaking:
                        self.speaking = True
                        self.on_speaking(True)
                    if self.first_audio_at is None:
                        self.first_audio_at = time.monotonic()
                    log.info("speaking (%.2f s): %s", audio.seconds, part)
                    self.sink.play(audio)
                if not self._cut.is_set():
                    self.spoken.append(text)
            except Exception as exc:  # report and go on: the next sentence may well work
                log.error("could not speak %r: %s", text, exc)
                self.on_error(f"could not speak: {exc}")
            finally:
                if self.speaking:
                    self.speaking = False
                    self.on_speaking(False)
                self._done()
