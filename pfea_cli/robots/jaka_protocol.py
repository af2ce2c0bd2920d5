"""JAKA's TCP/IP JSON protocol: framing, request/reply, errors, and the one place units convert.

Wire format (JAKA controllers, port 10001): the client writes JSON objects such as
``{"cmdName": "moveL", "relFlag": 0, "cartPosition": [x, y, z, rx, ry, rz], "speed": v,
"accel": a}``; the controller answers each with an object carrying ``errorCode`` (a *string*,
``"0"`` is success), ``errorMsg`` and usually ``cmdName``. Objects are not delimited: TCP may
split one reply across reads or deliver several in one read, so replies are framed by a
streaming scanner (`JsonStream`), never one ``recv`` per reply. Port 10000 streams the same
state fields as ``get_data`` a few times a second.

Units on the wire: millimetres, degrees, mm/s, mm/s^2, deg/s, deg/s^2. pfea uses metres,
radians, m/s. Every conversion goes through the functions in the "Units" section below.

Tool orientation: JAKA reports and accepts ``[rx, ry, rz]`` as fixed-axis X-Y-Z angles in
degrees, i.e. ``R = Rz(rz) @ Ry(ry) @ Rx(rx)`` (the same as ROS RPY). A gripper pointing
straight down is ``rx = 180, ry = 0``; then the tool's x axis lies at world angle ``rz``
(counter-clockwise seen from above), so ``Pose.yaw`` maps to ``rz = yaw + offset``.
"""

from __future__ import annotations

import json
import logging
import math
import socket
import threading
import time
from collections import deque
from typing import Any

from pfea_cli.robots.arm import ArmError, Pose

log = logging.getLogger(__name__)

MAX_MESSAGE_BYTES = 1 << 20
"""A single JSON object larger than this is treated as garbage (real get_data is ~5 KB)."""


# --- errors -------------------------------------------------------------------------------


class JakaError(ArmError):
    """Anything that went wrong talking to a JAKA controller."""


class JakaConnectionError(JakaError):
    """The TCP connection could not be opened or was lost."""


class JakaTimeoutError(JakaError):
    """No reply within the configured timeout."""


class JakaProtocolError(JakaError):
    """The controller sent something that is not a JSON object."""


class JakaCommandError(JakaError):
    """The controller answered with a non-zero errorCode."""

    def __init__(self, command: str, code: str, message: str) -> None:
        super().__init__(f"{command} refused by the controller (errorCode {code}: {message})")
        self.command = command
        self.code = code
        self.message = message


# --- units: the one place mm/deg meet m/rad -----------------------------------------------

MM_PER_M = 1000.0
DOWN_RX_DEG = 180.0
DOWN_RY_DEG = 0.0


def m_to_mm(value_m: float) -> float:
    return value_m * MM_PER_M


def mm_to_m(value_mm: float) -> float:
    return value_mm / MM_PER_M


def rad_to_deg(value: float) -> float:
    return math.degrees(value)


def deg_to_rad(value: float) -> float:
    return math.radians(value)


def _wrap_deg(angle: float) -> float:
    """Into (-180, 180]: straight down stays rx = 180, as JAKA's pendant shows it."""
    return -((-angle + 180.0) % 360.0 - 180.0)


def pose_to_cart(
    pose: Pose, yaw_offset_deg: float = 0.0, tilt_deg: tuple[float, float] = (0.0, 0.0)
) -> list[float]:
    """pfea Pose (m, rad, tool down) -> JAKA cartPosition [x, y, z, rx, ry, rz] in mm / deg.

    `tilt_deg` leans the tool away from straight down (added to rx, ry), for calibration poses.
    """
    rz = _wrap_deg(rad_to_deg(pose.yaw) + yaw_offset_deg)
    rx = _wrap_deg(DOWN_RX_DEG + tilt_deg[0])
    return [m_to_mm(pose.x), m_to_mm(pose.y), m_to_mm(pose.z), rx, DOWN_RY_DEG + tilt_deg[1], rz]


def rotation_from_rpy_deg(rx: float, ry: float, rz: float) -> list[list[float]]:
    """JAKA's orientation convention: R = Rz(rz) Ry(ry) Rx(rx), angles in degrees."""
    a, b, c = (math.radians(v) for v in (rx, ry, rz))
    ca, sa, cb, sb, cc, sc = (
        math.cos(a),
        math.sin(a),
        math.cos(b),
        math.sin(b),
        math.cos(c),
        math.sin(c),
    )
    return [
        [cc * cb, cc * sb * sa - sc * ca, cc * sb * ca + sc * sa],
        [sc * cb, sc * sb * sa + cc * ca, sc * sb * ca - cc * sa],
        [-sb, cb * sa, cb * ca],
    ]


def cart_to_pose(cart: list[float], yaw_offset_deg: float = 0.0) -> Pose:
    """JAKA [x, y, z, rx, ry, rz] (mm, deg) -> pfea Pose; yaw is the tool x axis's world angle."""
    if len(cart) != 6:
        raise JakaProtocolError(f"expected 6 values for a TCP pose, got {len(cart)}")
    r = rotation_from_rpy_deg(cart[3], cart[4], cart[5])
    yaw_deg = math.degrees(math.atan2(r[1][0], r[0][0])) - yaw_offset_deg
    return Pose(
        mm_to_m(cart[0]), mm_to_m(cart[1]), mm_to_m(cart[2]), math.radians(_wrap_deg(yaw_deg))
    )


def cart_to_matrix(cart: list[float]) -> list[list[float]]:
    """JAKA [x, y, z, rx, ry, rz] (mm, deg) -> 4x4 tool_to_base, metres."""
    r = rotation_from_rpy_deg(cart[3], cart[4], cart[5])
    return [[*r[i], mm_to_m(cart[i])] for i in range(3)] + [[0.0, 0.0, 0.0, 1.0]]


def joints_to_deg(joints_rad: list[float] | tuple[float, ...]) -> list[float]:
    return [rad_to_deg(j) for j in joints_rad]


def joints_to_rad(joints_deg: list[float]) -> tuple[float, ...]:
    return tuple(deg_to_rad(j) for j in joints_deg)


# --- framing -------------------------------------------------------------------------------


class JsonStream:
    """Incremental framer: bytes in, complete top-level JSON objects out.

    Scans for the end of each object while tracking strings and escapes (a brace inside a
    string is not structure). Works on bytes, so a UTF-8 character split across reads is fine:
    every byte of a multi-byte character is >= 0x80 and never looks like a brace or quote.
    """

    def __init__(self, max_bytes: int = MAX_MESSAGE_BYTES) -> None:
        self.max_bytes = max_bytes
        self._buf = bytearray()
        self._scan = 0
        self._depth = 0
        self._in_string = False
        self._escape = False

    @property
    def pending(self) -> int:
        """Bytes of an incomplete object held back."""
        return len(self._buf)

    def feed(self, data: bytes) -> list[dict[str, Any]]:
        self._buf.extend(data)
        out: list[dict[str, Any]] = []
        i = self._scan
        buf = self._buf
        while i < len(buf):
            ch = buf[i]
            if self._depth == 0:
                if ch in b" \t\r\n\x00":
                    i += 1
                    continue
                if ch != 0x7B:  # '{'
                    bad = bytes(buf[i : i + 40])
                    self._reset()
                    raise JakaProtocolError(f"expected a JSON object, got {bad!r}")
                if i:
                    del buf[:i]
                    i = 0
                self._depth = 1
            elif self._in_string:
                if self._escape:
                    self._escape = False
                elif ch == 0x5C:  # backslash
                    self._escape = True
                elif ch == 0x22:  # '"'
                    self._in_string = False
            elif ch == 0x22:
                self._in_string = True
            elif ch == 0x7B:
                self._depth += 1
            elif ch == 0x7D:  # '}'
                self._depth -= 1
                if self._depth == 0:
                    out.append(self._parse(bytes(buf[: i + 1])))
                    del buf[: i + 1]
                    i = 0
                    continue
            i += 1
        if self._depth == 0:
            buf.clear()
            i = 0
        if len(buf) > self.max_bytes:
            self._reset()
            raise JakaProtocolError(f"JSON object longer than {self.max_bytes} bytes")
        self._scan = i
        return out

    def _parse(self, raw: bytes) -> dict[str, Any]:
        try:
            value = json.loads(raw.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            self._reset()
            raise JakaProtocolError(f"malformed JSON from the controller: {exc}") from None
        if not isinstance(value, dict):
            raise JakaProtocolError("expected a JSON object")
        return value

    def _reset(self) -> None:
        self._buf.clear()
        self._scan = 0
        self._depth = 0
        self._in_string = False
        self._escape = False


def encode(message: dict[str, Any]) -> bytes:
    return json.dumps(message, separators=(",", ":")).encode("utf-8")


def is_ok(reply: dict[str, Any]) -> bool:
    return str(reply.get("errorCode", "")) == "0"


# --- request / reply -----------------------------------------------------------------------


class JakaConnection:
    """One command connection (port 10001): send a request, wait for its reply.

    Requests are serialised by a lock, so `stop` from another thread waits at most for the reply
    in flight. A reply is matched by cmdName (replies without one are taken as the answer);
    replies to other commands still queued (late answers after a timeout) are logged and dropped,
    and when several answers to the same command are queued the newest wins.
    """

    def __init__(self, host: str, port: int, timeout_s: float, connect_timeout_s: float) -> None:
        self.host = host
        self.port = port
        self.timeout_s = timeout_s
        self.connect_timeout_s = connect_timeout_s
        self._sock: socket.socket | None = None
        self._stream = JsonStream()
        self._ready: deque[dict[str, Any]] = deque()
        self._lock = threading.Lock()

    @property
    def address(self) -> str:
        return f"{self.host}:{self.port}"

    @property
    def is_open(self) -> bool:
        return self._sock is not None

    def open(self) -> None:
        self.close()
        try:
            sock = socket.create_connection((self.host, self.port), timeout=self.connect_timeout_s)
        except OSError as exc:
            raise JakaConnectionError(
                f"cannot connect to the JAKA controller at {self.address} ({exc.strerror or exc}); "
                "check the cable/IP and [jaka] host/command_port"
            ) from None
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._sock = sock
        self._stream = JsonStream()
        self._ready.clear()
        log.info("connected to JAKA controller at %s", self.address)

    def close(self) -> None:
        sock, self._sock = self._sock, None
        if sock is not None:
            try:
                sock.close()
            except OSError:
                pass

    def request(
        self, command: str, timeout_s: float | None = None, **fields: Any
    ) -> dict[str, Any]:
        """Send one command and return its successful reply; raise a JakaError otherwise."""
        with self._lock:
            sock = self._sock
            if sock is None:
                raise JakaConnectionError(f"not connected to {self.address}; call connect() first")
            try:
                sock.sendall(encode({"cmdName": command, **fields}))
                reply = self._await(
                    sock, command, self.timeout_s if timeout_s is None else timeout_s
                )
            except JakaError:
                self.close()
                raise
            except OSError as exc:
                self.close()
                raise JakaConnectionError(
                    f"connection to {self.address} lost during {command} ({exc.strerror or exc})"
                ) from None
        if not is_ok(reply):
            raise JakaCommandError(
                command, str(reply.get("errorCode")), str(reply.get("errorMsg", ""))
            )
        return reply

    def _await(self, sock: socket.socket, command: str, timeout_s: float) -> dict[str, Any]:
        deadline = time.monotonic() + timeout_s
        while True:
            found: dict[str, Any] | None = None
            while self._ready:
                reply = self._ready.popleft()
                if reply.get("cmdName", command) == command:
                    found = reply
                else:
                    log.debug("dropping stale reply to %s", reply.get("cmdName"))
            if found is not None:
                return found
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise JakaTimeoutError(
                    f"no reply to {command} from {self.address} within {timeout_s:g} s"
                )
            sock.settimeout(remaining)
            try:
                data = sock.recv(65536)
            except TimeoutError:
                continue
            if not data:
                raise JakaConnectionError(f"the controller at {self.address} closed the connection")
            self._ready.extend(self._stream.feed(data))
