"""The arm behind the JAKA emulator: power/enable state, tool I/O, and straight-line motion.

Replies carry the fields a real JAKA controller sends (cmdName, errorCode as a string, errorMsg,
and each command's payload), in JAKA's units: mm, degrees, mm/s, deg/s. Motion is kinematic: the
tool moves in a straight line at the commanded speed and ``inpos`` goes true when it arrives.
Joints are a made-up invertible map of the tool pose (not the Mini 2's kinematics): enough for
kine_inverse + joint_move to land where moveL would.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from typing import Any

log = logging.getLogger(__name__)

START_TCP = (300.0, 0.0, 450.0, 180.0, 0.0, 0.0)
"""Where the emulated tool starts: mm / deg (pfea's default home)."""
MAX_MOVE_S = 60.0
MOVE_COMMANDS = ("moveL", "joint_move")


def fake_joints(cart: list[float]) -> list[float]:
    """The emulator's stand-in kinematics: tool pose (mm, deg) -> six 'joint angles' (deg)."""
    x, y, z, rx, ry, rz = cart
    return [math.degrees(math.atan2(y, x)), math.hypot(x, y) / 10.0, z / 10.0, rx, ry, rz]


def fake_cart(joints: list[float]) -> list[float]:
    j1, j2, j3, rx, ry, rz = joints
    r = j2 * 10.0
    return [r * math.cos(math.radians(j1)), r * math.sin(math.radians(j1)), j3 * 10.0, rx, ry, rz]


def _angle_delta(a: float, b: float) -> float:
    return (b - a + 180.0) % 360.0 - 180.0


class EmulatedArm:
    """The emulated arm state; all access under one lock."""

    def __init__(self, reach_mm: float, speed_scale: float) -> None:
        self.reach_mm = reach_mm
        self.speed_scale = speed_scale
        self.lock = threading.Lock()
        self.powered = False
        self.enabled = False
        self.protective_stop = False
        self.emergency_stop = False
        self.tool_dout = [0] * 8
        self.tool_din = [0] * 8
        self.start = list(START_TCP)
        self.goal = list(START_TCP)
        self.t0 = 0.0
        self.duration = 0.0
        self.halt_at: float | None = None
        self.frozen: list[float] | None = None

    # --- motion ---

    def tcp(self, now: float) -> list[float]:
        if self.emergency_stop and self.frozen is None:
            self.frozen = self._interp(now)  # an e-stop halts the motion where it is
        if self.frozen is not None:
            return list(self.frozen)
        if self.halt_at is not None and now >= self.halt_at:
            self.frozen = self._interp(self.halt_at)
            self.protective_stop = True
            self.halt_at = None
            log.info("emulator: protective stop at %s", [round(v, 1) for v in self.frozen])
            return list(self.frozen)
        return self._interp(now)

    def _interp(self, now: float) -> list[float]:
        f = 1.0 if self.duration <= 0 else min(max((now - self.t0) / self.duration, 0.0), 1.0)
        pos = [a + (b - a) * f for a, b in zip(self.start[:3], self.goal[:3], strict=True)]
        rot = [
            a + _angle_delta(a, b) * f for a, b in zip(self.start[3:], self.goal[3:], strict=True)
        ]
        return pos + rot

    def inpos(self, now: float) -> bool:
        here = self.tcp(now)
        return self.frozen is not None or now >= self.t0 + self.duration or here == self.goal

    def begin_move(self, goal: list[float], seconds: float, halt_after: float | None) -> None:
        now = time.monotonic()
        self.start = self.tcp(now)
        self.goal = list(goal)
        self.t0 = now
        self.duration = min(seconds / self.speed_scale, MAX_MOVE_S)
        self.frozen = None
        self.halt_at = None if halt_after is None else now + halt_after / self.speed_scale

    def halt(self) -> None:
        here = self.tcp(time.monotonic())
        self.frozen = None
        self.start = list(here)
        self.goal = list(here)
        self.duration = 0.0
        self.halt_at = None

    def state(self) -> dict[str, Any]:
        now = time.monotonic()
        here = self.tcp(now)
        return {
            "joint_actual_position": fake_joints(here),
            "actual_position": here,
            "inpos": self.inpos(now),
            "protective_stop": int(self.protective_stop),
            "emergency_stop": int(self.emergency_stop),
            "powered_on": int(self.powered),
            "enabled": self.enabled,
            "tio_dout": list(self.tool_dout),
            "tio_din": list(self.tool_din),
            "errcode": "0x0",
            "errmsg": "",
        }

    # --- commands ---

    def handle(self, req: dict[str, Any], halt_after: float | None = None) -> dict[str, Any]:
        """Answer one request; `halt_after`: a move started now halts (protective stop) then."""
        with self.lock:
            return self._dispatch(str(req.get("cmdName", "")), req, halt_after)

    def _dispatch(self, name: str, req: dict[str, Any], halt_after: float | None) -> dict[str, Any]:
        now = time.monotonic()
        if name == "power_on":
            self.powered = True
        elif name == "power_off":
            self.powered = self.enabled = False
            self.halt()
        elif name == "enable_robot":
            if not self.powered:
                return fail(name, "robot is not powered on")
            self.enabled = True
        elif name == "disable_robot":
            self.enabled = False
            self.halt()
        elif name == "get_robot_state":
            return _ok(
                name,
                enable="robot_enabled" if self.enabled else "robot_disabled",
                power="powered_on" if self.powered else "powered_off",
            )
        elif name == "get_data":
            return _ok(name, **self.state())
        elif name == "get_tcp_pos":
            return _ok(name, tcp_pos=self.tcp(now))
        elif name == "get_joint_pos":
            return _ok(name, joint_pos=fake_joints(self.tcp(now)))
        elif name == "kine_inverse":
            cart = _floats(req.get("cartPosition"))
            if cart is None or _floats(req.get("jointPosition")) is None:
                return fail(name, "kine_inverse needs jointPosition and cartPosition (6 values)")
            if not self._reachable(cart):
                return fail(name, "call kine_inverse failed")
            return _ok(name, jointPosition=fake_joints(cart))
        elif name in MOVE_COMMANDS:
            return self._move(name, req, halt_after)
        elif name == "set_digital_output":
            kind, index, value = req.get("type"), req.get("index"), req.get("value")
            if kind != 1 or not isinstance(index, int) or not 0 <= index < len(self.tool_dout):
                return fail(name, f"unsupported output type {kind!r} index {index!r}")
            self.tool_dout[index] = 1 if value else 0
        elif name == "clear_error":
            self.protective_stop = False
            self.halt()
        elif name == "stop_program":
            self.halt()
        elif name != "quit":
            return fail(name, f"unknown cmdName {name!r}", code="1")
        return _ok(name)

    def _move(self, name: str, req: dict[str, Any], halt_after: float | None) -> dict[str, Any]:
        if not (self.powered and self.enabled):
            return fail(name, "robot is not enabled")
        if self.protective_stop or self.emergency_stop:
            return fail(name, "robot is in protective stop; send clear_error")
        rel = req.get("relFlag", 0)
        speed = req.get("speed")
        if not isinstance(speed, (int, float)) or speed <= 0:
            return fail(name, "speed must be a positive number")
        here = self.tcp(time.monotonic())
        if name == "moveL":
            goal = _floats(req.get("cartPosition"))
            if goal is None:
                return fail(name, "cartPosition needs 6 numbers")
            if rel:
                goal = [a + b for a, b in zip(here, goal, strict=True)]
            dist = math.dist(here[:3], goal[:3])
            turn = max(abs(_angle_delta(a, b)) for a, b in zip(here[3:], goal[3:], strict=True))
            seconds = max(dist / speed, turn / 90.0)
        else:
            joints = _floats(req.get("jointPosition"))
            if joints is None:
                return fail(name, "jointPosition needs 6 numbers")
            now_j = fake_joints(here)
            if rel:
                joints = [a + b for a, b in zip(now_j, joints, strict=True)]
            goal = fake_cart(joints)
            seconds = (
                max(abs(_angle_delta(a, b)) for a, b in zip(now_j, joints, strict=True)) / speed
            )
            seconds = max(seconds, math.dist(here[:3], goal[:3]) / 500.0)
        if not self._reachable(goal):
            return fail(name, f"call {name} failed")
        self.begin_move(goal, seconds, halt_after)
        return _ok(name)

    def _reachable(self, cart: list[float]) -> bool:
        return math.dist((0.0, 0.0, 0.0), cart[:3]) <= self.reach_mm and cart[2] >= -50.0


def _ok(name: str, **fields: Any) -> dict[str, Any]:
    return {"cmdName": name, "errorCode": "0", "errorMsg": "", **fields}


def _floats(value: Any) -> list[float] | None:
    if not isinstance(value, list) or len(value) != 6:
        return None
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
        return None
    return [float(v) for v in value]


def fail(name: str, message: str, code: str = "2") -> dict[str, Any]:
    return {"cmdName": name, "errorCode": code, "errorMsg": message}
