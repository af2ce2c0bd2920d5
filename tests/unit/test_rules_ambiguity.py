"""Which thing a sentence means when it could mean two: 'it' after two things said by name, 'X
or Y' without 'either'/'whichever' (asked, nothing moves), and a later clause that moves an
object an earlier one already placed (both moves happen; only the last place is the goal)."""

from __future__ import annotations

import pytest

from pfea_cli.agent.rules import RulesBrain
from pfea_cli.language import dialog
from tests.unit.test_rules_understanding import DESK, FRUIT, TOOLS, moves, scene


@pytest.mark.parametrize(
    "text",
    [
        "take the hammer and the wrench and put it in the box",
        "the hammer and the wrench, put it in the box",
        "the hammer and the wrench put it in the box please",
        "put the hammer on top of the wrench and then put it in the box",
        "put the pliers between the hammer and the wrench and then put it in the box",
        "the hammer and the wrench put that in the box",
        "put the hammer next to the wrench and then put the pliers on it",
        "grab the hammer or the wrench and put it in the box",
        "put the hammer or the wrench in the box",
    ],
)
def test_it_or_or_between_two_things_is_asked(text) -> None:
    plan = RulesBrain().plan(text, TOOLS)
    assert not plan.steps
    assert plan.asks
    assert "hammer" in plan.message and "wrench" in plan.message


@pytest.mark.parametrize(
    "text",
    [
        "put either the hammer or the wrench in the box",
        "put the hammer or the wrench in the box, whichever you like",
    ],
)
def test_either_one_will_do_moves_one(text) -> None:
    assert len(moves(text, TOOLS)) == 1


def test_them_after_two_things_is_both() -> None:
    got = moves("take the hammer and the wrench and put them in the box", TOOLS)
    assert set(got) == {("hammer", "box"), ("wrench", "box")}


def test_them_after_one_thing_put_by_another_is_both() -> None:
    """'them' cannot be the one thing just moved: it and the thing it was put next to."""
    got = moves("put the hammer next to the pliers and then put them in the box", TOOLS)
    assert set(got[1:]) == {("hammer", "box"), ("pliers", "box")}


def test_a_later_place_for_the_same_object_is_kept_and_is_the_goal() -> None:
    plan = RulesBrain().plan("put the hammer in the box and then put it next to the pliers", TOOLS)
    assert [s.skill for s in plan.steps] == ["pick_place", "put_near"]
    places = [c for c in plan.goal if c["pred"] in ("in", "near")]
    assert places == [{"pred": "near", "objects": ["hammer"], "reference": "pliers"}]


def test_a_step_is_not_skipped_as_done_after_its_object_moved() -> None:
    """The wrench lies next to the pliers already; after it goes in the box, 'next to the
    pliers' no longer holds, so that step is still done."""
    plan = RulesBrain().plan("put the wrench in the box, then put it next to the pliers", TOOLS)
    assert [s.skill for s in plan.steps] == ["pick_place", "put_near"]


def test_picking_up_what_was_just_placed_asks_where() -> None:
    plan = RulesBrain().plan("put the hammer in the box and then take it out", TOOLS)
    assert not plan.steps
    assert plan.asks


def test_both_as_the_answer_means_them() -> None:
    text = "take the hammer and the wrench and put it in the box"
    plan = RulesBrain().plan(text, TOOLS)
    answered = dialog.fill_slot(text, plan.ambiguous, "both of them")
    assert set(moves(answered, TOOLS)) == {("hammer", "box"), ("wrench", "box")}


def test_a_pronoun_no_clause_took_is_asked_about() -> None:
    plan = RulesBrain().plan("put the wrench in the box with it", TOOLS)
    assert not plan.steps and plan.asks and "'it'" in plan.message


def test_the_other_two_with_nothing_said_before_is_asked() -> None:
    plan = RulesBrain().plan("put the other two in the box", TOOLS)
    assert not plan.steps and plan.asks


@pytest.mark.parametrize(
    "text, obs",
    [
        ("grab the stationery item and drop it in the box",
         scene("binder_clip", "stapler", "eraser", "tape_roll", "marker", "box")),
        ("put the food item in the box", scene("chips", "chocolate_bar", "cookie", "box")),
    ],
)  # fmt: skip
def test_one_item_of_a_mass_noun_is_one_and_asked(text, obs) -> None:
    plan = RulesBrain().plan(text, obs)
    assert not plan.steps and len(plan.choices) > 1


def test_the_mass_noun_alone_is_still_all_of_it() -> None:
    got = moves("put the food in the box", scene("chips", "chocolate_bar", "cookie", "box"))
    assert len(got) == 3


def test_it_too_after_moving_it_is_asked() -> None:
    plan = RulesBrain().plan("put the hammer in the box. then put it in there too", TOOLS)
    assert not plan.steps and plan.asks


@pytest.mark.parametrize(
    "text",
    [
        "put the wrench next to the pliers and then put it in the box",
        "move the hammer to the left of the wrench, then move it into the box",
    ],
)
def test_it_after_setting_a_thing_beside_another_is_asked(text) -> None:
    """Moving the first thing again would undo the first move: 'it' may be the other one."""
    plan = RulesBrain().plan(text, TOOLS)
    assert not plan.steps and plan.asks and "or the" in plan.message


def test_it_after_putting_a_thing_in_a_box_is_that_thing() -> None:
    got = moves("put the wrench in the box and then put it next to the pliers", TOOLS)
    assert got[-1][0] == "wrench"


def test_the_one_left_is_what_remains_not_the_left_side() -> None:
    plan = RulesBrain().plan("put the one left in the box", TOOLS)
    assert not plan.steps and plan.asks  # nothing said before: which one is left?
    got = moves("put the hammer and the wrench and the pliers in the box and the one left next "
                "to it", TOOLS)  # fmt: skip
    assert got[-1][0] == "screwdriver"


@pytest.mark.parametrize(
    "text",
    [
        "put everything in the box except it",  # nothing said before for 'it'
        "put the apple on the plate but leave it out",  # the move taken back
        "put all the fruit on the plate but leave them alone",
    ],
)
def test_a_pronoun_that_undoes_or_points_nowhere_is_asked(text) -> None:
    plan = RulesBrain().plan(text, FRUIT)
    assert not plan.steps
    assert plan.asks, plan.message


def test_leave_it_there_after_a_move_is_the_move() -> None:
    assert moves("put the apple on the plate and leave it there", FRUIT) == [("apple", "plate")]


def test_one_of_them_moves_one_of_what_was_said() -> None:
    got = moves("the hammer and the wrench, put one of them in the box", TOOLS)
    assert len(got) == 1 and got[0][0] in ("hammer", "wrench"), got


def test_everything_except_it_leaves_what_it_stands_for() -> None:
    got = moves("put the hammer next to the pliers and everything except it in the box", TOOLS)
    assert ("hammer", "box") not in got and ("screwdriver", "box") in got, got


def test_the_desk_mat_is_part_of_the_table() -> None:
    plan = RulesBrain().plan("put the marker on the mat", DESK)
    assert not plan.steps
    assert "part of the table" in plan.message


def test_it_in_a_row_of_sides_is_the_place() -> None:
    """'left of the pliers and the wrench right of it': a row around one thing."""
    got = moves("put the hammer to the left of the pliers and the wrench to the right of it", TOOLS)
    assert [g[:2] for g in got] == [("hammer", "pliers"), ("wrench", "pliers")]
