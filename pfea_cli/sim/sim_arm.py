"""The simulated UR5e + Robotiq 2F-85 in a PyBullet world, behind the Arm protocol.

Motion: IK to the tool frame (`tcp`, between the finger pads) iterated on a private kinematic
copy of the robot until the error is below `[arm] ik_tolerance_m`; then joint-space interpolation
at a speed that respects both the tool speed and the joint speed limits, tracked by stiff position
control. The arm never teleports: objects it bumps into get pushed.
"""

from __future__ import annotations

import logging
import math
import threading
from collections.abc import Callable
from typing import Any

import numpy as np
import pybullet as p

from pfea_cli.config import ArmSettings, SimSettings
from pfea_cli.robots.arm import ArmError, Pose, SafetyLimits
from pfea_cli.sim.gripper import Robotiq2F85
from pfea_cli.sim.urdf_combine import combined_urdf

log = logging.getLogger(__name__)

ARM_JOINTS = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
# Elbow up, wrist down: IK starts here so it stays in this branch.
REST_POSE = (0.0, -1.9, 1.9, -1.571, -1.571, 0.0)
MAX_TILT_DEG = 30.0
"""move_tilted's limit, as JakaArm's."""


def down_orientation(yaw: float, tilt: tuple[float, float] = (0.0, 0.0)) -> tuple[float, ...]:
    """Quaternion of a tool pointing straight down whose fingers close along world angle `yaw`;
    `tilt` (radians) leans it as JAKA's rx = 180 deg + tilt[0], ry = tilt[1] (same R = Rz Ry Rx)."""
    return tuple(p.getQuaternionFromEuler((math.pi + tilt[0], tilt[1], yaw)))


class _Kinematics:
    """A private PyBullet client holding a copy of the robot, for IK without disturbing physics."""

    def __init__(self, urdf: str) -> None:
        self.lock = threading.Lock()
        self.cid = p.connect(p.DIRECT)
        self.body = p.loadURDF(urdf, useFixedBase=True, physicsClientId=self.cid)
        names = {
            p.getJointInfo(self.body, j, physicsClientId=self.cid)[1].decode(): j
            for j in range(p.getNumJoints(self.body, physicsClientId=self.cid))
        }
        self.joints = [names[n] for n in ARM_JOINTS]
        self.movable = [
            j
            for j in range(p.getNumJoints(self.body, physicsClientId=self.cid))
            if p.getJointInfo(self.body, j, physicsClientId=self.cid)[2] != p.JOINT_FIXED
        ]
        self.tcp = next(
            j
            for j in range(p.getNumJoints(self.body, physicsClientId=self.cid))
            if p.getJointInfo(self.body, j, physicsClientId=self.cid)[12].decode() == "tcp"
        )

    def set(self, q: np.ndarray) -> None:
        for j, a in zip(self.joints, q):
            p.resetJointState(self.body, j, float(a), physicsClientId=self.cid)

    def tcp_position(self, q: np.ndarray) -> np.ndarray:
        self.set(q)
        state = p.getLinkState(
            self.body, self.tcp, computeForwardKinematics=True, physicsClientId=self.cid
        )
        return np.array(state[4])

    def solve(self, *args: Any, **kwargs: Any) -> tuple[np.ndarray, float]:
        """Joint angles reaching (pos, orn) from q0 within tol; also returns the error (m)."""
        with self.lock:  # one kinematic copy is shared by every arm of the process
            return self._solve(*args, **kwargs)

    def _solve(
        self, q0: np.ndarray, pos: np.ndarray, orn: tuple[float, ...], tol: float
    ) -> tuple[np.ndarray, float]:
        q = np.array(q0, dtype=float)
        err = float("inf")
        for _ in range(20):
            self.set(q)
            full = p.calculateInverseKinematics(
                self.body,
                self.tcp,
                pos.tolist(),
                orn,
                restPoses=[0.0] * len(self.movable),
                maxNumIterations=200,
                residualThreshold=1e-5,
                physicsClientId=self.cid,
            )
            q = np.array(full[:6])
            err = float(np.linalg.norm(self.tcp_position(q) - pos))
            if err < tol:
                break
        # Keep joints near the rest branch: wrap angles to within pi of the start configuration.
        q = q0 + (q - q0 + math.pi) % (2 * math.pi) - math.pi
        return q, err

    def close(self) -> None:
        p.disconnect(self.cid)


_KIN: dict[str, _Kinematics] = {}
_KIN_LOCK = threading.Lock()


def _kinematics(urdf: str) -> _Kinematics:
    """One IK client per process: loading the robot costs ~0.2 s, and solve() sets every joint it
    reads, so worlds built one after another (benchmarks, tests) can share it."""
    with _KIN_LOCK:
        if urdf not in _KIN:
            _KIN[urdf] = _Kinematics(urdf)
        return _KIN[urdf]


class SimArm:
    def __init__(
        self,
        cid: int,
        arm: ArmSettings,
        sim: SimSettings,
        step: Callable[[], None],
    ) -> None:
        self.cid = cid
        self.settings = arm
        self.sim = sim
        self.limits = SafetyLimits(arm)
        self._step = step
        urdf = str(combined_urdf())
        self.body = p.loadURDF(
            urdf,
            basePosition=(0, 0, 0),
            useFixedBase=True,
            physicsClientId=cid,
        )
        self._names = {
            p.getJointInfo(self.body, j, physicsClientId=cid)[1].decode(): j
            for j in range(p.getNumJoints(self.body, physicsClientId=cid))
        }
        # Link name -> index, for the grippers' pads and the tool frame.
        self.links: dict[str, int] = {
            p.getJointInfo(self.body, j, physicsClientId=cid)[12].decode(): j
            for j in range(p.getNumJoints(self.body, physicsClientId=cid))
        }
        self.joints = [self._names[n] for n in ARM_JOINTS]
        self.tcp_link = self.links["tcp"]
        self.kin = _kinematics(urdf)
        self.gripper = Robotiq2F85(cid, self.body, self._names, self.links, sim, step)
        self._stop = threading.Event()
        self._tilt = (0.0, 0.0)
        self.motion_steps = 0
        for j, a in zip(self.joints, REST_POSE):
            p.resetJointState(self.body, j, a, physicsClientId=cid)
        self._hold(np.array(REST_POSE))
        self._home_q: np.ndarray | None = None

    # --- Arm protocol ---

    def connect(self) -> None:
        """The simulated arm is connected from construction."""

    def disconnect(self) -> None:
        """The kinematic copy is shared by every arm of the process (see _kinematics)."""

    def q(self) -> np.ndarray:
        return np.array(
            [s[0] for s in p.getJointStates(self.body, self.joints, physicsClientId=self.cid)]
        )

    def tool_pose(self) -> Pose:
        st = p.getLinkState(
            self.body, self.tcp_link, computeForwardKinematics=True, physicsClientId=self.cid
        )
        yaw = p.getEulerFromQuaternion(st[5])[2]
        return Pose(st[4][0], st[4][1], st[4][2], yaw)

    def home(self) -> None:
        h = self.settings.home
        self.move_to(Pose(h[0], h[1], h[2], 0.0))

    def reset_home(self) -> None:
        """Put the arm at home instantly (scene construction only, before anything is placed)."""
        h = self.settings.home
        q, _ = self.kin.solve(
            np.array(REST_POSE), np.array(h), down_orientation(0.0), self.settings.ik_tolerance_m
        )
        for j, a in zip(self.joints, q):
            p.resetJointState(self.body, j, float(a), physicsClientId=self.cid)
        self._hold(q)

    def move_to(self, target: Pose, speed: float | None = None) -> Pose:
        pose, v = self.limits.apply(target, speed)
        if self._stop.is_set():
            raise ArmError("motion stopped by request")
        start = self.tool_pose()
        # Refuse an unreachable target before the arm moves at all.
        _, err = self.kin.solve(
            self.q(),
            np.array(pose.xyz),
            down_orientation(pose.yaw, self._tilt),
            self.settings.ik_tolerance_m,
        )
        if err > 0.005:
            raise ArmError(
                f"({pose.x:.2f}, {pose.y:.2f}, {pose.z:.2f}) m is out of the arm's reach "
                f"(IK error {err * 1000:.0f} mm)"
            )
        dist = start.distance(pose)
        # Cartesian waypoints every 3 cm keep descents and lifts close to straight lines.
        n_way = max(1, int(math.ceil(dist / 0.03)))
        q_prev = self.q()
        yaw0, yaw1 = start.yaw, pose.yaw
        dyaw = math.atan2(math.sin(yaw1 - yaw0), math.cos(yaw1 - yaw0))
        for k in range(1, n_way + 1):
            f = k / n_way
            xyz = np.array(start.xyz) + f * (np.array(pose.xyz) - np.array(start.xyz))
            q_goal, err = self.kin.solve(
                q_prev,
                xyz,
                down_orientation(yaw0 + f * dyaw, self._tilt),
                self.settings.ik_tolerance_m,
            )
            if err > 0.005:
                raise ArmError(
                    f"({pose.x:.2f}, {pose.y:.2f}, {pose.z:.2f}) m is out of the arm's reach "
                    f"(IK error {err * 1000:.0f} mm)"
                )
            seg = (
                float(np.linalg.norm(xyz - np.array(self.tool_pose().xyz)))
                if k == 1
                else dist / n_way
            )
            self._track(q_prev, q_goal, seg / v)
            q_prev = q_goal
        self._settle(q_prev)
        return pose

    def move_tilted(
        self, target: Pose, tilt_x_deg: float, tilt_y_deg: float, speed: float | None = None
    ) -> Pose:
        """move_to with the tool leaning up to MAX_TILT_DEG off vertical, as JakaArm.move_tilted
        (hand-eye calibration poses need rotations about two axes)."""
        if max(abs(tilt_x_deg), abs(tilt_y_deg)) > MAX_TILT_DEG:
            raise ArmError(f"tilt beyond {MAX_TILT_DEG:g} degrees refused; use a smaller tilt")
        self._tilt = (math.radians(tilt_x_deg), math.radians(tilt_y_deg))
        try:
            return self.move_to(target, speed)
        finally:
            self._tilt = (0.0, 0.0)

    def tool_matrix(self) -> list[list[float]]:
        """4x4 tool_to_base (metres), full orientation, as JakaArm.tool_matrix."""
        st = p.getLinkState(
            self.body, self.tcp_link, computeForwardKinematics=True, physicsClientId=self.cid
        )
        T = np.eye(4)
        T[:3, :3] = np.array(p.getMatrixFromQuaternion(st[5])).reshape(3, 3)
        T[:3, 3] = st[4]
        return T.tolist()

    def open_gripper(self) -> None:
        self.gripper.open()

    def close_gripper(self) -> bool:
        return self.gripper.close()

    def holding(self) -> bool:
        return self.gripper.holding()

    def stop(self) -> None:
        self._stop.set()

    def clear_stop(self) -> None:
        self._stop.clear()

    # --- internals ---

    def _hold(self, q: np.ndarray) -> None:
        p.setJointMotorControlArray(
            self.body,
            self.joints,
            p.POSITION_CONTROL,
            targetPositions=q.tolist(),
            forces=[300.0] * 6,
            positionGains=[0.3] * 6,
            physicsClientId=self.cid,
        )

    def _track(self, q0: np.ndarray, q1: np.ndarray, seconds: float) -> None:
        dq = q1 - q0
        seconds = max(seconds, float(np.max(np.abs(dq))) / self.settings.max_joint_speed, 1e-3)
        n = max(1, int(round(seconds / self.sim.time_step_s)))
        for i in range(1, n + 1):
            if self._stop.is_set():
                self._hold(self.q())
                raise ArmError("motion stopped by request")
            s = i / n
            s = s * s * (3 - 2 * s)  # smoothstep: zero velocity at both ends
            self._hold(q0 + s * dq)
            self._step()
            self.motion_steps += 1

    def _settle(self, q: np.ndarray, max_steps: int = 120) -> None:
        self._hold(q)
        for _ in range(max_steps):
            self._step()
            self.motion_steps += 1
            if float(np.max(np.abs(self.q() - q))) < 2e-3:
                break
