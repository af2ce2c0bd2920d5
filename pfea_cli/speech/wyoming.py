"""Speech engines over the Wyoming protocol, Home Assistant's voice stack: `[asr] engine =
"wyoming"` sends each utterance to a Wyoming speech-to-text server (wyoming-faster-whisper ...),
and a voice with `engine = "wyoming"` asks a text-to-speech server (wyoming-piper ...) for audio.

Every utterance and sentence is one connection, as the servers expect (they hang up after the
transcript). When an engine is built it asks the server `describe` and logs what it offers.
Speech-to-text gets 16 kHz 16-bit mono, the format every Wyoming server takes; a voice's audio
comes at whatever rate, width and channels the server's audio-start names.

Scene biasing: the transcribe event carries the visible objects (`transcript_names`) and the
Whisper prompt (`context.initial_prompt`). Servers that read neither (wyoming-faster-whisper 3.8
takes its prompt from its own --initial-prompt) lose nothing more: the agent's near-miss hearing
corrects every transcript towards what is in view, for every engine.
"""

from __future__ import annotations

import asyncio
import logging
import time
import urllib.parse
from collections.abc import Awaitable, Callable
from typing import Any, TypeVar

import numpy as np

from pfea_cli.audio.capture import resample
from pfea_cli.config import AsrSettings, TtsSettings
from pfea_cli.messages import AsrHints, AudioChunk, Transcript, Utterance
from pfea_cli.speech.asr import AsrError
from pfea_cli.speech.tts import TtsError, Voice

log = logging.getLogger(__name__)

T = TypeVar("T")

ASR_RATE = 16000
"""Samples per second sent to speech-to-text (Home Assistant sends 16 kHz 16-bit mono too)."""
CHUNK_SAMPLES = 1024
"""Samples per audio-chunk event."""


def check_uri(uri: str, where: str) -> str:
    """`uri` when it is tcp://HOST:PORT or unix:///PATH; else a one-line error naming `where`."""
    u = urllib.parse.urlsplit(uri)
    try:
        ok = (u.scheme == "tcp" and bool(u.hostname) and u.port is not None) or (
            u.scheme == "unix" and bool(u.path)
        )
    except ValueError:  # a port that is not a number
        ok = False
    if not ok:
        raise ValueError(f"{where} must look like tcp://HOST:PORT or unix:///PATH, not {uri!r}")
    return uri


class Link:
    """One Wyoming server: opens a connection per call and turns every way it can fail into one
    line naming the server and the setting that points at it."""

    def __init__(
        self, uri: str, role: str, where: str, timeout_s: float, error: type[Exception]
    ) -> None:
        self.role = role
        """'speech-to-text' or 'text-to-speech'."""
        self.where = where
        """The setting holding the uri ('[asr] uri', 'uri in voices/x.toml')."""
        self.timeout_s = timeout_s
        self.error = error
        try:
            self.uri = check_uri(uri, where)
        except ValueError as exc:
            raise error(str(exc)) from None

    def fail(self, why: str) -> Exception:
        return self.error(f"Wyoming {self.role} server {self.uri}: {why}")

    def call(self, talk: Callable[[Any], Awaitable[T]]) -> T:
        """Run `talk(client)` on a fresh connection (from a thread with no event loop)."""
        return asyncio.run(self._call(talk))

    async def _call(self, talk: Callable[[Any], Awaitable[T]]) -> T:
        from wyoming.client import AsyncClient

        client = AsyncClient.from_uri(
            self.uri, connect_timeout=self.timeout_s, read_timeout=self.timeout_s
        )
        try:
            await client.connect()
        except TimeoutError:
            raise self.fail(f"no answer within {self.timeout_s:g} s; is it running?") from None
        except OSError as exc:
            why = "refused" if isinstance(exc, ConnectionRefusedError) else exc.strerror or exc
            raise self.fail(f"cannot connect ({why}); start it or fix {self.where}") from None
        try:
            return await talk(client)
        except TimeoutError:
            raise self.fail(f"sent nothing for {self.timeout_s:g} s (timeout_s)") from None
        except (ConnectionError, OSError) as exc:
            raise self.fail(f"dropped the connection ({type(exc).__name__})") from None
        finally:
            try:
                await client.disconnect()
            except OSError:
                pass

    async def read_until(self, client: Any, *wanted: Any) -> Any:
        """The next event of one of the `wanted` types (skipping others); an error event or a
        closed connection is an error."""
        from wyoming.error import Error

        while True:
            event = await client.read_event()
            if event is None:
                raise self.fail("closed the connection before answering; is it still running?")
            if Error.is_type(event.type):
                raise self.fail(Error.from_event(event).text)
            if any(kind.is_type(event.type) for kind in wanted):
                return event

    def describe(self) -> Any:
        """The server's info (what programs, models and voices it offers)."""
        from wyoming.info import Describe, Info

        async def talk(client: Any) -> Any:
            await client.write_event(Describe().event())
            return Info.from_event(await self.read_until(client, Info))

        return self.call(talk)


def _pcm16(samples: np.ndarray) -> bytes:
    return (np.clip(samples, -1.0, 1.0) * 32767.0).astype("<i2").tobytes()


class WyomingTranscriber:
    """Speech to text on a Wyoming server (`[asr] uri`)."""

    name = "wyoming"

    def __init__(self, settings: AsrSettings) -> None:
        if not settings.uri:
            raise AsrError(
                "asr.engine 'wyoming' needs [asr] uri, e.g. uri = \"tcp://127.0.0.1:10300\" "
                "(a wyoming-faster-whisper server)"
            )
        self.settings = settings
        self.link = Link(settings.uri, "speech-to-text", "[asr] uri", settings.timeout_s, AsrError)
        info = self.link.describe()
        programs = [p for p in info.asr if p.installed]
        if not programs:
            raise self.link.fail("offers no speech-to-text; point [asr] uri at an ASR server")
        self.program = programs[0]
        models = [m.name for m in self.program.models if m.installed]
        self.offers = f"{self.program.name} ({', '.join(models) or 'no model'})"
        """What the server said it runs, for logs and `engine` in transcripts."""
        log.info("Wyoming speech-to-text at %s: %s", settings.uri, self.offers)
        lang = settings.language
        self.language = None if lang in ("", "auto") else lang
        self.last_wait_s = 0.0
        """Seconds from audio-stop to the transcript in the last call (server compute)."""

    def _request(self, hints: AsrHints | None) -> Any:
        from wyoming.asr import Transcribe

        hints = hints or AsrHints()
        return Transcribe(
            language=self.language,
            context={"initial_prompt": hints.prompt} if hints.prompt else None,
            transcript_names=hints.hotwords.split() if hints.hotwords else None,
        )

    def transcribe(self, utterance: Utterance, hints: AsrHints | None = None) -> Transcript:
        from wyoming.asr import Transcript as WyTranscript
        from wyoming.audio import AudioChunk as WyChunk
        from wyoming.audio import AudioStart, AudioStop

        pcm = _pcm16(resample(utterance.samples, utterance.rate, ASR_RATE))
        fmt = {"rate": ASR_RATE, "width": 2, "channels": 1}
        step = CHUNK_SAMPLES * 2
        request = self._request(hints)

        async def talk(client: Any) -> Any:
            await client.write_event(request.event())
            await client.write_event(AudioStart(**fmt).event())
            for i in range(0, len(pcm), step):
                await client.write_event(WyChunk(audio=pcm[i : i + step], **fmt).event())
            await client.write_event(AudioStop().event())
            stopped = time.perf_counter()
            got = WyTranscript.from_event(await self.link.read_until(client, WyTranscript))
            self.last_wait_s = time.perf_counter() - stopped
            return got

        t0 = time.perf_counter()
        got = self.link.call(talk)
        return Transcript(
            text=(got.text or "").strip(),
            engine=f"wyoming/{self.program.name}",
            language=got.language or self.language or "",
            audio_s=utterance.seconds,
            compute_s=time.perf_counter() - t0,
        )


class WyomingSpeaker:
    """A voice on a Wyoming text-to-speech server (`uri` in the voice file)."""

    name = "wyoming"

    def __init__(self, voice: Voice, settings: TtsSettings) -> None:
        if not voice.uri:
            raise TtsError(
                f"{voice.path}: engine 'wyoming' needs uri, e.g. uri = \"tcp://127.0.0.1:10200\" "
                "(a wyoming-piper server)"
            )
        self.voice = voice
        where = f"uri in {voice.path}"
        self.link = Link(voice.uri, "text-to-speech", where, settings.timeout_s, TtsError)
        info = self.link.describe()
        programs = [p for p in info.tts if p.installed]
        if not programs:
            raise self.link.fail(f"offers no text-to-speech; fix {where}")
        names = [v.name for p in programs for v in p.voices if v.installed]
        if voice.voice and voice.voice not in names:
            shown = ", ".join(names[:8]) + (" ..." if len(names) > 8 else "")
            raise self.link.fail(f"has no voice '{voice.voice}' ({voice.path}); it offers {shown}")
        log.info(
            "Wyoming text-to-speech at %s: %s with %d voices; speaking with %s",
            voice.uri,
            programs[0].name,
            len(names),
            voice.voice or "the server's default voice",
        )

    def _request(self, text: str) -> Any:
        from wyoming.tts import Synthesize, SynthesizeVoice

        v = self.voice
        chosen = SynthesizeVoice(name=v.voice or None, speaker=v.speaker or None)
        return Synthesize(text=text, voice=chosen if (v.voice or v.speaker) else None)

    def synthesize(self, text: str) -> AudioChunk:
        from wyoming.audio import AudioChunk as WyChunk
        from wyoming.audio import AudioChunkConverter, AudioStart, AudioStop

        async def talk(client: Any) -> tuple[int, bytes]:
            await client.write_event(self._request(text).event())
            start = AudioStart.from_event(await self.link.read_until(client, AudioStart))
            # to 16-bit mono at the server's own rate, whatever width and channels it sends
            convert = AudioChunkConverter(rate=start.rate, width=2, channels=1)
            pcm = bytearray()
            while True:
                event = await self.link.read_until(client, WyChunk, AudioStop)
                if AudioStop.is_type(event.type):
                    return start.rate, bytes(pcm)
                pcm += convert.convert(WyChunk.from_event(event)).audio

        t0 = time.perf_counter()
        rate, pcm = self.link.call(talk)
        if not pcm:
            raise self.link.fail(f"returned no audio for {text!r}")
        samples = np.frombuffer(pcm, dtype="<i2").astype(np.float32) / 32768.0
        if self.voice.rate and self.voice.rate != rate:
            samples, rate = resample(samples, rate, self.voice.rate), self.voice.rate
        log.info(
            "wyoming: %.2f s of audio in %.2f s", len(samples) / rate, time.perf_counter() - t0
        )
        return AudioChunk(samples, rate)
