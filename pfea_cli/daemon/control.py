"""The daemon's control socket: a Unix stream socket speaking JSON lines.

Each connection sends one request line (`{"cmd": "status"}`, `{"cmd": "send", "text": "..."}`,
`{"cmd": "stop"}`, `{"cmd": "shutdown"}`) and reads one reply line (`{"ok": true, ...}` or
`{"ok": false, "error": "..."}`).
"""

from __future__ import annotations

import json
import logging
import os
import socket
import socketserver
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from pfea_cli.config import DaemonSettings

log = logging.getLogger(__name__)

COMMANDS = ("status", "send", "stop", "shutdown")
MAX_LINE = 64 * 1024


class ControlError(RuntimeError):
    """No daemon answers, or it answered with an error; the message says what to do."""


def socket_path(settings: DaemonSettings) -> Path:
    if settings.socket_path:
        return Path(settings.socket_path).expanduser()
    runtime = os.environ.get("XDG_RUNTIME_DIR")
    if runtime and Path(runtime).is_dir():
        return Path(runtime) / "pfea.sock"
    return Path(f"/tmp/pfea-{os.getuid()}.sock")


def request(path: str | Path, message: dict[str, Any], timeout_s: float = 5.0) -> dict[str, Any]:
    """Send one request to the daemon at `path` and return its reply."""
    p = Path(path)
    try:
        with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
            s.settimeout(timeout_s)
            s.connect(str(p))
            s.sendall(json.dumps(message).encode() + b"\n")
            with s.makefile("rb") as f:
                line = f.readline(MAX_LINE)
    except (FileNotFoundError, ConnectionRefusedError):
        raise ControlError(f"no pfea daemon at {p}; start one with `pfea listen`") from None
    except TimeoutError:
        raise ControlError(f"the pfea daemon at {p} did not answer within {timeout_s} s") from None
    except OSError as exc:
        raise ControlError(f"cannot talk to the pfea daemon at {p}: {exc}") from None
    if not line:
        raise ControlError(f"the pfea daemon at {p} closed the connection without answering")
    try:
        reply = json.loads(line)
    except json.JSONDecodeError:
        raise ControlError(f"the pfea daemon at {p} sent garbage: {line[:80]!r}") from None
    if not reply.get("ok", False):
        raise ControlError(str(reply.get("error", "the daemon refused the request")))
    return reply


class _Handler(socketserver.StreamRequestHandler):
    server: _Server

    def handle(self) -> None:
        line = self.rfile.readline(MAX_LINE)
        if not line:
            return
        try:
            msg = json.loads(line)
            if not isinstance(msg, dict) or msg.get("cmd") not in COMMANDS:
                raise ValueError(f"unknown request; send one of {', '.join(COMMANDS)}")
            reply = {"ok": True, **self.server.dispatch(msg)}
        except (ValueError, json.JSONDecodeError) as exc:
            reply = {"ok": False, "error": str(exc)}
        except Exception as exc:  # one bad request must not take the daemon down
            log.exception("control request %r failed", line[:200])
            reply = {"ok": False, "error": f"{type(exc).__name__}: {exc}"}
        self.wfile.write(json.dumps(reply, default=str).encode() + b"\n")


class _Server(socketserver.ThreadingMixIn, socketserver.UnixStreamServer):
    daemon_threads = True
    dispatch: Callable[[dict[str, Any]], dict[str, Any]]


class ControlServer:
    """Serves `dispatch(request) -> reply fields` on a Unix socket from a background thread."""

    def __init__(self, path: str | Path, dispatch: Callable[[dict[str, Any]], dict[str, Any]]):
        self.path = Path(path)
        if self.path.exists():
            try:
                request(self.path, {"cmd": "status"}, timeout_s=1.0)
            except ControlError:
                log.info("removing stale control socket %s", self.path)
                self.path.unlink()
            else:
                raise ControlError(
                    f"a pfea daemon is already running at {self.path}; "
                    f"stop it with `pfea shutdown` or set [daemon] socket_path"
                )
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._server = _Server(str(self.path), _Handler)
        os.chmod(self.path, 0o600)  # the socket can move the arm: owner only
        self._server.dispatch = dispatch
        self._thread = threading.Thread(
            target=self._server.serve_forever, args=(0.1,), name="pfea-control", daemon=True
        )
        self._thread.start()
        log.info("control socket at %s", self.path)

    def close(self) -> None:
        self._server.shutdown()
        self._server.server_close()
        try:
            self.path.unlink()
        except FileNotFoundError:
            pass
