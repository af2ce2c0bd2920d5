"""SimArm's tilted moves, the sim twin of a perceived scene, and the calibration flow through
JakaArm over the JAKA emulator backed by the simulator (`pfea run --arm jaka` end to end is
tests/e2e/test_real_arm.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pfea_cli.config import Config, JakaSettings
from pfea_cli.emulator.jaka_emulator import JakaEmulator
from pfea_cli.emulator.jaka_sim_backend import SimBackedArm
from pfea_cli.robots.arm import ArmError, Pose
from pfea_cli.sim.world import World


def test_sim_arm_moves_tilted_and_refuses_steep_tilts() -> None:
    with World(Config()) as world:
        arm = world.arm
        arm.move_tilted(Pose(0.45, 0.0, 0.3), 15.0, -10.0)
        z = np.asarray(arm.tool_matrix())[:3, 2]  # tool z: straight down when untilted
        assert math.degrees(math.acos(-z[2])) == pytest.approx(math.hypot(15, 10), abs=1.5)
        with pytest.raises(ArmError, match="tilt beyond"):
            arm.move_tilted(Pose(0.45, 0.0, 0.3), 35.0, 0.0)


def test_twin_rebuilds_the_perceived_scene_and_proxies_unknown_objects() -> None:
    from dataclasses import replace as dc_replace

    from pfea_cli.messages import Observation
    from pfea_cli.rigs.dry_run import twin_world
    from pfea_cli.rigs.sim_rig import make_rig

    with make_rig(Config(), 11, 2) as rig:
        seen = rig.detector.observe()
    stapler = next(v for v in seen.objects if v.name == "stapler")
    odd = dc_replace(stapler, name="yellow_object_1", label="yellow object", category="object")
    others = tuple(v for v in seen.objects if v.name != "stapler")
    world, proxies = twin_world(Config(), Observation(objects=(*others, odd)))
    with world:
        assert proxies == ["yellow object"]
        twin = {v.name: v for v in world.true_views()}
        for v in others:
            assert math.dist(twin[v.name].position[:2], v.position[:2]) < 0.02, v.name
        assert twin["yellow_object_1"].label == "yellow object"
        assert math.dist(twin["yellow_object_1"].position[:2], stapler.position[:2]) < 0.02


def test_calibration_flow_through_the_jaka_protocol_recovers_the_camera() -> None:
    """The real-arm calibration path (JakaArm.move_tilted / tool_matrix over TCP) on the
    emulator backed by the simulator, the board held by the simulated gripper."""
    from pfea_cli.perception.handeye import BoardSpec
    from pfea_cli.rigs import calibrate as cal
    from pfea_cli.robots.jaka import JakaArm
    from pfea_cli.sim.board import HeldBoard

    cfg = Config()
    world = World(cfg)
    backend = SimBackedArm(world, cfg.jaka, None)
    try:
        with JakaEmulator(command_port=0, state_port=-1, arm=backend) as emu:
            board = HeldBoard(world, BoardSpec())

            def capture() -> np.ndarray:
                with backend.sim_lock:
                    return board.capture()

            jaka = JakaSettings(
                host="127.0.0.1", command_port=emu.command_port, poll_interval_s=0.01
            )
            with JakaArm(cfg.arm, jaka) as arm:
                run = cal.collect(arm, capture, world.camera.intrinsics, BoardSpec(), cal.poses())
            tilted = [r for r in emu.requests if r.get("cmdName") == "moveL"]
            assert any(abs(r["cartPosition"][4]) > 10 for r in tilted)  # ry: really tilted
        mm, deg = cal.pose_error(run.result.transform, world.camera.cam_to_world)
        assert run.detected >= 12 and mm < 5.0 and deg < 1.0
    finally:
        backend.halt()
        world.close()
