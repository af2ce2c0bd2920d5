"""Letters as people say them and recognisers write them: spelled out ('the eff', 'aitch and
pee'), by what the block shows ('the block that says h', 'the one marked p', 'the capital a'),
by place in the alphabet ('closest to the end of the alphabet'); and 'em' for 'them'."""

from __future__ import annotations

import pytest

from tests.unit.test_rules_understanding import LETTERS, TOOLS, moves


@pytest.mark.parametrize(
    "text, letters",
    [
        ("put the eff in the box", {"letter F block"}),
        ("put the letters aitch and pee in the box", {"letter H block", "letter P block"}),
        ("put the letter ay in the box", {"letter A block"}),
        ("put the block that says h in the box", {"letter H block"}),
        ("put the one marked p in the box", {"letter P block"}),
        ("put the block with an a on it in the box", {"letter A block"}),
        ("put the capital f in the box", {"letter F block"}),
        ("put the letter closest to the end of the alphabet in the box", {"letter P block"}),
    ],
)  # fmt: skip
def test_letters_as_said(text, letters) -> None:
    assert {obj for obj, _ in moves(text, LETTERS)} == letters


def test_em_is_them() -> None:
    got = moves("grab the hammer and the wrench and put em in the box", TOOLS)
    assert set(got) == {("hammer", "box"), ("wrench", "box")}
