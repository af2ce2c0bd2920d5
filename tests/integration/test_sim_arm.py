"""The simulated UR5e + 2F-85: IK accuracy, workspace refusal and clipping, the gripper linkage."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Iterator

import numpy as np
import pybullet as p
import pytest

from pfea_cli.config import ArmSettings, Config, replace
from pfea_cli.robots.arm import ArmError, Pose, SafetyLimits, WorkspaceError
from pfea_cli.sim.sim_arm import down_orientation
from pfea_cli.sim.urdf_combine import combined_urdf
from pfea_cli.sim.world import World

TARGETS = [
    (0.40, 0.00, 0.10, 0.0),
    (0.60, 0.30, 0.05, 0.3),
    (0.70, -0.30, 0.20, -1.2),
    (0.35, -0.20, 0.02, 1.5),
    (0.50, 0.20, 0.40, 2.5),
]


@pytest.fixture(scope="module")
def world() -> Iterator[World]:
    w = World(Config())  # an empty table: nothing for the arm to bump into
    yield w
    w.close()


def tool_axes(world: World) -> np.ndarray:
    st = p.getLinkState(world.arm.body, world.arm.tcp_link, physicsClientId=world.cid)
    return np.array(p.getMatrixFromQuaternion(st[5])).reshape(3, 3)


# ---------------------------------------------------------------- IK and motion


@pytest.mark.parametrize("target", TARGETS)
def test_ik_reaches_targets_within_a_millimetre(world: World, target) -> None:
    x, y, z, yaw = target
    q, err = world.arm.kin.solve(world.arm.q(), np.array([x, y, z]), down_orientation(yaw), 0.001)
    assert err < 0.001
    reached = world.arm.kin.tcp_position(q)  # an independent forward-kinematics check
    assert np.linalg.norm(reached - (x, y, z)) < 0.001


@pytest.mark.parametrize("target", TARGETS)
def test_move_to_ends_at_the_target_pointing_down(world: World, target) -> None:
    x, y, z, yaw = target
    sent = world.arm.move_to(Pose(x, y, z, yaw))
    assert sent == Pose(x, y, z, yaw)
    got = world.arm.tool_pose()
    # The physical arm tracks the IK solution with stiff position control.
    assert math.dist(got.xyz, (x, y, z)) < 0.002
    assert math.cos(got.yaw - yaw) > math.cos(0.01)
    assert tool_axes(world)[:, 2] == pytest.approx([0, 0, -1], abs=0.01)


@pytest.fixture(scope="module")
def wide_world() -> Iterator[World]:
    """A workspace wider than the UR5e's reach, so reach (not the box) refuses targets."""
    w = World(replace(Config(), "arm", workspace_max=(2.0, 2.0, 2.0)))
    yield w
    w.close()


def test_unreachable_target_inside_the_workspace_is_an_arm_error(wide_world: World) -> None:
    with pytest.raises(ArmError, match="out of the arm's reach"):
        wide_world.arm.move_to(Pose(1.5, 0.0, 0.2))
    wide_world.arm.home()


def test_unreachable_target_is_refused_before_moving(wide_world: World) -> None:
    wide_world.arm.home()
    q0 = wide_world.arm.q()
    with pytest.raises(ArmError):
        wide_world.arm.move_to(Pose(1.5, 0.0, 0.2))
    np.testing.assert_allclose(wide_world.arm.q(), q0, atol=1e-3)


# ---------------------------------------------------------------- workspace limits


@pytest.mark.parametrize(
    "target", [Pose(0.05, 0.0, 0.2), Pose(0.5, 0.6, 0.2), Pose(0.5, 0.0, -0.01), Pose(0.9, 0, 0.7)]
)
def test_target_outside_the_workspace_is_refused_and_the_arm_stays(world: World, target) -> None:
    world.arm.home()
    q0, steps0 = world.arm.q(), world.steps
    with pytest.raises(WorkspaceError, match="outside the workspace"):
        world.arm.move_to(target)
    assert world.steps == steps0  # not a single physics step: nothing was executed
    np.testing.assert_allclose(world.arm.q(), q0, atol=1e-9)


def test_clip_to_workspace_moves_to_the_clipped_target() -> None:
    cfg = replace(Config(), "arm", clip_to_workspace=True)
    with World(cfg) as w:
        sent = w.arm.move_to(Pose(0.5, 0.6, -0.05, 0.0))
        assert sent.xyz == pytest.approx((0.5, 0.45, 0.0))
        assert math.dist(w.arm.tool_pose().xyz, sent.xyz) < 0.002


def test_safety_limits_clip_refuse_and_cap_speed() -> None:
    refuse = SafetyLimits(ArmSettings())
    with pytest.raises(WorkspaceError, match=r"workspace_min/max"):
        refuse.apply(Pose(1.0, 0.0, 0.1), None)
    pose, v = refuse.apply(Pose(0.5, 0.0, 0.1, 3 * math.pi), 9.0)
    assert v == ArmSettings().max_speed
    assert pose.yaw == pytest.approx(math.pi)  # wrapped to (-pi, pi]
    assert refuse.apply(Pose(0.5, 0.0, 0.1), 0.1)[1] == 0.1
    clip = SafetyLimits(ArmSettings(clip_to_workspace=True))
    pose, _ = clip.apply(Pose(-1.0, 5.0, 0.3), None)
    assert pose.xyz == (0.15, 0.45, 0.3)
    edge = (0.85, -0.45, 0.6)
    assert refuse.apply(Pose(*edge), None)[0].xyz == edge  # the boundary itself is allowed


# ---------------------------------------------------------------- the 2F-85 linkage


def urdf_mimics() -> dict[str, tuple[str, float]]:
    root = ET.parse(combined_urdf()).getroot()
    out = {}
    for joint in root.iter("joint"):
        m = joint.find("mimic")
        if m is not None:
            out[joint.get("name")] = (m.get("joint"), float(m.get("multiplier", "1")))
    return out


def test_the_linkage_closes_and_mimic_joints_track_the_driver(world: World) -> None:
    arm = world.arm
    mimics = urdf_mimics()
    assert len(mimics) == 5 and {d for d, _ in mimics.values()} == {"gripper_finger_joint"}
    joint = {
        p.getJointInfo(arm.body, j, physicsClientId=world.cid)[1].decode(): j
        for j in range(p.getNumJoints(arm.body, physicsClientId=world.cid))
    }
    links = arm.links

    def angle(name: str) -> float:
        return p.getJointState(arm.body, joint[name], physicsClientId=world.cid)[0]

    def pad_gap() -> float:
        a, b = (
            p.getLinkState(
                arm.body, links[f"gripper_{s}_inner_finger_pad"], physicsClientId=world.cid
            )[0]
            for s in ("left", "right")
        )
        return math.dist(a, b)

    arm.move_to(Pose(0.5, 0.0, 0.3))  # in free air
    arm.open_gripper()
    open_gap = pad_gap()
    assert arm.close_gripper() is False  # nothing between the fingers
    driver = angle("gripper_finger_joint")
    assert driver > 0.7  # closed (0.79 rad is fully closed)
    for name, (_, mult) in mimics.items():
        assert angle(name) == pytest.approx(mult * driver, abs=0.01), name
    assert pad_gap() < open_gap - 0.07  # the pads really came together (~85 mm stroke)
    arm.open_gripper()
    for _ in range(60):
        world.step()
    assert angle("gripper_finger_joint") < 0.02
    for name, (_, mult) in mimics.items():
        assert angle(name) == pytest.approx(mult * angle("gripper_finger_joint"), abs=0.01), name
    assert pad_gap() == pytest.approx(open_gap, abs=0.003)
