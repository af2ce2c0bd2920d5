"""Issue 15 item 10: pick_place, place and stack_on look again after letting go and report where
the object came to rest; "placed" only when it is in/on the target (hand-built views, then the
simulator with an object that rolls away after release)."""

from __future__ import annotations

import pytest

from pfea_cli.config import Config
from pfea_cli.messages import ObjectView
from pfea_cli.rigs.sim_rig import make_rig
from pfea_cli.skills.placement import came_to_rest


def view(name, x, y, z0, size, category="fruit", container=False, label=None) -> ObjectView:
    h = size / 2
    return ObjectView(
        name, label or name, category, "red", (x, y, z0 + h), (x - h, y - h, z0),
        (x + h, y + h, z0 + size), attributes={"container": container},
    )  # fmt: skip


PLATE = ObjectView(
    "plate", "plate", "plate", "white", (0.6, 0.1, 0.007), (0.5, 0.0, 0.0), (0.7, 0.2, 0.015),
    attributes={"container": True},
)  # fmt: skip
BOX = ObjectView(
    "box", "box", "box", "brown", (0.6, -0.2, 0.04), (0.5, -0.3, 0.0), (0.7, -0.1, 0.08),
    attributes={"container": True},
)  # fmt: skip
BLOCK = view("letter_a", 0.4, 0.0, 0.0, 0.04, "block", label="letter A block")


@pytest.mark.parametrize(
    "apple, target, relation, ok, message",
    [
        (view("apple", 0.6, 0.1, 0.015, 0.06), PLATE, "on", True, ""),
        (view("apple", 0.6, -0.2, 0.01, 0.05), BOX, "in", True, ""),
        (
            view("apple", 0.6, 0.27, 0.0, 0.06),
            PLATE,
            "on",
            False,
            "the apple ended up next to the plate, not on it",
        ),
        (
            view("apple", 0.6, -0.2, 0.01, 0.05),
            PLATE,
            "on",
            False,
            "the apple ended up in the box, not on it",
        ),
        (
            view("apple", 0.4, 0.0, 0.04, 0.05),
            PLATE,
            "on",
            False,
            "the apple ended up on the letter A block, not on it",
        ),
        (
            view("apple", 0.6, -0.2, 0.08, 0.05),
            BOX,
            "in",
            False,
            "the apple ended up on the rim of the box, not in it",
        ),
        (
            view("apple", 0.2, 0.4, 0.0, 0.05),
            PLATE,
            "on",
            False,
            "the apple ended up 0.33 m from the plate, not on it",
        ),
    ],
)
def test_where_it_came_to_rest(apple, target, relation, ok, message):
    state = [apple, PLATE, BOX, BLOCK]
    assert came_to_rest(apple, "apple", target, relation, state) == (ok, message)


def test_out_of_sight_after_release_is_not_placed():
    ok, message = came_to_rest(None, "apple", PLATE, "on", [PLATE])
    assert not ok and message == "I can't see the apple after putting it down on the plate"


# ---------------------------------------------------------------- in the simulator


def rolls_away(rig, name: str, dy: float) -> None:
    """The first time the arm goes home after letting go, push `name` by dy (it rolled)."""
    arm = rig.skills.arm
    home = arm.home
    done = []

    def home_then_roll(*args, **kwargs):
        out = home(*args, **kwargs)
        if rig.skills.held is None and not done:
            done.append(True)
            rig.world.push(name, 0.0, dy)
        return out

    arm.home = home_then_roll


def test_pick_place_says_where_a_rolling_apple_ended_up():
    with make_rig(Config(), 4, 0) as rig:
        rolls_away(rig, "apple", 0.16)
        result = rig.skills.pick_place("apple", "plate")
        assert not result.ok
        assert result.message == "the apple ended up next to the plate, not on it"
        # the next placement, undisturbed, is still reported as placed
        ok = rig.skills.pick_place("banana", "plate")
        assert ok.ok and ok.message == "placed the banana on the plate"


def test_stack_on_says_where_a_toppled_block_ended_up():
    with make_rig(Config(), 1, 0) as rig:
        good = rig.skills.stack_on("letter F", "letter A")
        assert good.ok and good.message == "stacked the letter F block on the letter A block"
        rolls_away(rig, "letter_h", 0.12)
        result = rig.skills.stack_on("letter H", "letter P")
        assert not result.ok
        assert result.message == "the letter H block ended up next to the letter P block, not on it"
