"""Issue 15 "Done when": a deterministic, time-bounded fuzz of everything that reads input pfea
does not control (LLM replies, config files, WAV files, the control socket, generated code).

Each target gets a fixed number of cases from a fixed seed, and every case runs under a
watchdog. A case passes when it returns a well-formed value or raises the target's own error
type with a one-line message; a traceback (any other exception) or a hang fails it. A failing
test lists every failing case (kind of input, exception and message) so the fix can be checked
case by case.

A target that fails gets fixed, not marked: no case here is expected to fail.
"""

from __future__ import annotations

import json
import math
import random
import re
import signal
import socket
import struct
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

SEED = 15
CASE_S = 10.0
"""Watchdog per case, seconds: longer is a hang."""
MAX_MESSAGE = 1000
"""An error message longer than this is not one readable line (issue 15 item 9)."""


class Hang(Exception):
    pass


@contextmanager
def watchdog(seconds: float = CASE_S) -> Iterator[None]:
    def ring(signum: int, frame: Any) -> None:
        raise Hang(f"no answer within {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, ring)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def one_line(message: str) -> str:
    """'' when `message` is a usable one-line error, else what is wrong with it."""
    if not message.strip():
        return "empty message"
    if "\n" in message:
        return "message spans several lines"
    if len(message) > MAX_MESSAGE:
        return f"message is {len(message)} characters"
    return ""


def fuzz(
    cases: list[tuple[str, Any]],
    target: Callable[[Any], Any],
    expected: tuple[type[BaseException], ...],
    check: Callable[[Any], str] = lambda value: "",
) -> list[str]:
    """Run every case; the list of failures ('kind: what went wrong')."""
    failures = []
    for kind, case in cases:
        try:
            with watchdog():
                problem = check(target(case))
        except Hang as exc:
            problem = f"hang: {exc}"
        except expected as exc:
            problem = one_line(str(exc))
        except RecursionError:
            problem = "traceback: RecursionError"
        except Exception as exc:  # noqa: BLE001 - the point: anything else is a crash
            problem = f"traceback: {type(exc).__name__}: {str(exc)[:120]}"
        if problem:
            failures.append(f"{kind}: {problem}")
    return failures


def report(failures: list[str], total: int) -> str:
    kinds: dict[str, int] = {}
    for f in failures:
        f = re.sub(r"0x[0-9a-f]+|\d+", "N", f)  # one line per kind of failure
        kinds[f] = kinds.get(f, 0) + 1
    lines = [f"{n} x {f}" for f, n in sorted(kinds.items(), key=lambda kv: -kv[1])]
    return f"{len(failures)} of {total} cases failed:\n" + "\n".join(lines[:40])


# ---------------------------------------------------------------- random input


def random_json(rng: random.Random, depth: int = 0) -> Any:
    """A random JSON-able value: scalars of every type, strings with markup, nesting."""
    roll = rng.random()
    if depth > 4 or roll < 0.45:
        return rng.choice(
            [
                None,
                True,
                False,
                0,
                -1,
                rng.randint(-(10**12), 10**12),
                rng.uniform(-1e6, 1e6),
                1e308,
                "",
                "apple",
                "[/x] [red]",
                "vlamove.pick('apple')",
                "\x00\x1b[2J",
                "é" * rng.randint(1, 50),
                "x" * rng.choice([1, 100, 5000]),
            ]
        )
    if roll < 0.75:
        return [random_json(rng, depth + 1) for _ in range(rng.randint(0, 4))]
    keys = ["steps", "code", "complete", "reason", "message", "text", "skill", "args", "cmd", "x"]
    return {rng.choice(keys): random_json(rng, depth + 1) for _ in range(rng.randint(0, 5))}


def random_bytes(rng: random.Random, n: int) -> bytes:
    return bytes(rng.getrandbits(8) for _ in range(n))


def deep(opening: str, n: int = 100_000) -> str:
    return opening * n


# ---------------------------------------------------------------- the LLM reply parser


def brain_replies(rng: random.Random, n: int) -> list[tuple[str, str]]:
    """Texts an LLM might send back where pfea expects one JSON object."""
    out: list[tuple[str, str]] = [
        ("deep steps", '{"steps": ' + deep("[")),
        ("deep object", deep('{"a": ')),
        ("deep code", '{"code": ' + deep("[")),
        ("huge number", '{"complete": ' + "1" * 5000 + "}"),
        ("huge int steps", '{"steps": [' + "9" * 5000 + "]}"),
        ("1 MB skill", json.dumps({"steps": [{"text": "a", "skill": "x" * 1_000_000}]})),
        ("1 MB text", json.dumps({"steps": [{"text": "x" * 1_000_000}], "message": "m"})),
        ("nan", '{"complete": NaN, "reason": Infinity}'),
        ("empty", ""),
        ("prose", "I think the apple is on the plate."),
        ("fenced", "```json\n" + json.dumps({"complete": True}) + "\n```"),
        ("many braces", "{" * 50_000),
    ]
    shapes: list[Callable[[], str]] = [
        lambda: random_bytes(rng, rng.randint(0, 300)).decode("utf-8", "replace"),
        lambda: json.dumps(random_json(rng)),
        lambda: json.dumps({"steps": random_json(rng), "expected_outcome": random_json(rng)}),
        lambda: json.dumps({"steps": [random_json(rng) for _ in range(3)], "message": "m"}),
        lambda: json.dumps({"code": random_json(rng), "reply": random_json(rng)}),
        lambda: json.dumps({"complete": random_json(rng), "reason": random_json(rng)}),
        lambda: "prose " + json.dumps(random_json(rng)) + " more prose",
    ]
    while len(out) < n:
        i = rng.randrange(len(shapes))
        out.append((f"random shape {i}", shapes[i]()))
    return out


class Scripted:
    """A ChatModel that answers every request with the same text."""

    def __init__(self, text: str) -> None:
        self.text = text

    def complete(self, messages: Any, **kwargs: Any) -> str:  # json_mode, schema, role
        return self.text


def _brain_target() -> Callable[[str], Any]:
    from pfea_cli.agent.openai_brain import OpenAIBrain
    from pfea_cli.config import Config, replace
    from pfea_cli.messages import ObjectView, Observation, Plan, Step

    cfg = replace(Config(), "llm", vision=False)
    obs = Observation(
        (
            ObjectView(
                "apple",
                "apple",
                "fruit",
                "red",
                (0.5, 0, 0.03),
                (0.47, -0.03, 0),
                (0.53, 0.03, 0.06),
            ),
        )  # fmt: skip
    )
    plan = Plan((Step("Pick the apple.", "pick", ("apple",)),), "the apple is held")

    def run(text: str) -> Any:
        brain = OpenAIBrain(cfg, Scripted(text))
        return (
            brain.plan("pick the apple", obs),
            brain.convert(plan.steps[0], 0, obs),
            brain.evaluate(plan, obs),
        )

    return run


def test_fuzz_the_llm_reply_parser():
    from pfea_cli.agent.brain import BrainError

    cases = brain_replies(random.Random(SEED), 150)
    failures = fuzz(cases, _brain_target(), (BrainError,))
    assert not failures, report(failures, len(cases))


def http_bodies(rng: random.Random, n: int) -> list[tuple[str, bytes]]:
    """HTTP 200 bodies of every shape where a chat completion is expected."""

    def completion(choices: Any) -> bytes:
        return json.dumps({"id": "x", "object": "chat.completion", "choices": choices}).encode()

    out: list[tuple[str, bytes]] = [
        ("message null", completion([{"index": 0, "message": None}])),
        ("no message", completion([{"index": 0}])),
        ("choices a string", completion("abc")),
        ("choices a dict", completion({"a": 1})),
        ("content a list", completion([{"message": {"content": [{"type": "text"}]}}])),
        ("content a number", completion([{"message": {"content": 12345}}])),
        ("content an object", completion([{"message": {"content": {"a": 1}}}])),
        ("choice a string", completion(["hello"])),
        ("deep body", deep("[", 100_000).encode()),
        ("not json", b"<html>hello</html>"),
        ("empty", b""),
        ("null", b"null"),
        ("a list", b"[1, 2]"),
        ("invalid utf-8", b'{"choices": [{"message": {"content": "\xff\xfe"}}]}'),
    ]
    while len(out) < n:
        roll = rng.random()
        if roll < 0.3:
            out.append(("random bytes", random_bytes(rng, rng.randint(0, 200))))
        elif roll < 0.6:
            out.append(("random json", json.dumps(random_json(rng)).encode()))
        else:
            choice = {"index": 0, "message": {"role": "assistant", "content": random_json(rng)}}
            if rng.random() < 0.5:
                choice = random_json(rng)
            out.append(("random choice", completion([choice])))
    return out


def test_fuzz_llm_http_replies(server):
    from pfea_cli.agent.llm import ChatMessage, LlmError, OpenAIChat
    from pfea_cli.config import LlmSettings

    settings = LlmSettings(base_url=server.base_url, timeout_s=5.0, max_retries=0)
    chat = OpenAIChat(settings, env={}, sleep=lambda s: None)
    cases = http_bodies(random.Random(SEED), 80)

    def ask(body: bytes) -> Any:
        server.enqueue_raw(body)
        return chat.complete([ChatMessage("user", "hi")])

    def is_text(value: Any) -> str:
        return "" if isinstance(value, str) else f"returned {type(value).__name__}, not str"

    failures = fuzz(cases, ask, (LlmError,), is_text)
    assert not failures, report(failures, len(cases))


# ---------------------------------------------------------------- the config loader


def config_files(rng: random.Random, n: int) -> list[tuple[str, bytes]]:
    from pfea_cli.config import Config

    sections = {
        name: list(vars(getattr(Config(), name)))
        for name in Config.__dataclass_fields__  # every real section and key
    }

    def toml_value() -> str:
        return rng.choice(
            [
                "0",
                "-1",
                "1e309",
                "inf",
                "-inf",
                "nan",
                "9" * rng.choice([5, 20, 5000]),
                "0.0",
                "true",
                '"x"',
                '""',
                '"[/x]"',
                "[]",
                "[1, 2, 3]",
                "[0.0, 0.0, 0.0]",
                '["a", 1]',
                "{a = 1}",
                "1979-05-27T07:32:00Z",
                str(rng.uniform(-1e4, 1e4)),
                str(rng.randint(-(2**40), 2**40)),
            ]
        )

    out: list[tuple[str, bytes]] = [
        ("deep list", ("a = " + deep("[", 50_000)).encode()),
        ("deep inline table", ("a = " + deep("{b = ", 50_000)).encode()),
        ("non-utf-8", b'[tts]\nvoice = "caf\xe9"\n'),
        ("utf-16", "[sim]\ngui = true\n".encode("utf-16")),
        ("empty", b""),
        ("nul bytes", b"[sim]\x00\ngui = true\n"),
        ("huge int", b"[daemon]\nseed = " + b"9" * 5000 + b"\n"),
    ]
    while len(out) < n:
        roll = rng.random()
        if roll < 0.2:
            out.append(("random bytes", random_bytes(rng, rng.randint(0, 200))))
        elif roll < 0.3:
            out.append(("random json", json.dumps(random_json(rng)).encode()))
        else:
            lines = []
            for section in rng.sample(sorted(sections), rng.randint(1, 3)):
                lines.append(f"[{section}]")
                for key in rng.sample(sections[section], min(3, len(sections[section]))):
                    lines.append(f"{key} = {toml_value()}")
            out.append(("random settings", "\n".join(lines).encode()))
    return out


def test_fuzz_the_config_loader(tmp_path):
    from pfea_cli import config as config_mod

    path = tmp_path / "fuzz.toml"

    def load(data: bytes) -> Any:
        path.write_bytes(data)
        return config_mod.load(path)

    def usable(cfg: Any) -> str:
        # whatever loads must be in range: no NaN / inf / zero speeds get through
        from pfea_cli import config_check

        for name in cfg.__dataclass_fields__:
            try:
                config_check.check(name, getattr(cfg, name))
            except config_mod.ConfigError as exc:
                return f"loaded a config that is out of range: {exc}"
        return ""

    cases = config_files(random.Random(SEED), 400)
    failures = fuzz(cases, load, (config_mod.ConfigError,), usable)
    assert not failures, report(failures, len(cases))


# ---------------------------------------------------------------- the WAV reader


def wav(channels: int, rate: int, width: int, data: bytes, fmt: int = 1, lie: int = 0) -> bytes:
    """A RIFF/WAVE file with these header fields; `lie` is added to the data chunk's size."""
    block = max(0, channels * width) & 0xFFFF
    fmt_chunk = struct.pack(
        "<HHIIHH", fmt, channels & 0xFFFF, rate & 0xFFFFFFFF, (rate * block) & 0xFFFFFFFF, block,
        (8 * width) & 0xFFFF,
    )  # fmt: skip
    size = max(0, len(data) + lie) & 0xFFFFFFFF
    body = b"WAVE" + b"fmt " + struct.pack("<I", 16) + fmt_chunk
    body += b"data" + struct.pack("<I", size) + data
    return b"RIFF" + struct.pack("<I", len(body) & 0xFFFFFFFF) + body


def wav_files(rng: random.Random, n: int) -> list[tuple[str, bytes]]:
    tone = (np.sin(np.arange(1600) / 5) * 20000).astype("<i2").tobytes()
    good = wav(1, 16000, 2, tone)
    out: list[tuple[str, bytes]] = [
        ("0-byte file", b""),
        ("cut at an odd byte", wav(1, 16000, 2, tone[:-1])),
        ("cut mid stereo frame", wav(2, 16000, 2, tone[:-2])),
        ("rate 0", wav(1, 0, 2, tone)),
        ("rate 1", wav(1, 1, 2, tone)),
        ("channels 0", wav(0, 16000, 2, tone)),
        ("24-bit", wav(1, 16000, 3, tone[: 3 * 500])),
        ("float32", wav(1, 16000, 4, np.zeros(100, "<f4").tobytes(), fmt=3)),
        ("header only", good[:44]),
        ("truncated header", good[:30]),
        ("data size lies", wav(1, 16000, 2, tone, lie=10**6)),
        ("8 channels", wav(8, 16000, 2, tone)),
        ("65535 channels", wav(65535, 16000, 2, tone)),
        ("rate 2**32-1", wav(1, 2**32 - 1, 2, tone)),
        ("no data", wav(1, 16000, 2, b"")),
    ]
    while len(out) < n:
        roll = rng.random()
        if roll < 0.2:
            out.append(("random bytes", random_bytes(rng, rng.randint(0, 400))))
        elif roll < 0.4:
            cut = rng.randint(0, len(good))
            out.append(("truncated", good[:cut]))
        elif roll < 0.55:
            data = bytearray(good)
            for _ in range(rng.randint(1, 8)):
                data[rng.randrange(44)] = rng.getrandbits(8)
            out.append(("corrupted header", bytes(data)))
        else:
            channels = rng.choice([0, 1, 2, 3, 6, 255])
            width = rng.choice([0, 1, 2, 3, 4, 5, 8])
            rate = rng.choice([0, 1, 8000, 16000, 22050, 44100, 48000, 192000, 10**9])
            fmt = rng.choice([1, 1, 1, 3, 0xFFFE, 0, 7])
            data = random_bytes(rng, rng.randint(0, 600))
            out.append(("random header", wav(channels, rate, width, data, fmt=fmt)))
    return out


def test_fuzz_the_wav_reader(tmp_path):
    from pfea_cli.audio.capture import AudioError, WavSource

    path = tmp_path / "fuzz.wav"

    def read(data: bytes) -> Any:
        path.write_bytes(data)
        return WavSource(path, rate=16000)  # read_wav, then resample to the ASR's rate

    def usable(source: Any) -> str:
        x = source.samples
        if x.ndim != 1 or x.dtype != np.float32:
            return f"samples are {x.dtype} with shape {x.shape}"
        if not np.isfinite(x).all():
            return "samples are not finite"
        return ""

    def clear(message: str) -> str:
        return "the message has an empty '()'" if "()" in message else ""

    cases = wav_files(random.Random(SEED), 250)
    failures = fuzz(cases, read, (AudioError,), usable)
    # a refusal must also say something: "... (): convert it" explains nothing
    for kind, data in cases:
        try:
            read(data)
        except AudioError as exc:
            if clear(str(exc)):
                failures.append(f"{kind}: {clear(str(exc))}")
        except Exception:  # noqa: BLE001 - counted above
            pass
    assert not failures, report(failures, len(cases))


# ---------------------------------------------------------------- the control socket


def control_requests(rng: random.Random, n: int) -> list[tuple[str, bytes]]:
    """One request line each, of every shape: garbage, JSON of the wrong shape, real commands
    with arguments of the wrong type, huge and deeply nested values."""
    out: list[tuple[str, bytes]] = [
        ("deep json", deep("[", 60_000).encode() + b"\n"),
        ("deep text", b'{"cmd": "send", "text": ' + deep("[", 60_000).encode() + b"\n"),
        ("over the line limit", b'{"cmd": "send", "text": "' + b"x" * 100_000 + b'"}\n'),
        ("invalid utf-8", b'{"cmd": "status", "x": "\xff\xfe"}\n'),
        ("nan", b'{"cmd": "status", "x": NaN}\n'),
        ("huge int", b'{"cmd": "send", "text": ' + b"9" * 5000 + b"}\n"),
        ("no newline", b'{"cmd": "status"}'),
        ("empty line", b"\n"),
        ("null", b"null\n"),
        ("cmd a list", b'{"cmd": ["status"]}\n'),
        ("send without text", b'{"cmd": "send"}\n'),
        ("send a number", b'{"cmd": "send", "text": 5}\n'),
        ("send markup", b'{"cmd": "send", "text": "[/x] dance [red]"}\n'),
    ]
    while len(out) < n:
        roll = rng.random()
        if roll < 0.25:
            out.append(("random bytes", random_bytes(rng, rng.randint(1, 200)) + b"\n"))
        elif roll < 0.45:
            out.append(("random json", json.dumps(random_json(rng)).encode() + b"\n"))
        else:
            msg = {"cmd": rng.choice(["status", "send", "send", "stop", "Status", "shutdown!"])}
            if msg["cmd"] == "send" or rng.random() < 0.3:
                msg["text"] = random_json(rng)
            if rng.random() < 0.3:
                msg[rng.choice(["x", "cmd2", ""])] = random_json(rng)
            out.append((f"random {msg['cmd']}", json.dumps(msg).encode() + b"\n"))
    return out


def exchange(path: Path, line: bytes, timeout_s: float = 5.0) -> bytes:
    """Send `line` on a fresh connection; everything the daemon answers."""
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
        s.settimeout(timeout_s)
        s.connect(str(path))
        try:
            s.sendall(line)
            s.shutdown(socket.SHUT_WR)
        except (BrokenPipeError, ConnectionResetError):
            pass  # it stopped reading after its line limit; the reply may still come
        chunks = []
        while True:
            try:
                chunk = s.recv(65536)
            except ConnectionResetError:
                break
            if not chunk:
                break
            chunks.append(chunk)
    return b"".join(chunks)


class Silent:
    """A speaker and a transcriber that do nothing (the fuzz talks over the socket)."""

    name = "silent"

    def synthesize(self, text: str) -> Any:
        from pfea_cli.messages import AudioChunk

        return AudioChunk(np.zeros(160, np.float32), 16000)

    def transcribe(self, utterance: Any, hints: Any = None) -> Any:
        from pfea_cli.messages import Transcript

        return Transcript("", "silent")


class Quiet:
    """Room noise in real time until closed."""

    rate = 16000

    def __init__(self) -> None:
        self._closed = threading.Event()

    def chunks(self) -> Iterator[Any]:
        from pfea_cli.messages import AudioChunk

        rng = np.random.default_rng(SEED)
        t = 0
        while not self._closed.wait(0.032):
            yield AudioChunk((rng.standard_normal(512) * 1e-3).astype(np.float32), 16000, t / 16e3)
            t += 512

    def close(self) -> None:
        self._closed.set()


@contextmanager
def running_daemon(tmp_path: Path) -> Iterator[tuple[Any, Path, Any]]:
    from pfea_cli.audio.playback import WavSink
    from pfea_cli.config import Config
    from pfea_cli.daemon.loop import Daemon
    from tests.support.voice import ScriptedHandler

    sock = tmp_path / "fuzz.sock"
    handler = ScriptedHandler(("Done.",))
    daemon = Daemon(
        Config(), Quiet(), Silent(), Silent(), WavSink(tmp_path / "said.wav"), handler,
        socket_path=sock,
    )  # fmt: skip
    runner = threading.Thread(target=daemon.run, daemon=True)
    runner.start()
    try:
        yield daemon, sock, handler
    finally:
        daemon.shutdown()
        runner.join(20.0)


def test_fuzz_the_control_socket_keeps_the_daemon_serving(tmp_path):
    from pfea_cli.daemon import control

    cases = control_requests(random.Random(SEED), 200)
    with running_daemon(tmp_path) as (daemon, sock, handler):

        def ask(line: bytes) -> Any:
            raw = exchange(sock, line)
            lines = raw.splitlines()
            if len(lines) != 1:
                return f"{len(lines)} reply lines"
            try:
                reply = json.loads(lines[0], parse_constant=lambda c: 1 / 0)
            except (ValueError, ZeroDivisionError):
                return f"the reply is not strict JSON: {lines[0][:80]!r}"
            if not isinstance(reply, dict) or not isinstance(reply.get("ok"), bool):
                return f"reply is not {{'ok': ...}}: {lines[0][:80]!r}"
            if not reply["ok"]:
                error = reply.get("error")
                return one_line(error) if isinstance(error, str) else "error is not text"
            return ""

        failures = fuzz(cases, ask, (), lambda problem: problem)
        daemon.wait_idle(10.0)
        # still serving: it answers, and a typed command still runs
        status = control.request(sock, {"cmd": "status"})["status"]
        before = len(handler.commands)
        assert control.request(sock, {"cmd": "send", "text": "pick up the apple"})["accepted"]
        deadline = time.monotonic() + 10.0
        while len(handler.commands) == before and time.monotonic() < deadline:
            time.sleep(0.05)
        assert handler.commands[-1] == "pick up the apple", "a typed command no longer runs"
        assert status["state"] != "stopped"
    assert not failures, report(failures, len(cases))


def garbage_daemon_replies(rng: random.Random, n: int) -> list[tuple[str, bytes]]:
    out: list[tuple[str, bytes]] = [
        ("a list", b"[1, 2]\n"),
        ("a string", b'"ok"\n'),
        ("null", b"null\n"),
        ("deep", deep("[", 60_000).encode() + b"\n"),
        ("invalid utf-8", b'{"ok": true, "x": "\xff"}\n'),
        ("huge int", b'{"ok": ' + b"9" * 5000 + b"}\n"),
        ("error a list", b'{"ok": false, "error": ["a", "b"]}\n'),
        ("error with newlines", b'{"ok": false, "error": "a\\nb\\nc"}\n'),
        ("nothing", b""),
    ]
    while len(out) < n:
        if rng.random() < 0.5:
            out.append(("random bytes", random_bytes(rng, rng.randint(1, 100)) + b"\n"))
        else:
            out.append(("random json", json.dumps(random_json(rng)).encode() + b"\n"))
    return out


def test_fuzz_the_control_client_against_a_garbage_daemon(tmp_path):
    from pfea_cli.daemon.control import ControlError, request

    sock = tmp_path / "garbage.sock"
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    server.bind(str(sock))
    server.listen(4)
    replies: list[bytes] = []

    def serve() -> None:
        while True:
            try:
                conn, _ = server.accept()
            except OSError:
                return
            with conn:
                conn.settimeout(5.0)
                try:
                    conn.recv(65536)
                    conn.sendall(replies.pop(0))
                except OSError:
                    pass

    threading.Thread(target=serve, daemon=True).start()

    def ask(reply: bytes) -> Any:
        replies.append(reply)
        return request(sock, {"cmd": "status"}, timeout_s=5.0)

    def is_dict(value: Any) -> str:
        return "" if isinstance(value, dict) else f"returned {type(value).__name__}"

    cases = garbage_daemon_replies(random.Random(SEED), 60)
    try:
        failures = fuzz(cases, ask, (ControlError,), is_dict)
    finally:
        server.close()
    assert not failures, report(failures, len(cases))


# ---------------------------------------------------------------- generated code (this area)


def programs(rng: random.Random, n: int) -> list[tuple[str, str]]:
    """Converter code: real skills with arguments of every literal kind, and garbage."""
    from pfea_cli.skills.sandbox import PARAMETERS

    literals = [
        "5", "True", "None", "1e309", "-1e309", "0x" + "f" * 3900, "9" * 4000, "1j", "b'x'",
        "'apple'", "'red plate'", "''", "'   '", "'left'", "'up'", "'[/x] [red]'", "-0.5",
        "'\\x1b[2J'", "'__class__'", "'" + "x" * 300 + "'", "[1]", "{}", "(1,)", "...",
    ]  # fmt: skip
    good = ["'apple'", "'red plate'", "'left'", "'letter A block'"]
    skills = sorted(PARAMETERS)
    out: list[tuple[str, str]] = [
        ("deep parens", "vlamove.pick(" + deep("(", 3000) + ")"),
        ("deep list", "say(" + deep("[", 3000) + ")"),
        ("many calls", "vlamove.home()\n" * 5000),
    ]
    while len(out) < n:
        if rng.random() < 0.15:
            out.append(("random text", random_bytes(rng, 80).decode("utf-8", "replace")))
            continue
        lines = []
        for _ in range(rng.randint(1, 3)):
            skill = rng.choice(skills)
            arity = len(PARAMETERS[skill]) if rng.random() < 0.8 else rng.randint(0, 4)
            args = [rng.choice(literals if rng.random() < 0.4 else good) for _ in range(arity)]
            owner = "" if skill == "say" else "vlamove."
            lines.append(f"{owner}{skill}({', '.join(args)})")
        out.append(("random calls", "\n".join(lines)))
    return out


def test_fuzz_the_sandbox_and_the_skill_results_json():
    from pfea_cli.agent.loop import Attempt, RunResult
    from pfea_cli.cli.common import strict_json
    from pfea_cli.messages import Plan
    from pfea_cli.skills.api import PARAMETER_KINDS
    from pfea_cli.skills.sandbox import PARAMETERS, SandboxError, run_program
    from tests.unit.test_sandbox import RecordingSkills

    class Checking(RecordingSkills):
        def _record(self, name: str, *args: object):
            for param, value in zip(PARAMETERS[name], args):
                kind = PARAMETER_KINDS[param]
                if not isinstance(value, str) or (kind == "phrase" and not value.strip()):
                    raise AssertionError(f"{name} got {param}={value!r} past the sandbox")
            return super()._record(name, *args)

    def execute(source: str) -> Any:
        results = run_program(source, Checking())
        run = RunResult("x", [Attempt(Plan((), "x"), results=results)])
        json.loads(strict_json(run.to_json()), parse_constant=lambda c: 1 / 0)
        return results

    cases = programs(random.Random(SEED), 400)
    failures = fuzz(cases, execute, (SandboxError,))
    assert not failures, report(failures, len(cases))


def test_the_fuzz_inputs_are_deterministic():
    a = [kind + repr(case)[:50] for kind, case in brain_replies(random.Random(SEED), 40)]
    b = [kind + repr(case)[:50] for kind, case in brain_replies(random.Random(SEED), 40)]
    assert a == b
    assert math.isfinite(CASE_S)
