"""Issue 12's goal vocabulary on hand-built states: unmoved, near, left_of / right_of /
in_front_of / behind (as the user sees the table), count, stack top, lists of containers,
positional / size / nearest selectors resolved on the starting layout, and clear GoalErrors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pfea_cli.knowledge.geometry import (
    DEFAULT_VIEW,
    View,
    polygon_gap,
    view_from_cam_to_world,
)
from pfea_cli.knowledge.goals import GoalError, check, holds, select
from pfea_cli.messages import ObjectView
from pfea_cli.perception.camera import look_at


def box(name, x, y, z0=0.0, size=0.04, category="block", height=None, **attrs) -> ObjectView:
    """An upright box of footprint side `size` whose bottom is at z0."""
    h, top = size / 2, z0 + (size if height is None else height)
    return ObjectView(
        name, name.replace("_", " "), category, "red", (x, y, (z0 + top) / 2), (x - h, y - h, z0),
        (x + h, y + h, top), attributes={"container": False, **attrs},
    )  # fmt: skip


def plate(name, x, y, radius=0.1) -> ObjectView:
    fp = [(x + radius * math.cos(a), y + radius * math.sin(a))
          for a in np.linspace(0, 2 * math.pi, 24, endpoint=False)]  # fmt: skip
    return ObjectView(
        name, name, "plate", "white", (x, y, 0.006), (x - radius, y - radius, 0.0),
        (x + radius, y + radius, 0.012), attributes={"container": True, "footprint": fp},
    )  # fmt: skip


CUP = box("cup", 0.5, 0.0)  # footprint half-extent 0.02 in every axis direction


def rel(pred, objects, reference):
    return {"pred": pred, "objects": objects, "reference": reference}


# ---------------------------------------------------------------- the view


def test_default_view_is_the_default_cameras() -> None:
    """Config's camera: eye (0.95, 0, 0.95) -> (0.5, 0, 0), up (-1, 0, 0)."""
    T = look_at(np.array([0.95, 0, 0.95]), np.array([0.5, 0, 0]), np.array([-1.0, 0, 0]))
    v = view_from_cam_to_world(T.tolist())
    assert v.right == pytest.approx(DEFAULT_VIEW.right) == (0.0, 1.0)
    assert v.front == pytest.approx(DEFAULT_VIEW.front) == (1.0, 0.0)
    assert DEFAULT_VIEW.direction("left") == (-0.0, -1.0)
    assert DEFAULT_VIEW.direction("behind") == (-1.0, -0.0)


def test_view_of_other_cameras() -> None:
    # From the robot's side, looking along +x: the user's right is the world's -y.
    T = look_at(np.array([0.0, 0, 0.8]), np.array([0.5, 0, 0]), np.array([0, 0, 1.0]))
    v = view_from_cam_to_world(T)
    assert v.front == pytest.approx((-1.0, 0.0)) and v.right == pytest.approx((0.0, -1.0))
    # Straight down, image x along world -x (rolled): front is where the image bottom is.
    down = np.array([[-1.0, 0, 0, 0.5], [0, 1.0, 0, 0], [0, 0, -1.0, 1.0], [0, 0, 0, 1]])
    v = view_from_cam_to_world(down)
    assert v.right == pytest.approx((-1.0, 0.0)) and v.front == pytest.approx((0.0, 1.0))
    with pytest.raises(ValueError, match="front from back"):
        view_from_cam_to_world([[1, 0, 0], [0, 0, 0], [0, 0, -1]])


# ---------------------------------------------------------------- near


def test_polygon_gap() -> None:
    sq = [(0, 0), (1, 0), (1, 1), (0, 1)]
    assert polygon_gap(sq, [(2, 0), (3, 0), (3, 1), (2, 1)]) == pytest.approx(1.0)
    assert polygon_gap(sq, [(0.5, 0.5), (3, 0.5), (3, 3)]) == 0.0  # overlapping
    crossing = [(-1, 0.5), (2, 0.5), (2, 0.6), (-1, 0.6)]  # no vertex inside the other
    assert polygon_gap(sq, crossing) == 0.0
    corner = [(2, 2), (3, 2), (3, 3)]
    assert polygon_gap(sq, corner) == pytest.approx(math.sqrt(2))


@pytest.mark.parametrize("gap, ok", [(0.0, True), (0.099, True), (0.101, False)])
def test_near_is_a_footprint_gap_of_at_most_ten_cm(gap, ok) -> None:
    apple = box("apple", 0.5 + 0.04 + gap, 0.0)
    assert holds([CUP, apple], [rel("near", "apple", "cup")]) is ok


def test_near_a_plate_counts_from_its_rim() -> None:
    p = plate("plate", 0.5, 0.0, radius=0.1)
    assert holds([p, box("apple", 0.5, 0.21)], [rel("near", "apple", "plate")])  # 9 cm off the rim
    assert not holds([p, box("apple", 0.5, 0.25)], [rel("near", "apple", "plate")])


def test_near_means_standing_on_the_table() -> None:
    p = plate("plate", 0.5, 0.3)
    goal = [rel("near", "apple", "cup")]
    assert holds([CUP, p, box("apple", 0.5, 0.1, z0=0.015)], goal)  # bottom within 2 cm
    lifted = check([CUP, p, box("apple", 0.5, 0.1, z0=0.025)], goal)
    assert lifted == ["the apple should stand on the table near the cup"]
    on_plate = [CUP, plate("plate", 0.5, 0.1), box("apple", 0.5, 0.1, z0=0.005)]
    assert not holds(on_plate, goal)  # touching the cup's neighbourhood, but on the plate


def test_near_any_of_several_references() -> None:
    state = [CUP, box("bowl", 0.9, 0.0), box("apple", 0.5, 0.3)]
    assert not holds(state, [rel("near", "apple", ["cup", "bowl"])])
    state[2] = box("apple", 0.8, 0.0)
    assert holds(state, [rel("near", "apple", ["cup", "bowl"])])


# ---------------------------------------------------------------- sides


@pytest.mark.parametrize(
    "pred, dx, dy",
    [("left_of", 0, -0.1), ("right_of", 0, 0.1), ("in_front_of", 0.1, 0), ("behind", -0.1, 0)],
)
def test_each_side_as_the_user_sees_it(pred, dx, dy) -> None:
    apple = box("apple", 0.5 + dx, dy)
    assert holds([CUP, apple], [rel(pred, "apple", "cup")])
    others = {"left_of", "right_of", "in_front_of", "behind"} - {pred}
    assert not any(holds([CUP, apple], [rel(p, "apple", "cup")]) for p in others)


@pytest.mark.parametrize(
    "x, y, ok",
    [
        (0.5, -0.051, True),  # 3.1 cm beyond the cup's half-extent (2 cm)
        (0.5, -0.049, False),  # 2.9 cm: too close to count as beside
        (0.5 + 0.099, -0.1, True),  # 44.7 degrees off the left direction
        (0.5 + 0.101, -0.1, False),  # 45.3 degrees
        (0.5, -0.34, True),
        (0.5, -0.36, False),  # more than 35 cm away
    ],
)
def test_left_of_borderlines(x, y, ok) -> None:
    assert holds([CUP, box("apple", x, y)], [rel("left_of", "apple", "cup")]) is ok


def test_sides_follow_the_view() -> None:
    apple = box("apple", 0.5, -0.1)
    from_robot = View(right=(0.0, -1.0), front=(-1.0, 0.0))  # a camera at the robot's side
    assert holds([CUP, apple], [rel("left_of", "apple", "cup")])
    assert holds([CUP, apple], [rel("right_of", "apple", "cup")], view=from_robot)


def test_a_wide_reference_needs_more_room() -> None:
    p = plate("plate", 0.5, 0.0, radius=0.1)
    assert not holds([p, box("apple", 0.5, -0.12)], [rel("left_of", "apple", "plate")])
    assert holds([p, box("apple", 0.5, -0.14)], [rel("left_of", "apple", "plate")])
    msg = check([p, box("apple", 0.5, -0.12)], [rel("left_of", "apple", "plate")])
    assert msg == ["the apple is not left of the plate (not far enough to that side)"]


# ---------------------------------------------------------------- unmoved


def test_unmoved_against_the_initial_state() -> None:
    initial = [CUP, box("apple", 0.4, 0.1)]
    goal = [{"pred": "unmoved", "objects": ["cup", "apple"]}]
    assert holds([CUP, box("apple", 0.4, 0.129)], goal, initial=initial)
    problems = check([CUP, box("apple", 0.4, 0.131)], goal, initial=initial)
    assert problems == ["the apple was moved (0.03 m) but should have stayed put"]
    assert check([CUP], goal, initial=initial) == [
        "I can't see the apple to tell it stayed put"
    ]  # out of view is not unmoved


def test_unmoved_from_the_clauses_own_positions() -> None:
    at = {"cup": [0.5, 0.0], "apple": [0.4, 0.1]}
    goal = [{"pred": "unmoved", "objects": ["cup", "apple"], "at": at}]
    assert holds([CUP, box("apple", 0.41, 0.1)], goal)
    assert not holds([CUP, box("apple", 0.45, 0.1)], goal)
    assert not holds([CUP], goal)  # the apple is out of view
    with pytest.raises(GoalError, match="where was 'apple'"):
        check([CUP, box("apple", 0.4, 0.1)], [{"pred": "unmoved", "objects": "apple"}])


def test_unmoved_all_is_every_object() -> None:
    initial = [CUP, box("apple", 0.4, 0.1), plate("plate", 0.6, -0.2)]
    moved = [CUP, box("apple", 0.4, 0.1), plate("plate", 0.6, -0.1)]
    assert holds(moved, [{"pred": "unmoved", "objects": "all"}], initial=initial)  # not containers
    assert not holds(moved, [{"pred": "unmoved", "objects": ["all", "plate"]}], initial=initial)


# ---------------------------------------------------------------- count, stack top, lists


def fruit_on_plate(n_on: int) -> list[ObjectView]:
    p = plate("plate", 0.5, 0.0)
    fruit = [box(f"f{i}", 0.47 + 0.03 * i, 0.0, z0=0.01, category="fruit") for i in range(n_on)]
    fruit += [box(f"g{i}", 0.5, 0.3 + 0.05 * i, category="fruit") for i in range(4 - n_on)]
    return [p, *fruit]


@pytest.mark.parametrize("n_on, ok", [(1, False), (2, True), (3, False)])
def test_count_is_exact(n_on, ok) -> None:
    goal = [{"pred": "in", "objects": "category:fruit", "container": "plate", "count": 2}]
    assert holds(fruit_on_plate(n_on), goal) is ok


def test_count_message_says_which() -> None:
    goal = [{"pred": "in", "objects": "category:fruit", "container": "plate", "count": 1}]
    (msg,) = check(fruit_on_plate(2), goal)
    assert msg.startswith("exactly 1 of the f0, the f1, the g0 and the g1 should be in the plate")
    assert msg.endswith("not 2 (the f0 and the f1)")
    zero = [{"pred": "in", "objects": "category:fruit", "container": "plate", "count": 0}]
    assert holds(fruit_on_plate(0), zero) and not holds(fruit_on_plate(1), zero)


def test_stack_top() -> None:
    tower = [box(n, 0.5, 0.0, z0=0.04 * i) for i, n in enumerate(["a", "b", "c"])]
    goal = {"pred": "stack", "objects": ["a", "b", "c"], "order": "any"}
    assert holds(tower, [{**goal, "top": "c"}])
    assert check(tower, [{**goal, "top": "a"}]) == ["the a should be at the top, not the c"]
    with pytest.raises(GoalError, match="not one of the stacked"):
        check(tower + [box("d", 0.2, 0.2)], [{**goal, "top": "d"}])


def test_container_and_base_lists_mean_any() -> None:
    state = [plate("p1", 0.4, 0.2), plate("p2", 0.4, -0.2), box("a", 0.4, -0.2, z0=0.01)]
    assert holds(state, [{"pred": "in", "objects": "a", "container": ["p1", "p2"]}])
    assert not holds(state, [{"pred": "in", "objects": "a", "container": ["p1"]}])
    stack = [box("b1", 0.3, 0), box("b2", 0.6, 0), box("a", 0.6, 0, z0=0.04)]
    stack.append(box("c", 0.6, 0, z0=0.08))
    assert holds(stack, [{"pred": "stack", "objects": ["a", "c"], "base": ["b1", "b2"]}])


# ---------------------------------------------------------------- selectors


@pytest.fixture
def row() -> list[ObjectView]:
    return [
        box("a", 0.4, -0.2, size=0.03),
        box("b", 0.6, 0.0, size=0.05),
        box("c", 0.5, 0.2, size=0.04, height=0.08),
        plate("plate", 0.3, 0.3),
        box("desk_mat", 0.5, 0.0, size=0.3, height=0.002),  # a fixture, if a detector reported it
    ]


@pytest.mark.parametrize(
    "selector, expected",
    [
        ("all", ["a", "b", "c"]),  # no containers, no fixtures
        ("all,leftmost", ["a"]),
        ("all,rightmost", ["c"]),
        ("all,frontmost", ["b"]),  # largest x: nearest the viewer
        ("all,backmost", ["a"]),
        ("all,largest", ["c"]),  # 0.04^2 x 0.08 beats 0.05^3
        ("all,smallest", ["a"]),
        ("all,nearest:b", ["c"]),
        ("nearest:plate", ["c"]),
        ("leftmost", ["a"]),
    ],
)
def test_position_size_and_nearest_selectors(row, selector, expected) -> None:
    assert [v.name for v in select(row, selector)] == expected


def test_selectors_follow_the_view(row) -> None:
    from_robot = View(right=(0.0, -1.0), front=(-1.0, 0.0))
    assert [v.name for v in select(row, "all,leftmost", view=from_robot)] == ["c"]
    assert [v.name for v in select(row, "all,frontmost", view=from_robot)] == ["a"]


def test_selectors_are_resolved_on_the_initial_layout() -> None:
    p = plate("plate", 0.5, 0.25)
    initial = [p, box("a", 0.5, -0.2), box("b", 0.5, 0.0)]
    # 'a' was the leftmost; now it sits on the plate, and 'b' is the leftmost one on the table.
    final = [p, box("a", 0.5, 0.25, z0=0.01), box("b", 0.5, 0.0)]
    goal = [{"pred": "in", "objects": "all,leftmost", "container": "plate"}]
    assert holds(final, goal, initial=initial)
    assert not holds(final, goal)  # judged on the final state, 'b' is the leftmost


@pytest.mark.parametrize(
    "clause, message",
    [
        ({"pred": "near", "objects": "a"}, "needs 'reference'"),
        ({"pred": "near", "objects": "a", "reference": "b", "container": "c"}, "unknown field"),
        ({"pred": "in", "objects": "a", "container": "plate", "count": -1}, "count must be"),
        ({"pred": "in", "objects": "a", "container": "plate", "count": True}, "count must be"),
        ({"pred": "not_in", "objects": "a", "container": "plate", "count": 1}, "unknown field"),
        ({"pred": "stack", "objects": ["a", "b"], "order": "up"}, "order must be"),
        ({"pred": "stack", "objects": ["a", "b"], "top": ["a"]}, "top must name one object"),
        ({"pred": "stack", "objects": ["a", "b"], "top": "a"}, "not the last of the given order"),
        ({"pred": "unmoved", "objects": "a", "at": {"a": [1]}}, r"at.a must be \[x, y\]"),
        ({"pred": "unmoved", "objects": "a", "at": [0.1, 0.2]}, "at must map names"),
        ({"pred": "in", "objects": "nearest:", "container": "plate"}, "needs a value"),
        ({"pred": "in", "objects": "nearest:pear", "container": "plate"}, "'pear', which is not"),
        ({"pred": "in", "objects": "tallest", "container": "plate"}, r"tallest.*nor a selector"),
        ({"pred": "near", "objects": "a", "reference": "a"}, "cannot be near itself"),
        ({"pred": "left_of", "objects": "a", "reference": "category:bowl"}, "selects nothing"),
        ("in a bowl", "must be a table"),
    ],
)
def test_malformed_clauses_are_goal_errors(row, clause, message) -> None:
    with pytest.raises(GoalError, match=message):
        check(row, [clause])
