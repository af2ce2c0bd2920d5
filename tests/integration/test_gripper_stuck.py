"""Something hanging on the open gripper is noticed, not carried around silently."""

from __future__ import annotations

import numpy as np
import pybullet as p

from pfea_cli.config import Config
from pfea_cli.rigs.sim_rig import make_rig
from pfea_cli.skills.vlamove import STUCK


def test_an_object_wedged_in_the_open_fingers_is_reported():
    with make_rig(Config(), 10, 0) as rig:
        arm, world = rig.world.arm, rig.world
        assert not arm.holding()
        # Wedge the apple between the open fingers and keep it there.
        tcp = np.array(p.getLinkState(arm.body, arm.tcp_link, physicsClientId=world.cid)[4])
        pad_link = arm.links["gripper_left_inner_finger_pad"]
        pad = np.array(p.getLinkState(arm.body, pad_link, physicsClientId=world.cid)[4])
        towards = (tcp - pad) / np.linalg.norm(tcp - pad)
        apple = world.bodies["apple"]
        centre = (pad + 0.026 * towards).tolist()  # overlapping the left pad a little
        p.resetBasePositionAndOrientation(apple, centre, (0, 0, 0, 1), physicsClientId=world.cid)
        rel = (np.array(centre) - tcp).tolist()
        p.createConstraint(
            arm.body,
            arm.tcp_link,
            apple,
            -1,
            p.JOINT_FIXED,
            (0, 0, 0),
            rel,
            (0, 0, 0),
            physicsClientId=world.cid,
        )
        for _ in range(20):
            world.step()
        assert arm.holding()
        result = rig.skills.pick("banana")
        assert not result.ok and result.message == STUCK
