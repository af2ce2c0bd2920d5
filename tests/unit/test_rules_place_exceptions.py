"""An exception said after a destination can be one of the places ('in any bowl except the
green one': the green block went nowhere, 'except the red bowl' put the red block *in* the red
bowl); mismatches said as 'but not the matching ones'; what desk things are for."""

from __future__ import annotations

import pytest

from pfea_cli.agent.rules import RulesBrain
from tests.unit.test_rules_understanding import BLOCKS, moves, scene

DESK = scene("binder_clip", "stapler", "eraser", "tape_roll", "marker", "box")


@pytest.mark.parametrize(
    "text, block, not_into",
    [
        ("put the green block in any bowl but the green one", "green block", "green bowl"),
        ("put the green block in any bowl other than the green one", "green block", "green bowl"),
        ("put the red block in any bowl except the red bowl", "red block", "red bowl"),
    ],
)  # fmt: skip
def test_an_exception_among_the_places(text, block, not_into) -> None:
    ((obj, bowl),) = moves(text, BLOCKS)
    assert obj == block and bowl.endswith("bowl") and bowl != not_into


def test_an_exception_of_the_objects_still_leaves_them_out() -> None:
    got = moves("put every block in the green bowl except the red one", BLOCKS)
    assert {o for o, _ in got} == {"green block", "blue block"}


@pytest.mark.parametrize(
    "text",
    [
        "put the blocks in the bowls but not the matching ones",
        "put the blocks in bowls, not the ones of the same colour",
        "put each block in a bowl but not the one that matches",
        "put each block in a bowl, just not its own colour",
    ],
)
def test_not_the_matching_one_is_a_mismatch(text) -> None:
    got = moves(text, BLOCKS)
    assert len(got) == 3
    assert all(b.split()[0] != o.split()[0] for o, b in got)


@pytest.mark.parametrize(
    "text, thing",
    [
        ("put the thing you write with in the box", "marker"),
        ("put the thing for sticking paper in the box", "tape roll"),
        ("put the thing you rub out mistakes with in the box", "eraser"),
    ],
)  # fmt: skip
def test_what_desk_things_are_for(text, thing) -> None:
    assert moves(text, DESK) == [(thing, "box")]


def test_a_use_two_things_share_is_asked() -> None:
    plan = RulesBrain().plan("put the thing that holds paper together in the box", DESK)
    assert not plan.steps and set(plan.choices) == {"metal clip", "stapler"}
