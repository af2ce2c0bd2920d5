"""Long things go into a box lengthwise, ends clear of the walls (skills/packing.py)."""

from __future__ import annotations

import math

import pytest

from pfea_cli.messages import ObjectView, Observation
from pfea_cli.skills.packing import lengthwise


def _box(yaw: float) -> ObjectView:
    c, s = math.cos(yaw), math.sin(yaw)
    hx, hy = 0.14, 0.11  # the long side along `yaw`
    corners = [(0.5 + c * x - s * y, 0.0 + s * x + c * y) for x, y in
               ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))]  # fmt: skip
    xs, ys = [p[0] for p in corners], [p[1] for p in corners]
    return ObjectView("box", "box", "box", "brown", (0.5, 0.0, 0.035), (min(xs), min(ys), 0.0),
                      (max(xs), max(ys), 0.07), yaw=yaw, attributes={"footprint": corners,
                      "container": True})  # fmt: skip


def _wrench(yaw: float) -> ObjectView:
    return ObjectView("wrench", "wrench", "tool", "gray", (0.3, 0.3, 0.01), (0.2, 0.25, 0.0),
                      (0.4, 0.35, 0.02), yaw=yaw, attributes={"size_m": 0.19})  # fmt: skip


def test_a_long_tool_is_turned_along_the_box_and_kept_off_its_walls() -> None:
    for box_yaw in (0.0, 0.6, 1.4):
        box = _box(box_yaw)
        tool_yaw = 0.3 + math.pi / 2  # the grasp closes across the wrench, which lies along 0.3
        x, y, yaw = lengthwise(box, _wrench(0.3), tool_yaw, Observation((box,)), 0.015)
        lies = yaw - math.pi / 2  # the wrench's axis after the turn
        assert abs(math.sin(lies - box_yaw)) < 0.06  # along the long side (either way round)
        # both ends inside the walls: the centre at most 14 - 1.5 - 9.5 cm from the middle
        along = (x - 0.5) * math.cos(box_yaw) + y * math.sin(box_yaw)
        assert abs(along) <= 0.14 - 0.015 - 0.095 + 1e-6


def test_round_containers_and_short_things_keep_the_usual_spot() -> None:
    box = _box(0.0)
    bowl_pts = [(0.5 + 0.1 * math.cos(a), 0.1 * math.sin(a)) for a in
                [k * math.pi / 12 for k in range(24)]]  # fmt: skip
    bowl = ObjectView("bowl", "bowl", "bowl", "red", (0.5, 0.0, 0.03), (0.4, -0.1, 0.0),
                      (0.6, 0.1, 0.06), attributes={"footprint": bowl_pts})  # fmt: skip
    assert lengthwise(bowl, _wrench(0.3), 1.0, Observation((bowl,)), 0.015) is None
    cube = ObjectView("cube", "cube", "block", "red", (0.3, 0.3, 0.02), (0.28, 0.28, 0.0),
                      (0.32, 0.32, 0.04), attributes={"size_m": 0.04})  # fmt: skip
    assert lengthwise(box, cube, 1.0, Observation((box,)), 0.015) is None


@pytest.mark.parametrize("taken_y", [-0.08, 0.08])
def test_a_head_to_one_side_is_kept_off_the_wall_too(taken_y) -> None:
    """A hammer's outline as the camera sees it: the grasp point on the handle, the head and
    claw 6 cm to one side of it. Its estimated 2.5 cm half-width let the head hang over the wall."""
    box = _box(0.0)
    handle = [(-0.013, -0.075), (0.013, -0.075), (0.013, 0.075), (-0.013, 0.075)]
    head = [(-0.0375, 0.07), (0.06, 0.07), (0.06, 0.1), (-0.0375, 0.1)]
    local = handle + head  # the hammer lies along y: yaw pi/2 is its long axis
    outline = [(0.3 + x, 0.3 + y) for x, y in local]
    hammer = ObjectView("claw_hammer", "claw hammer", "tool", "red", (0.3, 0.3, 0.015),
                        (0.26, 0.225, 0.0), (0.36, 0.4, 0.03), yaw=math.pi / 2,
                        attributes={"size_m": 0.19, "outline": outline})  # fmt: skip
    tool_yaw = math.pi  # closes across the handle
    block = ObjectView("square_block", "square block", "block", "red", (0.5, taken_y, 0.02),
                       (0.48, taken_y - 0.02, 0.0), (0.52, taken_y + 0.02, 0.04))  # fmt: skip
    x, y, yaw = lengthwise(box, hammer, tool_yaw, Observation((box, block)), 0.015)
    turn = yaw - tool_yaw
    c, s = math.cos(turn), math.sin(turn)
    for px, py in outline:  # where each outline point lands once set down at (x, y)
        dx, dy = px - 0.3, py - 0.3
        wx, wy = x + c * dx - s * dy, y + s * dx + c * dy
        assert abs(wx - 0.5) <= 0.14 - 0.015 + 1e-6 and abs(wy) <= 0.11 - 0.015 + 1e-6
