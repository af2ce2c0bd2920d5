"""Robotiq 2F-85 in PyBullet: the linkage closes through gear constraints, grasping is by friction.

The URDF models the 2F-85's four-bar linkage as one driven joint (`finger_joint`) and five
`<mimic>` joints, which PyBullet ignores. Each mimic joint is tied to the driver by a JOINT_GEAR
constraint with the URDF's multiplier, so the whole linkage moves together and the inner finger
pads stay parallel as in the real gripper.

Grasp assist (`[sim] grasp_assist`): PyBullet's soft contacts let a friction grasp creep during
fast arm motion. When the closing fingers have stopped on an object with *both* pads (or inner
fingers) touching it, a fixed constraint holds the object at its current pose relative to the
tool; it is removed when the gripper opens. Nothing is attached unless friction already holds it,
so a missed or one-sided grasp still fails.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import pybullet as p

from pfea_cli.config import SimSettings

log = logging.getLogger(__name__)

MIMIC = {
    "gripper_right_outer_knuckle_joint": 1.0,
    "gripper_left_inner_knuckle_joint": 1.0,
    "gripper_right_inner_knuckle_joint": 1.0,
    "gripper_left_inner_finger_joint": -1.0,
    "gripper_right_inner_finger_joint": -1.0,
}
OPEN = 0.0
CLOSED = 0.79
"""finger_joint angle, radians: 0 is 85 mm open."""
FINGER_LINKS = (
    "gripper_left_inner_finger_pad",
    "gripper_right_inner_finger_pad",
    "gripper_left_inner_finger",
    "gripper_right_inner_finger",
)


class Robotiq2F85:
    def __init__(
        self,
        cid: int,
        body: int,
        joints: dict[str, int],
        links: dict[str, int],
        sim: SimSettings,
        step: Callable[[], None],
    ) -> None:
        self.cid, self.body, self.sim, self._step = cid, body, sim, step
        self.driver = joints["gripper_finger_joint"]
        self.left = {links["gripper_left_inner_finger_pad"], links["gripper_left_inner_finger"]}
        self.right = {links["gripper_right_inner_finger_pad"], links["gripper_right_inner_finger"]}
        self.tcp = links["tcp"]
        self.first_link = links["gripper_base_link"]
        """Links from here on belong to the gripper (URDF order: arm, then gripper)."""
        self._attached: int | None = None
        self._held_body: int | None = None
        self.assists = 0
        self.grasps = 0
        for name, mult in MIMIC.items():
            j = joints[name]
            # Mimic joints must be free: disable the default velocity motor.
            p.setJointMotorControl2(
                body, j, p.VELOCITY_CONTROL, targetVelocity=0, force=0, physicsClientId=cid
            )
            c = p.createConstraint(
                body,
                self.driver,
                body,
                j,
                p.JOINT_GEAR,
                (1, 0, 0),
                (0, 0, 0),
                (0, 0, 0),
                physicsClientId=cid,
            )
            p.changeConstraint(c, gearRatio=-mult, maxForce=200, erp=1.0, physicsClientId=cid)
        for link in list(self.left | self.right):
            p.changeDynamics(
                body, link, lateralFriction=1.5, spinningFriction=0.01, physicsClientId=cid
            )
        self._drive(OPEN, force=50)

    def _drive(self, angle: float, force: float) -> None:
        p.setJointMotorControl2(
            self.body,
            self.driver,
            p.POSITION_CONTROL,
            targetPosition=angle,
            force=force,
            maxVelocity=2.0,
            physicsClientId=self.cid,
        )

    def angle(self) -> float:
        return p.getJointState(self.body, self.driver, physicsClientId=self.cid)[0]

    def open(self) -> None:
        if self._attached is not None:
            p.removeConstraint(self._attached, physicsClientId=self.cid)
            self._attached = None
        self._held_body = None
        self._drive(OPEN, force=50)
        for _ in range(130):  # 0.79 rad at 2 rad/s is ~95 steps at 240 Hz
            self._step()
            if self.angle() < 0.02:
                break

    def _touching(self) -> tuple[set[int], set[int]]:
        left, right = set(), set()
        for c in p.getContactPoints(bodyA=self.body, physicsClientId=self.cid):
            other = c[2]
            if other == self.body:
                continue
            if c[3] in self.left:
                left.add(other)
            elif c[3] in self.right:
                right.add(other)
        return left, right

    def close(self) -> bool:
        """Close until the fingers stop; True when both sides touch the same object."""
        self._drive(CLOSED, force=40)
        last = self.angle()
        still = 0
        for _ in range(240):
            self._step()
            a = self.angle()
            still = still + 1 if abs(a - last) < 1e-4 else 0
            last = a
            if still > 10 or a > CLOSED - 0.01:
                break
        left, right = self._touching()
        both = left & right
        if not both:
            return False
        obj = min(both)
        self.grasps += 1
        self._held_body = obj
        if self.sim.grasp_assist:
            tcp = p.getLinkState(self.body, self.tcp, physicsClientId=self.cid)
            pos, orn = p.getBasePositionAndOrientation(obj, physicsClientId=self.cid)
            inv_pos, inv_orn = p.invertTransform(tcp[4], tcp[5])
            rel_pos, rel_orn = p.multiplyTransforms(inv_pos, inv_orn, pos, orn)
            self._attached = p.createConstraint(
                self.body,
                self.tcp,
                obj,
                -1,
                p.JOINT_FIXED,
                (0, 0, 0),
                rel_pos,
                (0, 0, 0),
                parentFrameOrientation=rel_orn,
                physicsClientId=self.cid,
            )
            p.changeConstraint(self._attached, maxForce=60, physicsClientId=self.cid)
            self.assists += 1
        return True

    def holding(self) -> bool:
        """True while a grasp holds, or when something loose hangs on the open fingers."""
        if self._held_body is None:
            return bool(self._loose_contacts())
        if self._attached is not None:
            return True
        left, right = self._touching()
        return self._held_body in left and self._held_body in right

    def _loose_contacts(self) -> set[int]:
        """Movable bodies touching any gripper link (static ones — table, containers — excluded)."""
        out = set()
        for c in p.getContactPoints(bodyA=self.body, physicsClientId=self.cid):
            other = c[2]
            if other != self.body and c[3] >= self.first_link:
                if p.getDynamicsInfo(other, -1, physicsClientId=self.cid)[0] > 0:
                    out.add(other)
        return out

    @property
    def held_body(self) -> int | None:
        return self._held_body if self.holding() else None
