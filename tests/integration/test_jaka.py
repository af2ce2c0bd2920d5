"""JakaArm against the loopback emulator: every command, limits, units, and each fault."""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Iterator

import pytest

from pfea_cli.config import ArmSettings, Config, JakaSettings
from pfea_cli.emulator.jaka_emulated_arm import fake_cart, fake_joints
from pfea_cli.emulator.jaka_emulator import Fault, JakaEmulator
from pfea_cli.robots.arm import ArmError, Pose, WorkspaceError
from pfea_cli.robots.jaka import JakaArm


@pytest.fixture
def emu() -> Iterator[JakaEmulator]:
    with JakaEmulator(command_port=0, state_port=0, speed_scale=4.0) as e:
        yield e


def make_arm(emu: JakaEmulator, **changes) -> JakaArm:
    fields = dict(timeout_s=1.0, move_timeout_s=5.0, poll_interval_s=0.01, gripper_settle_s=0.0)
    fields.update(changes)
    jaka = JakaSettings(host="127.0.0.1", command_port=emu.command_port, **fields)
    return JakaArm(ArmSettings(), jaka)


def sent(emu: JakaEmulator, name: str) -> list[dict]:
    return [r for r in emu.requests if r.get("cmdName") == name]


def test_connect_powers_on_and_enables(emu: JakaEmulator) -> None:
    arm = make_arm(emu)
    arm.connect()
    names = [r["cmdName"] for r in emu.requests]
    assert names[:5] == [
        "get_data",
        "get_robot_state",
        "power_on",
        "get_robot_state",
        "enable_robot",
    ]
    assert emu.arm.powered and emu.arm.enabled
    arm.connect()  # already up: no second power_on
    assert len(sent(emu, "power_on")) == 1
    arm.disconnect()
    assert [r["cmdName"] for r in emu.requests][-2:] == ["disable_robot", "quit"]
    assert not emu.arm.enabled and not arm.connected


def test_move_l_sends_mm_degrees_and_mm_per_s(emu: JakaEmulator) -> None:
    with make_arm(emu) as arm:
        done = arm.move_to(Pose(0.45, -0.1, 0.2, math.radians(30)), speed=0.25)
        move = sent(emu, "moveL")[-1]
        assert move["relFlag"] == 0
        assert move["cartPosition"] == pytest.approx([450.0, -100.0, 200.0, 180.0, 0.0, 30.0])
        assert move["speed"] == pytest.approx(250.0)
        assert move["accel"] == pytest.approx(500.0)
        assert done == Pose(0.45, -0.1, 0.2, pytest.approx(math.radians(30)))
        here = arm.tool_pose()
        assert here.xyz == pytest.approx((0.45, -0.1, 0.2))
        assert here.yaw == pytest.approx(math.radians(30))
        assert len(sent(emu, "get_data")) > 2  # it polled until inpos
        assert emu.arm.inpos(time.monotonic())


def test_speed_is_clipped_to_the_arm_limit(emu: JakaEmulator) -> None:
    with make_arm(emu) as arm:
        arm.move_to(Pose(0.35, 0.0, 0.3), speed=9.0)
        limit_mm_s = 1000.0 * Config().arm.max_speed
        assert sent(emu, "moveL")[-1]["speed"] == pytest.approx(limit_mm_s)


def test_move_takes_time_proportional_to_distance(emu: JakaEmulator) -> None:
    with make_arm(emu) as arm:
        t0 = time.monotonic()
        arm.move_to(Pose(0.3, 0.0, 0.25), speed=0.5)  # 0.2 m at 0.5 m/s, emulator 4x: 0.1 s
        assert 0.08 < time.monotonic() - t0 < 3.0


def test_workspace_refused_before_anything_is_sent(emu: JakaEmulator) -> None:
    with make_arm(emu) as arm:
        before = len(emu.requests)
        with pytest.raises(WorkspaceError, match="outside the workspace"):
            arm.move_to(Pose(1.5, 0.0, 0.2))
        assert len(emu.requests) == before


def test_unconnected_arm_refuses_out_of_workspace_without_connecting(emu: JakaEmulator) -> None:
    arm = make_arm(emu)
    with pytest.raises(WorkspaceError):
        arm.move_to(Pose(0.3, 0.0, -0.5))
    assert len(emu.requests) == 0 and not arm.connected


def test_home_and_joint_motion_via_kine_inverse(emu: JakaEmulator) -> None:
    with make_arm(emu, motion="joint") as arm:
        arm.move_to(Pose(0.5, 0.2, 0.15, 0.3))
        inv = sent(emu, "kine_inverse")[-1]
        assert inv["cartPosition"] == pytest.approx(
            [500.0, 200.0, 150.0, 180.0, 0.0, math.degrees(0.3)]
        )
        assert len(inv["jointPosition"]) == 6
        jm = sent(emu, "joint_move")[-1]
        assert jm["jointPosition"] == pytest.approx(fake_joints(inv["cartPosition"]))
        assert jm["speed"] == pytest.approx(math.degrees(3.0))  # max_joint_speed rad/s -> deg/s
        assert arm.tool_pose().xyz == pytest.approx((0.5, 0.2, 0.15))
        arm.home()
        assert arm.tool_pose().xyz == pytest.approx((0.3, 0.0, 0.45))
        joints = arm.joint_positions()
        assert fake_cart([math.degrees(j) for j in joints])[:3] == pytest.approx(
            [300.0, 0.0, 450.0]
        )


def test_gripper_drives_the_configured_tool_output(emu: JakaEmulator) -> None:
    with make_arm(emu, gripper_output_index=2, gripper_close_value=0) as arm:
        assert arm.close_gripper() is True  # no sensor: a close counts as a grasp
        assert sent(emu, "set_digital_output")[-1] == {
            "cmdName": "set_digital_output",
            "type": 1,
            "index": 2,
            "value": 0,
        }
        assert arm.holding()
        arm.open_gripper()
        assert emu.arm.tool_dout[2] == 1 and not arm.holding()


def test_gripper_sensor_input(emu: JakaEmulator) -> None:
    with make_arm(emu, gripper_sense_input=3) as arm:
        assert arm.close_gripper() is False
        emu.arm.tool_din[3] = 1
        assert arm.close_gripper() is True and arm.holding()
        emu.arm.tool_din[3] = 0  # the object slipped out
        assert not arm.holding()


@pytest.mark.parametrize("split, merge", [(16, False), (0, True), (7, True)])
def test_split_and_merged_replies(split: int, merge: bool) -> None:
    with JakaEmulator(
        command_port=0, state_port=-1, split_replies=split, merge_replies=merge, speed_scale=4.0
    ) as emu:
        with make_arm(emu) as arm:
            arm.move_to(Pose(0.4, 0.05, 0.3, 0.2))
            assert arm.tool_pose().xyz == pytest.approx((0.4, 0.05, 0.3))
            assert arm.close_gripper()


def test_error_reply_stops_and_reconnects(emu: JakaEmulator) -> None:
    with make_arm(emu) as arm:
        emu.inject(Fault("error", "moveL", message="call moveL failed"))
        with pytest.raises(ArmError, match="errorCode 2: call moveL failed"):
            arm.move_to(Pose(0.4, 0.0, 0.3))
        assert sent(emu, "stop_program") and not arm.connected
        arm.move_to(Pose(0.4, 0.0, 0.3))  # reconnects
        assert arm.tool_pose().xyz == pytest.approx((0.4, 0.0, 0.3))


def test_unreachable_target_is_a_controller_error(emu: JakaEmulator) -> None:
    emu.arm.reach_mm = 400.0
    with make_arm(emu) as arm:
        with pytest.raises(ArmError, match="call moveL failed"):
            arm.move_to(Pose(0.8, 0.3, 0.3))


def test_protective_stop_mid_move(emu: JakaEmulator) -> None:
    with make_arm(emu) as arm:
        emu.inject(Fault("protective_stop", seconds=0.1))
        with pytest.raises(ArmError, match=r"protective stop .* at \(0\.") as info:
            arm.move_to(Pose(0.7, 0.3, 0.1), speed=0.2)
        assert "\n" not in str(info.value)
        stopped = arm.tool_pose().xyz  # reconnects, clears the stop
        assert stopped != pytest.approx((0.7, 0.3, 0.1))
        assert sent(emu, "clear_error") and not emu.arm.protective_stop
        arm.move_to(Pose(0.7, 0.3, 0.1))
        assert arm.tool_pose().xyz == pytest.approx((0.7, 0.3, 0.1))


def test_protective_stop_is_kept_when_not_allowed_to_clear(emu: JakaEmulator) -> None:
    emu.arm.powered = emu.arm.enabled = True
    emu.arm.protective_stop = True
    arm = make_arm(emu, clear_protective_stop_on_connect=False)
    with pytest.raises(ArmError, match="clear_protective_stop_on_connect"):
        arm.connect()
    assert not arm.connected


def test_emergency_stop_blocks_connect(emu: JakaEmulator) -> None:
    emu.arm.emergency_stop = True
    with pytest.raises(ArmError, match="emergency stop is pressed"):
        make_arm(emu).connect()


def test_dropped_connection_then_reconnect(emu: JakaEmulator) -> None:
    with make_arm(emu) as arm:
        emu.inject(Fault("drop", "get_tcp_pos"))
        with pytest.raises(ArmError, match="closed the connection.*reconnects on the next command"):
            arm.tool_pose()
        assert not arm.connected
        assert arm.tool_pose().xyz == pytest.approx((0.3, 0.0, 0.45))
        assert arm.connected


def test_reply_timeout(emu: JakaEmulator) -> None:
    with make_arm(emu, timeout_s=0.2) as arm:
        emu.inject(Fault("delay", "get_data", seconds=0.5))
        with pytest.raises(ArmError, match="no reply to get_data .* within 0.2 s"):
            arm.move_to(Pose(0.4, 0.0, 0.3))
        assert not arm.connected
        arm.move_to(Pose(0.4, 0.0, 0.3))
        assert arm.tool_pose().xyz == pytest.approx((0.4, 0.0, 0.3))


def test_move_timeout_stops_the_arm(emu: JakaEmulator) -> None:
    with make_arm(emu, move_timeout_s=0.1) as arm:
        with pytest.raises(ArmError, match="did not arrive within 0.1 s"):
            arm.move_to(Pose(0.8, 0.4, 0.05), speed=0.05)
        assert sent(emu, "stop_program")


def test_stop_from_another_thread_halts_the_move(emu: JakaEmulator) -> None:
    with make_arm(emu, stop_disables=True) as arm:
        timer = threading.Timer(0.1, arm.stop)
        timer.start()
        with pytest.raises(ArmError, match="stopped by request"):
            arm.move_to(Pose(0.8, 0.4, 0.05), speed=0.05)
        timer.join()
        assert sent(emu, "stop_program") and sent(emu, "disable_robot")
        here = arm.tool_pose()  # reconnects and re-enables
        assert here.distance(Pose(0.8, 0.4, 0.05)) > 0.05
        assert emu.arm.enabled


def test_connection_refused_is_one_line() -> None:
    with JakaEmulator(command_port=0, state_port=-1) as emu:
        port = emu.command_port
    arm = JakaArm(ArmSettings(), JakaSettings(host="127.0.0.1", command_port=port))
    with pytest.raises(ArmError, match="cannot connect .* check the cable/IP") as info:
        arm.tool_pose()
    assert "\n" not in str(info.value)


def test_emulator_refuses_non_loopback_hosts() -> None:
    with pytest.raises(ValueError, match="loopback"):
        JakaEmulator("0.0.0.0", 0, -1)


def test_state_port_streams_get_data_fields(emu: JakaEmulator) -> None:
    import socket

    from pfea_cli.robots.jaka_protocol import JsonStream

    with socket.create_connection(("127.0.0.1", emu.state_port), timeout=2) as s:
        stream, got = JsonStream(), []
        while not got:
            got = stream.feed(s.recv(65536))
    assert {"len", "actual_position", "inpos", "protective_stop"} <= set(got[0])


def test_tilted_calibration_pose_and_tool_matrix(emu: JakaEmulator) -> None:
    with make_arm(emu) as arm:
        arm.move_tilted(Pose(0.4, 0.0, 0.3, 0.0), 20.0, -10.0)
        assert sent(emu, "moveL")[-1]["cartPosition"] == pytest.approx(
            [400.0, 0.0, 300.0, -160.0, -10.0, 0.0]
        )
        T = arm.tool_matrix()
        assert [T[0][3], T[1][3], T[2][3]] == pytest.approx([0.4, 0.0, 0.3])
        assert T[2][2] == pytest.approx(-math.cos(math.radians(20)) * math.cos(math.radians(10)))
        with pytest.raises(ArmError, match="tilt beyond 30"):
            arm.move_tilted(Pose(0.4, 0.0, 0.3), 45.0, 0.0)
        with pytest.raises(WorkspaceError):
            arm.move_tilted(Pose(0.4, 0.0, -0.3), 10.0, 0.0)


def test_emergency_stop_mid_move_and_power_off(emu: JakaEmulator) -> None:
    with make_arm(emu) as arm:
        timer = threading.Timer(0.05, lambda: setattr(emu.arm, "emergency_stop", True))
        timer.start()
        with pytest.raises(ArmError, match="emergency stop pressed during the move"):
            arm.move_to(Pose(0.8, 0.4, 0.05), speed=0.05)
        timer.join()
        emu.arm.emergency_stop = False
        arm.power_off()
        assert [r["cmdName"] for r in emu.requests][-2:] == ["disable_robot", "power_off"]
        assert not emu.arm.powered
