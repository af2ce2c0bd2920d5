"""CosyVoice, the paper's TTS: its FastAPI server, or in-process from a user's CosyVoice install.

Server protocol (CosyVoice `runtime/python/fastapi/server.py`): `/inference_sft` takes form
fields `tts_text`, `spk_id`; `/inference_zero_shot` takes `tts_text`, `prompt_text` and the file
`prompt_wav` (multipart). Both answer with a stream of raw little-endian int16 mono PCM at the
model's rate (no header), chunked as the model produces it.
"""

from __future__ import annotations

import http.client
import importlib.util
import logging
import socket
import time
import urllib.parse
import uuid
from pathlib import Path

import numpy as np

from pfea_cli.config import TtsSettings
from pfea_cli.messages import AudioChunk
from pfea_cli.speech.tts import TtsError, Voice

log = logging.getLogger(__name__)


def build_cosyvoice(voice: Voice, settings: TtsSettings):
    if voice.mode not in ("sft", "zero_shot"):
        raise TtsError(f"{voice.path}: mode must be 'sft' or 'zero_shot', not '{voice.mode}'")
    if voice.mode == "zero_shot":
        if not voice.prompt_wav or not Path(voice.prompt_wav).is_file():
            raise TtsError(
                f"{voice.path}: zero-shot needs prompt_wav, a WAV of the voice to "
                f"clone ({voice.prompt_wav or 'unset'} not found)"
            )
        if not voice.prompt_text:
            raise TtsError(f"{voice.path}: zero-shot needs prompt_text (what prompt_wav says)")
    elif not voice.speaker:
        raise TtsError(f"{voice.path}: sft mode needs speaker (an SFT speaker id of the model)")
    if voice.url:
        return CosyVoiceServerSpeaker(voice, settings)
    return CosyVoiceLocalSpeaker(voice, settings)


def _multipart(fields: dict[str, str], files: dict[str, tuple[str, bytes]]) -> tuple[bytes, str]:
    boundary = uuid.uuid4().hex
    out = bytearray()
    for k, v in fields.items():
        out += (
            f'--{boundary}\r\nContent-Disposition: form-data; name="{k}"\r\n\r\n{v}\r\n'
        ).encode()
    for k, (filename, data) in files.items():
        out += (
            f'--{boundary}\r\nContent-Disposition: form-data; name="{k}"; '
            f'filename="{filename}"\r\nContent-Type: audio/wav\r\n\r\n'
        ).encode()
        out += data + b"\r\n"
    out += f"--{boundary}--\r\n".encode()
    return bytes(out), f"multipart/form-data; boundary={boundary}"


class CosyVoiceServerSpeaker:
    name = "cosyvoice"

    def __init__(self, voice: Voice, settings: TtsSettings) -> None:
        u = urllib.parse.urlsplit(voice.url)
        if u.scheme not in ("http", "https") or not u.hostname:
            raise TtsError(f"{voice.path}: url must look like http://HOST:PORT, not {voice.url!r}")
        self.voice = voice
        self.host, self.port, self.https = u.hostname, u.port, u.scheme == "https"
        self.base_path = u.path.rstrip("/")
        self.rate = voice.rate or 22050
        self.timeout_s = settings.timeout_s
        self._prompt = Path(voice.prompt_wav).read_bytes() if voice.mode == "zero_shot" else b""

    def _request(self, text: str) -> tuple[str, bytes, str]:
        if self.voice.mode == "sft":
            form = urllib.parse.urlencode({"tts_text": text, "spk_id": self.voice.speaker})
            return "/inference_sft", form.encode(), "application/x-www-form-urlencoded"
        body, ctype = _multipart(
            {"tts_text": text, "prompt_text": self.voice.prompt_text},
            {"prompt_wav": (Path(self.voice.prompt_wav).name, self._prompt)},
        )
        return "/inference_zero_shot", body, ctype

    def synthesize(self, text: str) -> AudioChunk:
        path, body, ctype = self._request(text)
        where = f"CosyVoice server {self.voice.url}{path}"
        cls = http.client.HTTPSConnection if self.https else http.client.HTTPConnection
        conn = cls(self.host, self.port, timeout=self.timeout_s)
        got = bytearray()
        t0 = time.perf_counter()
        try:
            conn.request("POST", self.base_path + path, body=body, headers={"Content-Type": ctype})
            resp = conn.getresponse()
            if resp.status != 200:
                detail = resp.read(300).decode(errors="replace").strip()
                raise TtsError(f"{where} answered {resp.status}: {detail or resp.reason}")
            while True:
                block = resp.read1(65536) if hasattr(resp, "read1") else resp.read(65536)
                if not block:
                    break
                got += block
        except (ConnectionRefusedError, socket.gaierror) as exc:
            raise TtsError(
                f"{where} unreachable ({exc}); start it or fix url in {self.voice.path}"
            ) from None
        except TimeoutError:
            raise TtsError(f"{where} sent nothing for {self.timeout_s} s (tts.timeout_s)") from None
        except (http.client.IncompleteRead, http.client.HTTPException, ConnectionError) as exc:
            raise TtsError(
                f"{where} dropped the connection after {len(got)} bytes of audio "
                f"({type(exc).__name__}); is the server still running?"
            ) from None
        finally:
            conn.close()
        if not got:
            raise TtsError(f"{where} returned no audio for {text!r}")
        if len(got) % 2:
            raise TtsError(f"{where} returned {len(got)} bytes, not 16-bit PCM; check the server")
        pcm = np.frombuffer(bytes(got), dtype="<i2").astype(np.float32) / 32768.0
        log.info(
            "cosyvoice server: %.2f s of audio in %.2f s",
            len(pcm) / self.rate,
            time.perf_counter() - t0,
        )
        return AudioChunk(pcm, self.rate)


class CosyVoiceLocalSpeaker:
    """In-process CosyVoice (`cosyvoice.cli.cosyvoice`), from the user's CosyVoice checkout."""

    name = "cosyvoice"

    def __init__(self, voice: Voice, settings: TtsSettings) -> None:
        if importlib.util.find_spec("cosyvoice") is None:
            raise TtsError(
                "in-process CosyVoice needs the CosyVoice repository on PYTHONPATH "
                "(github.com/FunAudioLLM/CosyVoice, with third_party/Matcha-TTS); "
                f"or set url in {voice.path} to a running CosyVoice server"
            )
        model = Path(voice.model).expanduser()
        if not voice.model or not model.is_dir():
            raise TtsError(
                f"{voice.path}: model must be a local CosyVoice model directory "
                f"({voice.model or 'unset'} not found)"
            )
        from cosyvoice.cli import cosyvoice as cv

        # CosyVoice2 directories carry cosyvoice2.yaml, CosyVoice 1 cosyvoice.yaml.
        cls = cv.CosyVoice2 if (model / "cosyvoice2.yaml").is_file() else cv.CosyVoice
        try:
            self.model = cls(str(model))
        except Exception as exc:  # CosyVoice raises bare exceptions for bad directories
            raise TtsError(f"cannot load CosyVoice from {model}: {exc}") from None
        self.voice = voice
        self.rate = int(self.model.sample_rate)
        self._prompt = None
        if voice.mode == "zero_shot":
            from cosyvoice.utils.file_utils import load_wav

            self._prompt = load_wav(voice.prompt_wav, 16000)

    def synthesize(self, text: str) -> AudioChunk:
        speed = self.voice.speed or 1.0
        if self.voice.mode == "sft":
            out = self.model.inference_sft(text, self.voice.speaker, stream=False, speed=speed)
        else:
            out = self.model.inference_zero_shot(
                text, self.voice.prompt_text, self._prompt, stream=False, speed=speed
            )
        parts = [np.asarray(o["tts_speech"].numpy(), dtype=np.float32).reshape(-1) for o in out]
        if not parts:
            raise TtsError(f"CosyVoice produced no audio for {text!r}")
        return AudioChunk(np.concatenate(parts), self.rate)
