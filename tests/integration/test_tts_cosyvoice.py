"""CosyVoice server client against a loopback server speaking CosyVoice's FastAPI protocol:
form fields in, a chunked stream of raw int16 PCM out; plus its failure modes."""

from __future__ import annotations

import email.parser
import email.policy
import socket
import threading
import urllib.parse
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import numpy as np
import pytest

from pfea_cli.config import TtsSettings
from pfea_cli.speech.cosyvoice import CosyVoiceServerSpeaker, build_cosyvoice
from pfea_cli.speech.tts import TtsError, Voice, load_voice

RATE = 22050


def tone_pcm(text: str) -> bytes:
    """What the fake model 'says': 0.05 s of 220 Hz per character, as int16 bytes."""
    t = np.arange(round(0.05 * RATE * len(text))) / RATE
    return (np.sin(2 * np.pi * 220 * t) * 0.5 * 32767).astype("<i2").tobytes()


class FakeCosyVoice(BaseHTTPRequestHandler):
    protocol_version = "HTTP/1.1"
    mode = "ok"  # ok | error | drop | odd | silent
    seen: list[dict] = []

    def log_message(self, *args) -> None:
        pass

    def _form(self) -> dict:
        body = self.rfile.read(int(self.headers["Content-Length"]))
        ctype = self.headers["Content-Type"]
        if ctype.startswith("application/x-www-form-urlencoded"):
            return {k: v[0] for k, v in urllib.parse.parse_qs(body.decode()).items()}
        msg = email.parser.BytesParser(policy=email.policy.HTTP).parsebytes(
            f"Content-Type: {ctype}\r\n\r\n".encode() + body
        )
        form = {}
        for part in msg.iter_parts():
            name = part.get_param("name", header="content-disposition")
            form[name] = part.get_payload(decode=True)
            if part.get_filename() is None:
                form[name] = form[name].decode()
        return form

    def do_POST(self) -> None:
        form = self._form()
        path = self.path
        self.seen.append({"path": path, **form})
        need = {
            "/inference_sft": {"tts_text", "spk_id"},
            "/inference_zero_shot": {"tts_text", "prompt_text", "prompt_wav"},
        }.get(path)
        if need is None or not need <= set(form) or self.mode == "error":
            self.send_response(500 if self.mode == "error" else 422)
            msg = b"Internal Server Error"
            self.send_header("Content-Length", str(len(msg)))
            self.end_headers()
            self.wfile.write(msg)
            return
        pcm = tone_pcm(form["tts_text"])
        if self.mode == "odd":
            pcm = pcm[:-1]
        self.send_response(200)
        self.send_header("Content-Type", "application/octet-stream")
        self.send_header("Transfer-Encoding", "chunked")
        self.end_headers()
        if self.mode == "silent":
            self.wfile.write(b"0\r\n\r\n")
            return
        step = 4410
        for i in range(0, len(pcm), step):
            block = pcm[i : i + step]
            self.wfile.write(f"{len(block):x}\r\n".encode() + block + b"\r\n")
            self.wfile.flush()
            if self.mode == "drop" and i >= step:
                # the model process dies mid-stream: no terminating chunk, socket torn down
                self.connection.shutdown(socket.SHUT_RDWR)
                self.close_connection = True
                return
        self.wfile.write(b"0\r\n\r\n")


@pytest.fixture
def cosyvoice_server():
    FakeCosyVoice.mode = "ok"
    FakeCosyVoice.seen = []
    srv = ThreadingHTTPServer(("127.0.0.1", 0), FakeCosyVoice)
    threading.Thread(target=srv.serve_forever, args=(0.05,), daemon=True).start()
    yield f"http://127.0.0.1:{srv.server_address[1]}", FakeCosyVoice
    srv.shutdown()
    srv.server_close()


def voice(url: str, **kw) -> Voice:
    base = dict(
        name="t",
        engine="cosyvoice",
        url=url,
        mode="sft",
        speaker="英文女",
        rate=RATE,
        path="voices/t.toml",
    )
    return Voice(**{**base, **kw})


def test_sft_streams_pcm_at_the_model_rate(cosyvoice_server) -> None:
    url, fake = cosyvoice_server
    speaker = build_cosyvoice(voice(url), TtsSettings())
    assert isinstance(speaker, CosyVoiceServerSpeaker)
    audio = speaker.synthesize("I placed the apple.")
    assert audio.rate == RATE
    expected = np.frombuffer(tone_pcm("I placed the apple."), "<i2") / 32768.0
    np.testing.assert_allclose(audio.samples, expected, atol=1e-6)
    assert fake.seen == [
        {"path": "/inference_sft", "tts_text": "I placed the apple.", "spk_id": "英文女"}
    ]


def test_zero_shot_uploads_the_prompt_wav(cosyvoice_server) -> None:
    url, fake = cosyvoice_server
    clone = load_voice("cosyvoice-clone", TtsSettings())
    v = voice(
        url,
        mode="zero_shot",
        speaker="",
        prompt_wav=clone.prompt_wav,
        prompt_text=clone.prompt_text,
    )
    audio = build_cosyvoice(v, TtsSettings()).synthesize("Done.")
    assert audio.seconds == pytest.approx(0.05 * 5, abs=0.01)
    (req,) = fake.seen
    assert req["path"] == "/inference_zero_shot"
    assert req["prompt_text"] == clone.prompt_text
    assert req["prompt_wav"] == Path(clone.prompt_wav).read_bytes()


def test_dropped_connection_mid_stream_is_a_clear_error(cosyvoice_server) -> None:
    url, fake = cosyvoice_server
    fake.mode = "drop"
    with pytest.raises(TtsError, match=r"dropped the connection after \d+ bytes"):
        build_cosyvoice(voice(url), TtsSettings()).synthesize("A long sentence to stream out.")


@pytest.mark.parametrize(
    ("mode", "message"),
    [
        ("error", "answered 500: Internal Server Error"),
        ("silent", "returned no audio"),
        ("odd", "not 16-bit PCM"),
    ],
)
def test_server_failures(cosyvoice_server, mode, message) -> None:
    url, fake = cosyvoice_server
    fake.mode = mode
    with pytest.raises(TtsError, match=message):
        build_cosyvoice(voice(url), TtsSettings()).synthesize("Hello there.")


def test_unreachable_server_names_the_fix() -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(TtsError, match="unreachable.*start it or fix url"):
        build_cosyvoice(voice(f"http://127.0.0.1:{port}"), TtsSettings()).synthesize("Hi.")


def test_voice_file_errors() -> None:
    with pytest.raises(TtsError, match="sft mode needs speaker"):
        build_cosyvoice(voice("http://x:1", speaker=""), TtsSettings())
    with pytest.raises(TtsError, match="zero-shot needs prompt_wav"):
        build_cosyvoice(
            voice("http://x:1", mode="zero_shot", prompt_wav="/nope.wav"), TtsSettings()
        )
    with pytest.raises(TtsError, match="url must look like"):
        build_cosyvoice(voice("localhost:50000"), TtsSettings())


def test_in_process_without_cosyvoice_installed_says_how_to_get_it() -> None:
    import importlib.util

    if importlib.util.find_spec("cosyvoice") is not None:
        pytest.skip("a CosyVoice install is importable here")
    with pytest.raises(TtsError, match="CosyVoice repository on PYTHONPATH"):
        build_cosyvoice(voice(""), TtsSettings())
