"""A grasp that closes on nothing (a finger landed on a box wall) is tried again elsewhere:
nearer an end of a long thing or a little to the side, the grasps whose fingers land farthest
from everything else first; a grasp that works first time is the only one tried."""

from __future__ import annotations

import math

from pfea_cli.knowledge import geometry
from pfea_cli.messages import ObjectView, Observation
from pfea_cli.robots.arm import Pose
from pfea_cli.skills import grasps
from pfea_cli.skills.vlamove import Skills

# A box whose -x wall is at x = 0.32, and a wrench lying along y just outside it, near the corner
BOX = ObjectView("box", "box", "box", "tan", (0.44, 0.02, 0.036), (0.32, -0.12, 0.0),
                 (0.56, 0.16, 0.072), attributes={"container": True})  # fmt: skip
WRENCH = ObjectView("wrench", "wrench", "tool", "gray", (0.305, 0.15, 0.011), (0.293, 0.07, 0.0),
                    (0.317, 0.23, 0.022), yaw=math.pi / 2)  # fmt: skip
SCENE = Observation((WRENCH, BOX))


class _Arm:
    """Closes on the wrench only when no finger lands inside the box's outline."""

    def __init__(self, blocked: bool = True) -> None:
        self.pose = Pose(0.3, 0.0, 0.4)
        self.grasps: list[Pose] = []
        self.blocked = blocked
        self.held = False

    def move_to(self, pose: Pose, speed: float | None = None) -> None:
        self.pose = pose

    def home(self) -> None:
        self.pose = Pose(0.3, 0.0, 0.4)

    def open_gripper(self) -> None:
        self.held = False

    def close_gripper(self) -> bool:
        self.grasps.append(self.pose)
        box = geometry.footprint(BOX)
        reach = grasps.FINGER_REACH_M
        c, n = math.cos(self.pose.yaw), math.sin(self.pose.yaw)
        fingers = [(self.pose.x + s * reach * c, self.pose.y + s * reach * n) for s in (1, -1)]
        self.held = not (self.blocked and any(geometry.inside(f, box) for f in fingers))
        return self.held

    def holding(self) -> bool:
        return self.held

    def tool_pose(self) -> Pose:
        return self.pose


class _Camera:
    name = "test"

    def observe(self) -> Observation:
        return SCENE


def test_a_blocked_grasp_is_tried_again_where_the_fingers_are_clear() -> None:
    arm = _Arm()
    result = Skills(arm, _Camera()).pick("wrench")  # type: ignore[arg-type]
    assert result.ok, result.message
    assert len(arm.grasps) > 1
    first, last = arm.grasps[0], arm.grasps[-1]
    assert (first.x, first.y) == (WRENCH.position[0], WRENCH.position[1])
    assert abs(last.y - WRENCH.position[1]) <= 0.08  # still on the wrench


def test_a_grasp_that_holds_is_the_only_one() -> None:
    arm = _Arm(blocked=False)
    assert Skills(arm, _Camera()).pick("wrench").ok  # type: ignore[arg-type]
    assert len(arm.grasps) == 1


def test_the_alternatives_are_ordered_by_finger_clearance() -> None:
    tries = grasps.candidates(WRENCH, SCENE)
    clear = [grasps.finger_clearance(g, WRENCH, SCENE) for g in tries[1:]]
    assert clear == sorted(clear, reverse=True)
    assert clear[0] > grasps.finger_clearance(tries[0], WRENCH, SCENE)
