"""JAKA protocol: framing of split/merged replies and unit conversion (the loopback request/reply
half is tests/integration/test_jaka_connection.py)."""

from __future__ import annotations

import json
import math

import pytest

from pfea_cli.robots.arm import Pose
from pfea_cli.robots.jaka_protocol import (
    JakaProtocolError,
    JsonStream,
    cart_to_pose,
    joints_to_deg,
    joints_to_rad,
    m_to_mm,
    pose_to_cart,
    rotation_from_rpy_deg,
)

# --- framing -------------------------------------------------------------------------------


def test_one_reply_split_byte_by_byte() -> None:
    raw = json.dumps(
        {"cmdName": "get_tcp_pos", "errorCode": "0", "tcp_pos": [1.5, 2, 3, 180, 0, 9]}
    )
    stream = JsonStream()
    out = []
    for b in raw.encode():
        out += stream.feed(bytes([b]))
    assert out == [json.loads(raw)]
    assert stream.pending == 0


def test_several_replies_in_one_read_and_a_partial_tail() -> None:
    a = {"cmdName": "power_on", "errorCode": "0", "errorMsg": ""}
    b = {"cmdName": "enable_robot", "errorCode": "0", "errorMsg": ""}
    c = json.dumps({"cmdName": "get_data", "errorCode": "0"}).encode()
    stream = JsonStream()
    got = stream.feed(json.dumps(a).encode() + b"\n" + json.dumps(b).encode() + c[:7])
    assert got == [a, b]
    assert stream.feed(c[7:]) == [{"cmdName": "get_data", "errorCode": "0"}]


def test_braces_and_quotes_inside_strings_are_not_structure() -> None:
    msg = {"cmdName": "x", "errorCode": "1", "errorMsg": 'bad } { "quoted" \\ ok', "d": {"n": [1]}}
    raw = json.dumps(msg).encode()
    stream = JsonStream()
    assert stream.feed(raw[:20]) == []
    assert stream.feed(raw[20:]) == [msg]


def test_utf8_character_split_across_reads() -> None:
    raw = json.dumps({"errorMsg": "机械臂未上电"}, ensure_ascii=False).encode()
    cut = raw.index("臂".encode()) + 1  # inside the 3-byte character
    stream = JsonStream()
    assert stream.feed(raw[:cut]) == []
    assert stream.feed(raw[cut:]) == [{"errorMsg": "机械臂未上电"}]


def test_garbage_and_oversized_objects_are_errors() -> None:
    with pytest.raises(JakaProtocolError, match="expected a JSON object"):
        JsonStream().feed(b"OK\n")
    with pytest.raises(JakaProtocolError, match="longer than"):
        JsonStream(max_bytes=64).feed(b'{"a": "' + b"x" * 100)
    with pytest.raises(JakaProtocolError, match="malformed"):
        JsonStream().feed(b'{"a": nope}')


# --- units ---------------------------------------------------------------------------------


def test_pose_to_cart_is_mm_and_degrees_tool_down() -> None:
    cart = pose_to_cart(Pose(0.4, -0.1, 0.25, math.pi / 2))
    assert cart == pytest.approx([400.0, -100.0, 250.0, 180.0, 0.0, 90.0])
    assert pose_to_cart(Pose(0, 0, 0, 0.1), yaw_offset_deg=-45.0)[5] == pytest.approx(
        math.degrees(0.1) - 45.0
    )
    assert m_to_mm(0.5) == 500.0


def test_rx180_points_the_tool_down_and_rz_is_the_world_yaw() -> None:
    r = rotation_from_rpy_deg(180.0, 0.0, 30.0)
    tool_z = [r[i][2] for i in range(3)]
    tool_x = [r[i][0] for i in range(3)]
    assert tool_z == pytest.approx([0.0, 0.0, -1.0], abs=1e-12)
    assert math.degrees(math.atan2(tool_x[1], tool_x[0])) == pytest.approx(30.0)


@pytest.mark.parametrize("yaw", [0.0, 0.7, -2.5, math.pi - 1e-3])
def test_cart_round_trip(yaw: float) -> None:
    pose = Pose(0.31, 0.02, 0.12, yaw)
    back = cart_to_pose(pose_to_cart(pose, 12.0), 12.0)
    assert back.xyz == pytest.approx(pose.xyz)
    assert back.yaw == pytest.approx(yaw)


def test_joint_units() -> None:
    assert joints_to_deg([math.pi, -math.pi / 2]) == pytest.approx([180.0, -90.0])
    assert joints_to_rad([90.0, 45.0]) == pytest.approx((math.pi / 2, math.pi / 4))
