"""A loopback JAKA controller of our own: the TCP JSON protocol over a simple kinematic arm.

It answers the commands pfea's driver uses over a kinematic arm (`EmulatedArm`), streams state
on the state port, and can inject the faults real arms produce: replies split across writes,
stale replies merged into one write, an error reply, a protective stop in the middle of a move,
a delayed reply, a dropped connection. It listens on loopback only, until `shutdown()`.
"""

from __future__ import annotations

import ipaddress
import logging
import socket
import threading
import time
from collections import deque
from dataclasses import dataclass
from typing import Any

from pfea_cli.emulator.jaka_emulated_arm import (
    MOVE_COMMANDS,
    EmulatedArm,
    fail,
)
from pfea_cli.robots.jaka_protocol import JakaProtocolError, JsonStream, encode

log = logging.getLogger(__name__)

LOOPBACK = "127.0.0.1"
MAX_CLIENTS = 8
FAULT_KINDS = ("error", "drop", "delay", "protective_stop")


@dataclass
class Fault:
    """One injected fault, used up after `times` matching commands."""

    kind: str
    """'error' (errorCode reply), 'drop' (close the socket instead of replying), 'delay' (reply
    after `seconds`), 'protective_stop' (the next move halts `seconds` after it starts)."""
    command: str = ""
    """cmdName it applies to; empty: any (protective_stop: any move)."""
    seconds: float = 0.0
    message: str = "injected fault"
    times: int = 1

    def __post_init__(self) -> None:
        if self.kind not in FAULT_KINDS:
            raise ValueError(f"unknown fault kind {self.kind!r}; known: {', '.join(FAULT_KINDS)}")


def _loopback(host: str) -> str:
    host = LOOPBACK if host == "localhost" else host
    try:
        ok = ipaddress.ip_address(host).version == 4 and ipaddress.ip_address(host).is_loopback
    except ValueError:
        ok = False
    if not ok:
        raise ValueError(
            f"the JAKA emulator only listens on loopback; got host {host!r}, use 127.0.0.1"
        )
    return host


class JakaEmulator:
    """Command server (+ state stream) on loopback; ports 0 pick free ones (see `.command_port`)."""

    def __init__(
        self,
        host: str = LOOPBACK,
        command_port: int = 10001,
        state_port: int = 10000,
        *,
        split_replies: int = 0,
        merge_replies: bool = False,
        speed_scale: float = 1.0,
        reach_mm: float = 1000.0,
        state_period_s: float = 0.1,
        arm: EmulatedArm | None = None,
    ) -> None:
        """`arm`: what the commands drive; default a kinematic EmulatedArm (see
        jaka_sim_backend.SimBackedArm for the PyBullet-backed one)."""
        self.host = _loopback(host)
        self.split_replies = split_replies
        """Send each reply in chunks of this many bytes (0: whole)."""
        self.merge_replies = merge_replies
        """Send the previous reply again in the same write, before each reply."""
        self.state_period_s = state_period_s
        self.arm = arm if arm is not None else EmulatedArm(reach_mm, speed_scale)
        self.requests: deque[dict[str, Any]] = deque(maxlen=2000)
        """Every request received, oldest first (for tests)."""
        self._faults: list[Fault] = []
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._clients: set[socket.socket] = set()
        self._clients_lock = threading.Lock()
        self._cmd_sock = self._listen(command_port)
        try:
            self._state_sock = self._listen(state_port) if state_port >= 0 else None
        except OSError:
            self._cmd_sock.close()
            raise
        self.command_port = self._cmd_sock.getsockname()[1]
        self.state_port = self._state_sock.getsockname()[1] if self._state_sock else -1

    def _listen(self, port: int) -> socket.socket:
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind((self.host, port))
        except OSError as exc:
            sock.close()
            raise OSError(
                f"cannot listen on {self.host}:{port} ({exc.strerror}); pick another --port"
            ) from None
        sock.listen(MAX_CLIENTS)
        sock.settimeout(0.2)
        return sock

    # --- lifecycle ---

    def start(self) -> JakaEmulator:
        self._spawn(self._accept_loop, self._cmd_sock, self._serve_commands)
        if self._state_sock is not None:
            self._spawn(self._accept_loop, self._state_sock, self._serve_state)
        log.info("JAKA emulator on %s:%d (state %d)", self.host, self.command_port, self.state_port)
        return self

    def shutdown(self) -> None:
        self._stop.set()
        for sock in (self._cmd_sock, self._state_sock):
            if sock is not None:
                sock.close()
        with self._clients_lock:
            for c in list(self._clients):
                _close(c)
        for t in self._threads:
            if t is not threading.current_thread():
                t.join(timeout=2.0)

    def wait(self, duration_s: float = 0.0) -> None:
        """Block until shutdown, or for `duration_s` seconds when > 0."""
        self._stop.wait(duration_s if duration_s > 0 else None)

    def __enter__(self) -> JakaEmulator:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.shutdown()

    # --- faults ---

    def inject(self, fault: Fault) -> None:
        with self.arm.lock:
            self._faults.append(fault)

    def _take_fault(self, name: str) -> Fault | None:
        with self.arm.lock:
            for f in self._faults:
                if f.kind == "protective_stop" and name not in MOVE_COMMANDS:
                    continue
                if f.command not in ("", name):
                    continue
                f.times -= 1
                if f.times <= 0:
                    self._faults.remove(f)
                return f
        return None

    # --- serving ---

    def _spawn(self, fn: Any, *args: Any) -> None:
        t = threading.Thread(target=fn, args=args, daemon=True, name="jaka-emulator")
        self._threads = [x for x in self._threads if x.is_alive()]
        self._threads.append(t)
        t.start()

    def _accept_loop(self, listener: socket.socket, serve: Any) -> None:
        while not self._stop.is_set():
            try:
                conn, _ = listener.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            with self._clients_lock:
                if len(self._clients) >= MAX_CLIENTS:
                    _close(conn)
                    continue
                self._clients.add(conn)
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            self._spawn(serve, conn)

    def _serve_commands(self, conn: socket.socket) -> None:
        stream = JsonStream()
        previous = b""
        conn.settimeout(0.2)
        try:
            while not self._stop.is_set():
                try:
                    data = conn.recv(65536)
                except TimeoutError:
                    continue
                if not data:
                    return
                for req in stream.feed(data):
                    self.requests.append(req)
                    reply = self._reply(req)
                    if reply is None:
                        return  # dropped connection
                    self._send(conn, previous + reply if self.merge_replies else reply)
                    previous = reply
                    if req.get("cmdName") == "quit":
                        return
        except (OSError, JakaProtocolError) as exc:
            log.debug("emulator client closed: %s", exc)
        finally:
            self._forget(conn)

    def _reply(self, req: dict[str, Any]) -> bytes | None:
        name = str(req.get("cmdName", ""))
        fault = self._take_fault(name)
        halt_after = None
        if fault is not None:
            log.info("emulator: injecting %s on %s", fault.kind, name)
            if fault.kind == "drop":
                return None
            if fault.kind == "error":
                return encode(fail(name, fault.message))
            if fault.kind == "delay":
                self._stop.wait(fault.seconds)
            if fault.kind == "protective_stop":
                halt_after = fault.seconds
        return encode(self.arm.handle(req, halt_after))

    def _send(self, conn: socket.socket, payload: bytes) -> None:
        if self.split_replies <= 0:
            conn.sendall(payload)
            return
        for i in range(0, len(payload), self.split_replies):
            conn.sendall(payload[i : i + self.split_replies])
            time.sleep(0.001)

    def _serve_state(self, conn: socket.socket) -> None:
        try:
            while not self._stop.wait(self.state_period_s):
                with self.arm.lock:
                    state = self.arm.state()
                body = encode(state)
                conn.sendall(encode({"len": len(body), **state}))
        except OSError:
            pass
        finally:
            self._forget(conn)

    def _forget(self, conn: socket.socket) -> None:
        with self._clients_lock:
            self._clients.discard(conn)
        _close(conn)


def _close(sock: socket.socket) -> None:
    try:
        sock.shutdown(socket.SHUT_RDWR)
    except OSError:
        pass
    sock.close()
