"""The daemon's control socket: a Unix stream socket speaking JSON lines.

Each connection sends one request line (`{"cmd": "status"}`, `{"cmd": "send", "text": "..."}`,
`{"cmd": "stop"}`, `{"cmd": "shutdown"}`) and reads one reply line (`{"ok": true, ...}` or
`{"ok": false, "error": "..."}`).

The socket can move the arm, so it is the user's alone: by default it lives in a private
directory (0700, owned by the user, checked) found from the user id alone, so every shell of the
user finds the same one whatever its environment; it is bound under a umask that never lets it
be group- or world-accessible; and only a stale socket of ours is ever removed. The server reads
with a timeout, serves a bounded number of connections at once, and says its size limit.
"""

from __future__ import annotations

import json
import logging
import os
import socket
import socketserver
import stat
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from pfea_cli.config import DaemonSettings

log = logging.getLogger(__name__)

COMMANDS = ("status", "send", "stop", "shutdown", "snapshot")
MAX_LINE = 64 * 1024
"""Bytes of one request line; longer requests are refused with this limit named."""
MAX_REPLY = 1024 * 1024
READ_TIMEOUT_S = 5.0
"""The server waits this long for a connection's request line."""
MAX_CONNECTIONS = 16
"""Connections served at once; more are refused at once."""


class ControlError(RuntimeError):
    """No daemon answers, or it answered with an error; the message says what to do."""


def socket_path(settings: DaemonSettings) -> Path:
    """`[daemon] socket_path`, else pfea.sock in the user's private directory."""
    if settings.socket_path:
        return Path(settings.socket_path).expanduser()
    return private_dir() / "pfea.sock"


def private_dir() -> Path:
    """/run/user/$UID/pfea when the system gives the user a runtime directory, else
    /tmp/pfea-$UID: derived from the user id only, never from the environment, so every shell
    of the user finds the same one. Created 0700; refused unless it is a real directory owned
    by the user and closed to everyone else."""
    uid = os.getuid()
    run = Path(f"/run/user/{uid}")
    try:
        use_run = run.is_dir() and run.stat().st_uid == uid
    except OSError:
        use_run = False
    d = run / "pfea" if use_run else Path(f"/tmp/pfea-{uid}")
    try:
        d.mkdir(mode=0o700)
    except FileExistsError:
        pass
    except OSError as exc:
        raise ControlError(f"cannot create {d}: {exc}; set [daemon] socket_path") from None
    check_private(d)
    return d


def check_private(d: Path) -> None:
    st = os.lstat(d)
    why = ""
    if not stat.S_ISDIR(st.st_mode):
        why = "is not a directory"
    elif st.st_uid != os.getuid():
        why = f"belongs to user {st.st_uid}, not you"
    elif st.st_mode & 0o077:
        why = f"is open to others (mode {stat.S_IMODE(st.st_mode):o})"
    if why:
        raise ControlError(
            f"{d} {why}, so the control socket would not be private; "
            f"remove it or set [daemon] socket_path"
        )


def request(path: str | Path, message: dict[str, Any], timeout_s: float = 5.0) -> dict[str, Any]:
    """Send one request to the daemon at `path` and return its reply."""
    p = Path(path)
    data = json.dumps(message).encode() + b"\n"
    if len(data) > MAX_LINE:
        raise ControlError(
            f"the request is {len(data):,} bytes; the daemon takes at most {MAX_LINE:,} "
            f"(send a shorter command)"
        )
    try:
        with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
            s.settimeout(timeout_s)
            s.connect(str(p))
            s.sendall(data)
            with s.makefile("rb") as f:
                line = f.readline(MAX_REPLY)
    except (FileNotFoundError, ConnectionRefusedError):
        raise ControlError(f"no pfea daemon at {p}; start one with `pfea listen`") from None
    except TimeoutError:
        raise ControlError(f"the pfea daemon at {p} did not answer within {timeout_s} s") from None
    except OSError as exc:
        raise ControlError(f"cannot talk to the pfea daemon at {p}: {exc}") from None
    if not line:
        raise ControlError(f"the pfea daemon at {p} closed the connection without answering")
    try:
        reply = json.loads(line.decode("utf-8"))
    except (ValueError, RecursionError):  # not UTF-8, not JSON, too deep, a huge int
        reply = None
    if not isinstance(reply, dict):
        raise ControlError(
            f"the pfea daemon at {p} sent garbage: {line[:80]!r}; is it this version of pfea?"
        )
    if not reply.get("ok", False):
        error = " ".join(str(reply.get("error", "the daemon refused the request")).split())
        raise ControlError(error[:300])
    return reply


class _Handler(socketserver.StreamRequestHandler):
    server: _Server
    timeout = READ_TIMEOUT_S  # socketserver sets it on the connection: idle clients time out

    def handle(self) -> None:
        try:
            line = self.rfile.readline(MAX_LINE + 1)
        except (TimeoutError, OSError):
            return  # an idle or vanished client: nothing to answer
        if not line:
            return
        if len(line) > MAX_LINE or not line.endswith(b"\n"):
            self._reply({"ok": False, "error": f"request over {MAX_LINE:,} bytes; send less"})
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
        self._reply(reply)

    def _reply(self, reply: dict[str, Any]) -> None:
        try:
            self.wfile.write(json.dumps(reply, default=str).encode() + b"\n")
        except OSError:
            pass  # the client went away


class _Server(socketserver.ThreadingMixIn, socketserver.UnixStreamServer):
    daemon_threads = True
    dispatch: Callable[[dict[str, Any]], dict[str, Any]]
    slots = threading.BoundedSemaphore(MAX_CONNECTIONS)

    def process_request(self, request: Any, client_address: Any) -> None:
        if not self.slots.acquire(blocking=False):
            try:
                request.sendall(b'{"ok": false, "error": "too many connections; try again"}\n')
            except OSError:
                pass
            self.shutdown_request(request)
            return
        super().process_request(request, client_address)

    def process_request_thread(self, request: Any, client_address: Any) -> None:
        try:
            super().process_request_thread(request, client_address)
        finally:
            self.slots.release()


class ControlServer:
    """Serves `dispatch(request) -> reply fields` on a Unix socket from a background thread."""

    def __init__(self, path: str | Path, dispatch: Callable[[dict[str, Any]], dict[str, Any]]):
        self.path = Path(path)
        self._clear_stale()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        old = os.umask(0o177)  # never, not even for a moment, open to group or world
        try:
            self._server = _Server(str(self.path), _Handler, bind_and_activate=False)
            self._server.slots = threading.BoundedSemaphore(MAX_CONNECTIONS)
            try:
                self._server.server_bind()
                self._server.server_activate()
            except OSError as exc:
                self._server.server_close()
                raise ControlError(
                    f"cannot serve the control socket at {self.path}: {exc}; "
                    f"set [daemon] socket_path"
                ) from None
        finally:
            os.umask(old)
        self._server.dispatch = dispatch
        self._thread = threading.Thread(
            target=self._server.serve_forever, args=(0.1,), name="pfea-control", daemon=True
        )
        self._thread.start()
        log.info("control socket at %s", self.path)

    def _clear_stale(self) -> None:
        """Remove a socket of ours that no daemon answers on; refuse anything else."""
        try:
            st = os.lstat(self.path)
        except FileNotFoundError:
            return
        if not stat.S_ISSOCK(st.st_mode):
            raise ControlError(
                f"{self.path} exists and is not a socket; move it away or set [daemon] socket_path"
            )
        if st.st_uid != os.getuid():
            raise ControlError(
                f"{self.path} belongs to user {st.st_uid}; set [daemon] socket_path to a "
                f"path of your own"
            )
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

    def close(self) -> None:
        self._server.shutdown()
        self._server.server_close()
        try:
            self.path.unlink()
        except FileNotFoundError:
            pass
