"""Shapes picked by a bound on their sides or corners ('more than four sides', 'fewer than five',
'at least five corners', 'four or more sides', 'over four'), and a superlative alone as the place
('put the smallest on the biggest')."""

from __future__ import annotations

import pytest

from tests.unit.test_rules_understanding import CORNERS, moves


@pytest.mark.parametrize(
    "text, moved",
    [
        ("stack the blocks with more than three sides", {"square block", "pentagon block",
                                                          "hexagon block"}),
        ("stack the ones with at least five corners", {"pentagon block", "hexagon block"}),
        ("stack the blocks with fewer than five sides", {"triangle block", "square block"}),
        ("stack the blocks with at most four sides", {"triangle block", "square block"}),
        ("stack the blocks with over four sides", {"pentagon block", "hexagon block"}),
        ("stack the blocks with four or more sides", {"square block", "pentagon block",
                                                       "hexagon block"}),
    ],
)  # fmt: skip
def test_a_bound_on_the_sides(text, moved) -> None:
    steps = moves(text, CORNERS)
    assert {o for s in steps for o in s} == moved


def test_a_superlative_alone_is_a_place() -> None:
    assert moves("put the smallest on the biggest", CORNERS) == [
        ("triangle block", "hexagon block")
    ]
