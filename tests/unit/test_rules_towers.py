"""Towers as people describe them: the one said 'last' goes on top, 'make two towers: A on B,
C on D' is the two placements, and a layer 'in the middle' is a place in the tower."""

from __future__ import annotations

import pytest

from tests.unit.test_rules_understanding import BLOCKS, CORNERS, LETTERS, moves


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


def _pile(steps: list[tuple[str, ...]]) -> list[str]:
    """Bottom to top, from stack_on steps (object, base)."""
    on = {base: obj for obj, base in steps}
    bottom = next(base for _, base in steps if base not in {o for o, _ in steps})
    out = [bottom]
    while out[-1] in on:
        out.append(on[out[-1]])
    return out


A, F, H, P = (f"letter {x} block" for x in "AFHP")


@pytest.mark.parametrize(
    "text, pile",
    [
        ("stack h on a and then f on h", [A, H, F]),  # 'on a and': the letter, not the article
        ("stack p, h, f and a from bottom to top", [P, H, F, A]),
        ("stack the letters p h f a from the bottom up", [P, H, F, A]),
        ("stack the letters a f h p from top to bottom", [P, H, F, A]),
        ("stack p h f a in that order", [P, H, F, A]),
        ("stack a f h p bottom to top", [A, F, H, P]),
    ],
)
def test_letters_listed_bottom_up_or_top_down(text, pile) -> None:
    assert _pile(moves(text, LETTERS)) == pile


def test_then_the_next_one_goes_on_the_pile() -> None:
    """'put the pentagon on the hexagon then the square then the triangle': the square cannot
    also sit on the hexagon, it goes on the pentagon."""
    got = moves("put the pentagon on the hexagon then the square then the triangle", CORNERS)
    assert _pile(got) == ["hexagon block", "pentagon block", "square block", "triangle block"]


def test_in_order_of_how_many_sides_is_by_sides() -> None:
    got = _pile(moves("stack the shapes in order of how many sides they have", CORNERS))
    assert got in (
        ["triangle block", "square block", "pentagon block", "hexagon block"],
        ["hexagon block", "pentagon block", "square block", "triangle block"],
    )


@pytest.mark.parametrize(
    "text",
    [
        "stack the letters alphabetically from top to bottom",
        "stack the letters in alphabetical order starting from the top",
        "stack the letters so the first letter of the alphabet is on top",
    ],
)
def test_an_order_read_from_the_top_puts_its_first_on_top(text) -> None:
    assert _pile(moves(text, LETTERS))[-1] == A


def test_the_earliest_letter_is_the_first_alphabetically() -> None:
    assert moves("put the earliest letter in the box", LETTERS) == [(A, "box")]
