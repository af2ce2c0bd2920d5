"""Towers as people describe them: the one said 'last' goes on top, 'make two towers: A on B,
C on D' is the two placements, and a layer 'in the middle' is a place in the tower."""

from __future__ import annotations

import pytest

from tests.unit.test_rules_understanding import BLOCKS, CORNERS, moves


def _top(steps: list[tuple[str, ...]]) -> str:
    below = {base for _, base in steps}
    return next(obj for obj, _ in steps if obj not in below)


@pytest.mark.parametrize(
    "text",
    [
        "stack the blocks, triangle last",
        "stack the blocks with the triangle last",
        "stack the blocks, the hexagon first and the triangle last",
        "put the blocks on top of each other, triangle last",
    ],
)
def test_the_one_said_last_is_on_top_of_all_four(text) -> None:
    steps = moves(text, CORNERS)
    assert len(steps) == 3
    assert _top(steps) == "triangle block"


def test_the_first_and_last_both_hold() -> None:
    steps = moves("stack the blocks, the hexagon first and the triangle last", CORNERS)
    assert steps[0][1] == "hexagon block" and _top(steps) == "triangle block"


@pytest.mark.parametrize(
    "text",
    [
        "make two towers, the triangle on the square and the pentagon on the hexagon",
        "make two stacks: triangle on square, pentagon on hexagon",
    ],
)
def test_two_towers_are_the_placements_said(text) -> None:
    assert moves(text, CORNERS) == [
        ("triangle block", "square block"),
        ("pentagon block", "hexagon block"),
    ]


def test_a_layer_in_the_middle_is_its_place_in_the_tower() -> None:
    text = "make a tower of the three blocks, green at the bottom, blue in the middle, red on top"
    assert moves(text, BLOCKS) == [("blue block", "green block"), ("red block", "blue block")]
