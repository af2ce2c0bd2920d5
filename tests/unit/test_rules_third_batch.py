"""Kinds of sentence a third everyday batch showed were misread (tests/corpus/tuned/third_*):
each case is a construction, on hand-built scenes."""

from __future__ import annotations

import pytest

from pfea_cli.agent.rules import RulesBrain
from pfea_cli.language.normalise import normalise
from tests.unit.test_rules_understanding import BLOCKS, FRUIT, LETTERS, TOOLS, moves, scene

SNACKS = scene("chips", "chocolate_bar", "cookie", "chewing_gum", "toothbrush", "box")
DESK = scene("marker", "box", "eraser", "tape_roll", "binder_clip", "stapler")
MIXED = scene("apple", "square_block", "banana", "pentagon_block", "hexagon_block", "box")
A, F, H, P = (f"letter {x} block" for x in "AFHP")


@pytest.mark.parametrize(
    "text, obs, expected",
    [
        ("put the savoury snack and the toothbrush in the box", SNACKS,
         {("bag of chips", "box"), ("toothbrush", "box")}),
        ("move the apple so its to the right of the plate", FRUIT, {("apple", "plate", "right")}),
        ("two towers please the a on the h and the f on the p", LETTERS, {(A, H), (F, P)}),
        ("put whatever's on the far left of the desk into the box", TOOLS, {("hammer", "box")}),
        ("of the letters on the table take the one that comes next after f and put it in the box",
         LETTERS, {(H, "box")}),
        ("put the five-sided block in the box", MIXED, {("pentagon block", "box")}),
        ("stack the eraser on the tape and then stick the clip on top", DESK,
         {("eraser", "tape roll"), ("metal clip", "eraser")}),
        ("pop two of the tools in the box, i honestly don't mind which two", TOOLS, None),
    ],
)  # fmt: skip
def test_third_batch_constructions(text, obs, expected) -> None:
    got = set(moves(text, obs))
    if expected is None:
        assert len(got) == 2
    else:
        assert got == expected


def test_an_everyday_thing_outside_the_catalog_is_not_a_visible_one() -> None:
    plan = RulesBrain().plan("put the ruler next to the stapler", DESK)
    assert not plan.steps and "ruler" in plan.message


def test_the_letter_made_only_of_straight_lines_is_one_of_several() -> None:
    plan = RulesBrain().plan("put the letter made only of straight lines in the box", LETTERS)
    assert not plan.steps and plan.asks


def test_backwards_through_the_alphabet_puts_the_last_letter_at_the_bottom() -> None:
    got = moves("make a tower with the letters going backwards through the alphabet", LETTERS)
    assert (H, P) in got and (A, F) in got


def test_the_fewest_sides_among_shapes_and_fruit_is_a_shape() -> None:
    got = moves("stack the blocks so the one with the fewest sides is at the bottom and the one "
                "with the most is at the top", MIXED)  # fmt: skip
    assert got[0][1] == "square block" and got[-1][0] == "hexagon block"


def test_but_only_with_blocks() -> None:
    got = moves("put the blocks in the blue bowl but only the red one", BLOCKS)
    assert {o for o, _ in got} == {"red block"}


def test_more_corners_than_nothing_said_is_asked() -> None:
    corners = scene("triangle_block", "square_block", "pentagon_block", "hexagon_block")
    plan = RulesBrain().plan("put the triangle on the one with more corners", corners)
    assert not plan.steps and plan.asks
    got = moves("put the triangle on the one with more corners than the pentagon", corners)
    assert got == [("triangle block", "hexagon block")]


PLATES5 = scene("apple", "lemon", "strawberry", "orange", "red_plate", "white_plate", "soap")


@pytest.mark.parametrize(
    "text, moved",
    [
        ("put the sour fruit and the round fruits on the white plate",
         {"lemon", "apple", "orange"}),
        ("place the citrus fruit and the strawberry on the red plate",
         {"lemon", "orange", "strawberry"}),
    ],
)  # fmt: skip
def test_descriptions_joined_by_and_are_each_read_on_their_own(text, moved) -> None:
    """Read as one description, 'sour and round' found no fruit, and 'citrus' was said of the
    strawberry too."""
    assert {o for o, _ in moves(text, PLATES5)} == moved


def test_the_other_one_with_nothing_left_is_asked_about() -> None:
    plan = RulesBrain().plan("put the fruit on the plate and the other one next to the cup", FRUIT)
    assert not plan.steps and plan.asks and "the other one" in plan.message


def test_whatever_is_left_is_still_the_rest() -> None:
    """'whatever's on the far left' is the thing there; 'whatever is left' stays the rest."""
    assert "rest" in normalise("put the apple on the plate and whatever is left in the box")
