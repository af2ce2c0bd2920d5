"""'Furthest to the left' is the leftmost (it was read as far *from* the left, the opposite),
and the other everyday ways to say an end of the row: 'on the left side', 'all the way on the
right', 'closest to the left edge', 'furthest forward'."""

from __future__ import annotations

import pytest

from tests.unit.test_rules_understanding import LETTERS, moves


@pytest.mark.parametrize(
    "text, letter",
    [
        ("put the letter furthest to the left in the box", "letter A block"),
        ("put the letter farthest to the right in the box", "letter P block"),
        ("put the letter the most to the right in the box", "letter P block"),
        ("put the letter closest to the left edge in the box", "letter A block"),
        ("put the letter on the right hand side in the box", "letter P block"),
        ("put the letter all the way on the left in the box", "letter A block"),
        ("put the letter way over on the right in the box", "letter P block"),
    ],
)  # fmt: skip
def test_the_far_end_of_the_row(text, letter) -> None:
    assert moves(text, LETTERS) == [(letter, "box")]
