"""A real JAKA arm (Mini 2 in the paper) behind the Arm protocol, over JAKA's TCP JSON protocol.

Every target passes `SafetyLimits.apply` before anything is sent, exactly like the sim arm.
Moves are asynchronous on the controller: the reply to moveL / joint_move only means
"accepted", so the driver polls get_data until ``inpos`` is set and the tool is within
`inpos_tolerance_m` of the target, watching for protective and emergency stops.

Any fault (connection lost, no reply, an error reply, a protective stop, a move that does not
arrive) stops the arm (stop_program, best effort), drops the connection and raises `ArmError`
with a one-line reason; the next command reconnects (power on, enable, clear a latched
protective stop when `clear_protective_stop_on_connect`).

Tool orientation: always pointing straight down, ``rx = 180, ry = 0, rz = yaw +
tool_yaw_offset_deg`` in JAKA's ``Rz(rz) Ry(ry) Rx(rx)`` convention (see jaka_protocol).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from typing import Any, TypeVar

from pfea_cli.config import ArmSettings, JakaSettings
from pfea_cli.robots.arm import ArmError, Pose, SafetyLimits
from pfea_cli.robots.jaka_protocol import (
    JakaCommandError,
    JakaConnection,
    JakaError,
    cart_to_matrix,
    cart_to_pose,
    joints_to_rad,
    m_to_mm,
    pose_to_cart,
    rad_to_deg,
)

log = logging.getLogger(__name__)

T = TypeVar("T")
MOTIONS = ("linear", "joint")
MAX_TILT_DEG = 30.0


class JakaArm:
    """JAKA controller at `[jaka] host:command_port`; use as a context manager or connect()."""

    def __init__(self, arm: ArmSettings, jaka: JakaSettings) -> None:
        if jaka.motion not in MOTIONS:
            raise ArmError(f"unknown [jaka] motion {jaka.motion!r}; known: {', '.join(MOTIONS)}")
        self.settings = jaka
        self.limits = SafetyLimits(arm)
        self.home_pose = Pose(*arm.home)
        self.max_joint_speed = arm.max_joint_speed
        self._conn = JakaConnection(
            jaka.host, jaka.command_port, jaka.timeout_s, jaka.connect_timeout_s
        )
        self._stop = threading.Event()
        self._held = False

    # --- connection ---

    @property
    def connected(self) -> bool:
        return self._conn.is_open

    def connect(self) -> None:
        """Open the connection, then power on, enable, and clear a latched protective stop."""
        self._conn.open()
        try:
            self._bring_up()
        except JakaError as exc:
            self._conn.close()
            raise ArmError(f"JAKA start-up failed: {exc}") from None
        except ArmError:
            self._conn.close()
            raise

    def _bring_up(self) -> None:
        s = self.settings
        data = self._conn.request("get_data")
        if data.get("emergency_stop"):
            raise ArmError("the emergency stop is pressed; release it, then retry")
        if data.get("protective_stop"):
            if not s.clear_protective_stop_on_connect:
                raise ArmError(
                    "the arm is in protective stop; clear it on the pendant or set [jaka] "
                    "clear_protective_stop_on_connect = true"
                )
            log.warning("clearing a latched protective stop")
            self._conn.request("clear_error")
        state = self._conn.request("get_robot_state")
        if not _is_on(state.get("power"), "powered_on"):
            self._conn.request("power_on", timeout_s=s.power_on_timeout_s)
            self._await_state("power", "powered_on")
        if not _is_on(state.get("enable"), "robot_enabled"):
            self._conn.request("enable_robot", timeout_s=s.power_on_timeout_s)
            self._await_state("enable", "robot_enabled")

    def _await_state(self, key: str, on: str) -> None:
        deadline = time.monotonic() + self.settings.power_on_timeout_s
        while not _is_on(self._conn.request("get_robot_state").get(key), on):
            if time.monotonic() > deadline:
                raise ArmError(
                    f"the controller did not report {on} within "
                    f"{self.settings.power_on_timeout_s:g} s; check the cabinet and the pendant"
                )
            time.sleep(self.settings.poll_interval_s)

    def disconnect(self) -> None:
        if not self._conn.is_open:
            return
        try:
            if self.settings.disable_on_disconnect:
                self._conn.request("disable_robot")
            self._conn.request("quit")
        except JakaError as exc:
            log.warning("JAKA disconnect: %s", exc)
        finally:
            self._conn.close()

    def power_off(self) -> None:
        """Disable and cut motor power (the next connect powers on again, which takes seconds)."""
        self._run("power off", lambda c: (c.request("disable_robot"), c.request("power_off")))

    def __enter__(self) -> JakaArm:
        self.connect()
        return self

    def __exit__(self, *exc: object) -> None:
        self.disconnect()

    # --- motion ---

    def home(self) -> None:
        self.move_to(self.home_pose)

    def move_to(self, target: Pose, speed: float | None = None) -> Pose:
        return self._move(target, speed, (0.0, 0.0))

    def move_tilted(
        self, target: Pose, tilt_x_deg: float, tilt_y_deg: float, speed: float | None = None
    ) -> Pose:
        """Like move_to, with the tool leaning up to MAX_TILT_DEG off vertical (calibration
        poses: hand-eye needs rotations about two axes, yaw alone is degenerate)."""
        if max(abs(tilt_x_deg), abs(tilt_y_deg)) > MAX_TILT_DEG:
            raise ArmError(f"tilt beyond {MAX_TILT_DEG:g} degrees refused; use a smaller tilt")
        return self._move(target, speed, (tilt_x_deg, tilt_y_deg))

    def _move(self, target: Pose, speed: float | None, tilt: tuple[float, float]) -> Pose:
        pose, v = self.limits.apply(target, speed)  # refuses before anything is sent
        if self._stop.is_set():
            # Sticky until clear_stop() (as SimArm): a skill's "go home after a failure" must not
            # undo a stop the user asked for.
            raise ArmError("motion stopped by request")
        s = self.settings
        cart = pose_to_cart(pose, s.tool_yaw_offset_deg, tilt)

        def send(c: JakaConnection) -> None:
            if s.motion == "joint":
                ref = c.request("get_joint_pos")["joint_pos"]
                joints = c.request("kine_inverse", jointPosition=ref, cartPosition=cart)
                c.request(
                    "joint_move",
                    relFlag=0,
                    jointPosition=joints["jointPosition"],
                    speed=rad_to_deg(self.max_joint_speed),
                    accel=rad_to_deg(s.joint_accel),
                )
            else:
                c.request(
                    "moveL",
                    relFlag=0,
                    cartPosition=cart,
                    speed=m_to_mm(v),
                    accel=m_to_mm(s.linear_accel),
                )

        where = f"move to ({pose.x:.3f}, {pose.y:.3f}, {pose.z:.3f}) m"
        self._run(where, send)
        self._run(where, lambda c: self._wait_in_position(c, pose))
        return pose

    def _wait_in_position(self, c: JakaConnection, target: Pose | None) -> None:
        s = self.settings
        deadline = time.monotonic() + s.move_timeout_s
        while True:
            if self._stop.is_set():
                raise ArmError("motion stopped by request")
            data = c.request("get_data")
            if data.get("emergency_stop"):
                raise ArmError("emergency stop pressed during the move; release it, then retry")
            here = cart_to_pose(data["actual_position"], s.tool_yaw_offset_deg)
            if data.get("protective_stop"):
                raise ArmError(
                    f"protective stop (collision or limit) at ({here.x:.3f}, {here.y:.3f}, "
                    f"{here.z:.3f}) m; clear the obstruction, pfea resumes on the next command"
                )
            arrived = target is None or here.distance(target) <= s.inpos_tolerance_m
            if data.get("inpos") and arrived:
                return
            if time.monotonic() > deadline:
                raise ArmError(
                    f"the arm did not arrive within {s.move_timeout_s:g} s (now at "
                    f"({here.x:.3f}, {here.y:.3f}, {here.z:.3f}) m); raise [jaka] move_timeout_s "
                    "or check the pendant"
                )
            time.sleep(s.poll_interval_s)

    def stop(self) -> None:
        """Halt now (safe from another thread): stop_program, then disable if configured."""
        self._stop.set()
        if not self._conn.is_open:
            return
        try:
            self._conn.request("stop_program")
            if self.settings.stop_disables:
                self._conn.request("disable_robot")
        except JakaError as exc:
            log.warning("JAKA stop: %s", exc)

    def clear_stop(self) -> None:
        self._stop.clear()

    # --- gripper and state ---

    def open_gripper(self) -> None:
        self._set_gripper(close=False)
        self._held = False

    def close_gripper(self) -> bool:
        self._set_gripper(close=True)
        self._held = self._sense_held()
        return self._held

    def holding(self) -> bool:
        if self._held and self.settings.gripper_sense_input >= 0:
            self._held = self._sense_held()
        return self._held

    def _set_gripper(self, close: bool) -> None:
        s = self.settings
        level = s.gripper_close_value if close else 1 - s.gripper_close_value
        self._run(
            "gripper",
            lambda c: c.request(
                "set_digital_output",
                type=s.gripper_output_type,
                index=s.gripper_output_index,
                value=level,
            ),
        )
        time.sleep(s.gripper_settle_s)

    def _sense_held(self) -> bool:
        index = self.settings.gripper_sense_input
        if index < 0:
            return True  # no sensor: a close is taken as a grasp; the evaluator checks the scene
        din = self._run("gripper sensor", lambda c: c.request("get_data").get("tio_din", []))
        return index < len(din) and bool(din[index])

    def tool_pose(self) -> Pose:
        cart = self._run("read tool pose", lambda c: c.request("get_tcp_pos")["tcp_pos"])
        return cart_to_pose(cart, self.settings.tool_yaw_offset_deg)

    def tool_matrix(self) -> list[list[float]]:
        """4x4 tool_to_base (metres), full orientation: the gripper pose for hand-eye."""
        return cart_to_matrix(
            self._run("read tool pose", lambda c: c.request("get_tcp_pos")["tcp_pos"])
        )

    def joint_positions(self) -> tuple[float, ...]:
        """Joint angles, radians."""
        return joints_to_rad(
            self._run("read joints", lambda c: c.request("get_joint_pos")["joint_pos"])
        )

    # --- fault handling: one place ---

    def _run(self, what: str, fn: Callable[[JakaConnection], T]) -> T:
        if not self._conn.is_open:
            log.info("JAKA: (re)connecting to %s", self._conn.address)
            self.connect()
        try:
            return fn(self._conn)
        except JakaCommandError as exc:
            self._halt()
            raise ArmError(f"{what}: {exc}") from None
        except JakaError as exc:
            self._halt()
            raise ArmError(f"{what}: {exc}; pfea reconnects on the next command") from None
        except (KeyError, TypeError, ValueError) as exc:
            self._halt()
            raise ArmError(f"{what}: unexpected reply from the controller ({exc!r})") from None
        except ArmError:
            self._halt()
            raise

    def _halt(self) -> None:
        """Best-effort stop, then drop the connection so the next command starts clean."""
        if self._conn.is_open:
            try:
                self._conn.request("stop_program", timeout_s=min(self.settings.timeout_s, 1.0))
            except JakaError as exc:
                log.debug("stop after fault failed: %s", exc)
        self._conn.close()


def _is_on(value: Any, on: str) -> bool:
    """get_robot_state answers strings ('powered_on', 'robot_enabled'); some firmware 0/1."""
    return value == on if isinstance(value, str) else bool(value)
