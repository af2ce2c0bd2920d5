"""Objects described by where they are against another: 'the fruit next to the pear', 'the
one to the left of the orange' (the nearest of those on that side, as the user sees it), and a
refusal when nothing is on that side."""

from __future__ import annotations

import pytest

from pfea_cli.agent.rules import RulesBrain
from tests.unit.test_rules_understanding import BLOCKS, FRUIT, moves, scene

# FRUIT, left to right 15 cm apart: apple, banana, orange, pear, plate, cup


@pytest.mark.parametrize(
    "text, moved",
    [
        ("put the fruit next to the pear on the plate", "orange"),
        ("put the one by the apple on the plate", "banana"),
        ("put the fruit to the right of the banana on the plate", "orange"),
        ("put the fruit to the left of the orange on the plate", "banana"),
        ("put the fruit that is left of the pear on the plate", "orange"),
    ],
)
def test_the_thing_by_or_beside_another_is_the_nearest_that_way(text, moved) -> None:
    assert moves(text, FRUIT) == [(moved, "plate")]


def test_nothing_on_that_side_is_said_and_nothing_moves() -> None:
    plan = RulesBrain().plan("put the fruit to the left of the apple on the plate", FRUIT)
    assert not plan.steps
    assert "left of the apple" in plan.message


@pytest.mark.parametrize(
    "text, moved",
    [
        ("put the last fruit on the right on the plate", ("pear", "plate")),
        ("put the first fruit on the left on the plate", ("apple", "plate")),
        ("put the fruit right next to the plate on it", ("pear", "plate")),
    ],
)
def test_ends_of_a_row_and_a_description_before_on_it(text, moved) -> None:
    assert moves(text, FRUIT) == [moved]


def test_the_bowl_in_the_middle_is_a_destination_among_bowls() -> None:
    # BLOCKS, left to right: red, green, blue block, then the red, green, blue bowl
    assert moves("put the red block in the bowl in the middle", BLOCKS) == [
        ("red block", "green bowl")
    ]


DAILY = scene("toothbrush", "soap", "cup", "sponge", "cookie", "box")


@pytest.mark.parametrize(
    "text, moved",
    [
        ("put the non food items in the box", {"toothbrush", "bar of soap", "cup", "sponge"}),
        ("put what you use to brush your teeth in the box", {"toothbrush"}),
    ],
)
def test_non_x_items_and_what_you_use(text, moved) -> None:
    assert {obj for obj, _ in moves(text, DAILY)} == moved


@pytest.mark.parametrize(
    "text, moved",
    [
        ("put the blocks in the red bowl but only the ones that aren't red",
         {"green block", "blue block"}),
        ("put the fruit on the plate but only the yellow one", {"banana"}),
    ],
)  # fmt: skip
def test_but_only_keeps_those_it_names(text, moved) -> None:
    """'but only ...' restricts what was said; read as an exception, it moved the others."""
    obs = BLOCKS if "block" in text else FRUIT
    assert {obj for obj, _ in moves(text, obs)} == moved
