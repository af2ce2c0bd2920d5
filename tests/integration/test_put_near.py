"""vlamove.put_near: a free spot beside a reference (hand-built views), the sandbox's optional
`side`, and in the simulator: scene 4, the apple near / left of / in front of the cup, judged by
the goal predicates on the simulator's true state."""

from __future__ import annotations

import pytest

from pfea_cli.config import Config
from pfea_cli.knowledge import goals
from pfea_cli.knowledge.geometry import DEFAULT_VIEW, footprint_gap
from pfea_cli.messages import ObjectView
from pfea_cli.rigs.sim_rig import make_rig
from pfea_cli.skills import sandbox
from pfea_cli.skills.placement import (
    in_the_way,
    moved_to,
    spot_beside,
    spot_between,
    turned,
    where_it_rests,
)


def box(name, x, y, size=0.04) -> ObjectView:
    h = size / 2
    return ObjectView(
        name, name, "block", "red", (x, y, h), (x - h, y - h, 0.0), (x + h, y + h, size),
        attributes={"container": False},
    )  # fmt: skip


APPLE = box("apple", 0.6, 0.2, size=0.06)
CUP = box("cup", 0.5, 0.0)


def test_the_spot_is_on_the_side_with_a_five_cm_gap() -> None:
    spot = spot_beside(APPLE, CUP, [APPLE, CUP], "left", DEFAULT_VIEW)
    assert spot is not None and spot.side == "left"
    there = moved_to(APPLE, spot.x, spot.y, 0.0)
    assert (spot.x, spot.y) == pytest.approx((0.5, -0.02 - 0.05 - 0.03))
    assert footprint_gap(there, CUP) == pytest.approx(0.05)
    assert goals.holds([CUP, there], [{"pred": "left_of", "objects": "apple", "reference": "cup"}])


def test_a_taken_spot_is_avoided() -> None:
    blocker = box("pear", 0.45, -0.1)
    spot = spot_beside(APPLE, CUP, [APPLE, CUP, blocker], "left", DEFAULT_VIEW)
    assert spot is not None
    there = moved_to(APPLE, spot.x, spot.y, 0.0)
    assert footprint_gap(there, blocker) >= 0.025  # shifted sideways, still left of the cup
    assert goals.holds([CUP, there], [{"pred": "left_of", "objects": "apple", "reference": "cup"}])
    wall = [box(f"w{i}", 0.4 + 0.05 * i, -0.1) for i in range(5)]
    assert spot_beside(APPLE, CUP, [APPLE, CUP, *wall], "left", DEFAULT_VIEW) is None


def test_a_crowded_side_is_used_further_out_but_never_past_other_things() -> None:
    # two long things flank the left side of the cup: only further out is there room
    flanks = [ObjectView(f"f{k}", "ruler", "tool", "gray", (x, -0.09, 0.01), (x - 0.02, -0.15, 0.0),
                         (x + 0.02, -0.03, 0.02)) for k, x in enumerate((0.44, 0.56))]  # fmt: skip
    spot = spot_beside(APPLE, CUP, [APPLE, CUP, *flanks], "left", DEFAULT_VIEW)
    assert spot is not None and spot.y < -0.15  # past the flanks' ends, nothing in between
    there = moved_to(APPLE, spot.x, spot.y, 0.0)
    assert goals.holds([CUP, there], [{"pred": "left_of", "objects": "apple", "reference": "cup"}])


def test_a_long_object_is_turned_a_quarter_when_lengthwise_it_does_not_fit() -> None:
    lo, hi = (0.45, -0.10, 0.0), (0.55, 0.10, 0.03)  # 10 x 20 cm, long across the row
    long = ObjectView("ruler", "ruler", "tool", "gray", (0.5, 0.0, 0.015), lo, hi)
    long = moved_to(long, 0.7, 0.3, 0.0)
    assert turned(long).aabb_max[0] - turned(long).aabb_min[0] == pytest.approx(0.2)
    cup = box("cup", 0.5, 0.0)

    def in_workspace(v: ObjectView) -> bool:  # no room further left than 20 cm from the cup
        return v.aabb_min[1] > -0.2

    spot = spot_beside(long, cup, [long, cup], "left", DEFAULT_VIEW, in_workspace)
    assert spot is not None and spot.turn == pytest.approx(1.5708, abs=1e-3)


def test_what_is_in_the_way_is_named() -> None:
    wall = [box(f"w{i}", 0.4 + 0.05 * i, -0.1) for i in range(5)]
    named = in_the_way(APPLE, CUP, [APPLE, CUP, *wall], "left", DEFAULT_VIEW)
    assert named and set(named) <= {w.label for w in wall}
    assert in_the_way(APPLE, CUP, [APPLE, CUP], "left", DEFAULT_VIEW) == []


def test_no_side_takes_the_nearest_free_one() -> None:
    assert spot_beside(APPLE, CUP, [APPLE, CUP], "", DEFAULT_VIEW).side in ("right", "front")
    right = spot_beside(box("apple", 0.5, 0.3, size=0.06), CUP, [CUP], "", DEFAULT_VIEW)
    assert right.side == "right"


def test_outside_the_allowed_area_there_is_no_spot() -> None:
    def in_workspace(v: ObjectView) -> bool:
        return v.position[1] > -0.05

    assert spot_beside(APPLE, CUP, [CUP], "left", DEFAULT_VIEW, in_workspace) is None
    assert spot_beside(APPLE, CUP, [CUP], "right", DEFAULT_VIEW, in_workspace) is not None
    with pytest.raises(ValueError, match="side must be one of"):
        spot_beside(APPLE, CUP, [CUP], "above", DEFAULT_VIEW)


def test_the_spot_between_is_near_both_and_clear_of_others() -> None:
    plate = box("plate", 0.5, 0.2)
    spot = spot_between(APPLE, CUP, plate, [APPLE, CUP, plate])
    assert spot is not None
    there = moved_to(APPLE, spot.x, spot.y, 0.0)
    for ref in ("cup", "plate"):
        assert goals.holds([CUP, plate, there], [{"pred": "near", "objects": "apple",
                                                  "reference": ref}])  # fmt: skip
    assert 0.0 < spot.y < 0.2
    blocker = box("pear", 0.5, 0.1)  # right on the line: the spot moves off it or there is none
    moved = spot_between(APPLE, CUP, plate, [APPLE, CUP, plate, blocker])
    assert moved is None or footprint_gap(moved_to(APPLE, moved.x, moved.y, 0.0), blocker) > 0.0
    far = box("plate", 0.5, 0.6)  # 56 cm apart: nothing is near both
    assert spot_between(APPLE, CUP, far, [APPLE, CUP, far]) is None


def test_where_it_rests_says_what_happened() -> None:
    there = moved_to(APPLE, 0.5, -0.1, 0.0)
    assert where_it_rests(there, CUP, "left", DEFAULT_VIEW, [CUP, there]) == (
        True,
        "put the apple left of the cup",
    )
    assert where_it_rests(there, CUP, "", DEFAULT_VIEW, [CUP, there])[1] == (
        "put the apple left of the cup"
    )
    rolled = moved_to(APPLE, 0.62, -0.02, 0.0)
    ok, msg = where_it_rests(rolled, CUP, "left", DEFAULT_VIEW, [CUP, rolled])
    assert not ok and msg.startswith("the apple came to rest 0.07 m from the cup, not left of it")
    far = moved_to(APPLE, 0.5, -0.3, 0.0)
    assert where_it_rests(far, CUP, "", DEFAULT_VIEW, [CUP, far])[1].endswith("too far")
    assert not where_it_rests(None, CUP, "", DEFAULT_VIEW, [CUP])[0]


def test_sandbox_fills_in_the_optional_side() -> None:
    assert sandbox.PARAMETERS["put_near"] == ("obj", "reference", "side")
    (call,) = sandbox.parse_program('vlamove.put_near("apple", "cup")')
    assert call.args == ("apple", "cup", "")
    (call,) = sandbox.parse_program('vlamove.put_near("apple", "cup", side="left")')
    assert call.args == ("apple", "cup", "left")
    with pytest.raises(sandbox.SandboxError, match="`side` of .* must be a string, not a number"):
        sandbox.parse_program('vlamove.put_near("apple", "cup", 3)')
    with pytest.raises(sandbox.SandboxError, match="must be one of \"left\", .* not 'up'"):
        sandbox.parse_program('vlamove.put_near("apple", "cup", side="up")')
    with pytest.raises(sandbox.SandboxError, match="missing reference"):
        sandbox.parse_program('vlamove.put_near("apple")')


# ---------------------------------------------------------------- in the simulator

PREDICATE = {"": "near", "left": "left_of", "front": "in_front_of"}


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 3])
@pytest.mark.parametrize("side", ["", "left", "front"])
def test_put_the_apple_beside_the_cup_in_scene_4(side, seed) -> None:
    with make_rig(Config(), 4, seed) as rig:
        initial = rig.world.true_views()
        result = rig.skills.put_near("apple", "cup", side)
        rig.world.settle()
        truth = rig.world.true_views()
    assert result.ok, result.message
    assert result.message.startswith("put the apple ") and result.message.endswith(" the cup")
    goal = [
        {"pred": PREDICATE[side], "objects": "apple", "reference": "cup"},
        {"pred": "near", "objects": "apple", "reference": "cup"},
        {"pred": "unmoved", "objects": ["banana", "orange", "pear", "cup", "plate"]},
    ]
    assert goals.check(truth, goal, initial=initial) == []


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 3])
def test_put_the_apple_between_the_cup_and_the_plate_in_scene_4(seed) -> None:
    with make_rig(Config(), 4, seed) as rig:
        initial = rig.world.true_views()
        result = rig.skills.put_between("apple", "cup", "plate")
        rig.world.settle()
        truth = rig.world.true_views()
    goal = [
        {"pred": "near", "objects": "apple", "reference": "cup"},
        {"pred": "near", "objects": "apple", "reference": "plate"},
        {"pred": "unmoved", "objects": ["banana", "orange", "pear", "cup", "plate"]},
    ]
    assert result.ok, result.message  # seed 0: cup and plate 9 cm apart, the apple 6 cm wide
    assert goals.check(truth, goal, initial=initial) == []


@pytest.mark.slow
def test_no_free_spot_moves_nothing() -> None:
    cfg = Config()
    with make_rig(cfg, 4, 0) as rig:
        cup = next(v for v in rig.world.true_views() if v.name == "cup")
        # The cup stands at y = 0.05: a spot 'left' needs y < ... so forbid everything left of it.
        rig.world.arm.limits = type(rig.world.arm.limits)(
            type(cfg.arm)(workspace_min=(0.15, cup.position[1], 0.0))
        )
        initial = rig.world.true_views()
        result = rig.skills.put_near("apple", "cup", "left")
        assert not result.ok
        assert result.message == "there is no free spot left of the cup that I can reach and see"
        assert goals.holds(rig.world.true_views(), [{"pred": "unmoved", "objects": "all"}], initial)
