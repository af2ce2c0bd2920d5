"""Everyday constructions the rules brain reads (each a kind of sentence, not one sentence):
contractions typed without the apostrophe, towers described by their ends, 'matching' as an
adjective, an exception that is then placed ('..., which goes in ...'), a leave-alone that
points back at the exception, two verbs without 'and', and things sent to two places (asked
about, never dropped)."""

from __future__ import annotations

import pytest

from pfea_cli.agent.rules import RulesBrain
from pfea_cli.knowledge.geometry import is_in
from pfea_cli.messages import ObjectView
from tests.unit.test_rules_understanding import (
    BLOCKS,
    CORNERS,
    FRUIT,
    LETTERS,
    PLATES,
    SNACKS,
    TOOLS,
    moves,
    scene,
)


@pytest.mark.parametrize(
    "text, obs, expected",
    [
        ("put the red fruits on the plate that isnt red", PLATES,
         {("apple", "white plate"), ("strawberry", "white plate")}),
        ("put each block in its matching bowl", BLOCKS,
         {("red block", "red bowl"), ("green block", "green bowl"), ("blue block", "blue bowl")}),
        ("put the blocks in their matching bowls", BLOCKS,
         {("red block", "red bowl"), ("green block", "green bowl"), ("blue block", "blue bowl")}),
        ("Put all the blocks in the green bowl, except the green block, which goes in the blue "
         "bowl.", BLOCKS,
         {("red block", "green bowl"), ("blue block", "green bowl"),
          ("green block", "blue bowl")}),
        ("Put all the blocks in the green bowl except the green block, and put it in the blue "
         "bowl", BLOCKS,
         {("red block", "green bowl"), ("blue block", "green bowl"),
          ("green block", "blue bowl")}),
        ("every block goes in its matching bowl except the blue one, that one you leave alone",
         BLOCKS, {("red block", "red bowl"), ("green block", "green bowl")}),
        ("grab the wrench put it in the box", TOOLS, {("wrench", "box")}),
        ("take the apple put it on the plate then take the pear put it on the plate", FRUIT,
         {("apple", "plate"), ("pear", "plate")}),
        ("put the snack closest to the gum in the box, nothing else moves", SNACKS,
         {("cookie", "box")}),
        ("put the apple on the plate. now put the banana on it too.", FRUIT,
         {("apple", "plate"), ("banana", "plate")}),
    ],
)  # fmt: skip
def test_everyday_phrasings_move_what_was_said(text, obs, expected) -> None:
    assert set(moves(text, obs)) == expected


def test_a_tower_described_by_its_ends() -> None:
    steps = moves("build a little tower with the chocolate bar at the bottom and the cookie on top",
                  SNACKS)  # fmt: skip
    assert steps == [("cookie", "chocolate bar")]
    # 'the red one on top': 'red one', not any one; the square block (red) goes up last
    steps = moves("build a tower from the blocks with the red one on top", CORNERS)
    assert steps[-1][0] == "square block" and len(steps) == 3


def test_one_per_destination_spreads_them() -> None:
    steps = moves("put each block in a bowl of a different colour, one block per bowl", BLOCKS)
    assert len({dest for _, dest in steps}) == 3
    assert all(obj.split()[0] != dest.split()[0] for obj, dest in steps)


def test_the_same_things_sent_to_two_places_are_asked_about() -> None:
    plan = RulesBrain().plan("put the fruits on the plate, and put them next to the cup", FRUIT)
    assert not plan.steps and plan.asks
    assert "two places" in plan.message and "next to the cup" in plan.message


def _box_and(tool_min: tuple[float, float], tool_max: tuple[float, float]) -> tuple:
    box = ObjectView("box", "box", "box", "brown", (0.5, 0.0, 0.035), (0.4, -0.13, 0.0),
                     (0.6, 0.13, 0.07))  # fmt: skip
    tool = ObjectView("screwdriver", "screwdriver", "tool", "red",
                      ((tool_min[0] + tool_max[0]) / 2, 0.0, 0.06), (tool_min[0], -0.01, 0.01),
                      (tool_max[0], 0.01, 0.13))  # fmt: skip
    return tool, box


def test_a_tool_leaning_out_over_the_wall_is_not_in_the_box() -> None:
    # centre just inside the wall, two thirds of it outside: propped on the rim, not in
    tool, box = _box_and((0.3, 0.0), (0.44, 0.0))
    tool = ObjectView(tool.name, tool.label, tool.category, tool.color, (0.41, 0.0, 0.06),
                      tool.aabb_min, tool.aabb_max)  # fmt: skip
    assert not is_in(tool, box)
    tool, box = _box_and((0.45, 0.0), (0.58, 0.0))
    assert is_in(tool, box)


@pytest.mark.parametrize(
    "text",
    [
        "put each block in any bowl except the one of its colour",
        "put the blocks in the wrong bowls",
    ],
)
def test_a_colour_mismatch_said_by_exception_or_as_wrong(text) -> None:
    steps = moves(text, BLOCKS)
    assert len(steps) == 3 and all(obj.split()[0] != dest.split()[0] for obj, dest in steps)


def test_it_with_nothing_said_before_is_asked_not_everything() -> None:
    plan = RulesBrain().plan("stack it on the square", CORNERS)
    assert not plan.steps and "'it'" in plan.message
    assert len(moves("stack them", CORNERS)) == 3  # 'them' points at what is on the table


def test_an_exception_by_rank_is_ranked_among_the_things_said() -> None:
    # 'the biggest one' of the fruits, not the biggest thing in view (the plate: nothing left out)
    steps = moves("put the fruits on the plate except the biggest one", FRUIT)
    assert len(steps) == 3 and "banana" not in {obj for obj, _ in steps}


@pytest.mark.parametrize(
    "text", ["split the fruits evenly across the plates", "share the fruit out among the plates"]
)
def test_splitting_said_with_across_or_evenly(text) -> None:
    steps = moves(text, PLATES)
    assert len(steps) == 4 and {d for _, d in steps} == {"red plate", "white plate"}


def test_a_list_without_commas_before_the_top_is_the_stack_not_its_layers() -> None:
    steps = moves("stack the square the pentagon and the hexagon with the square on top", CORNERS)
    assert len(steps) == 2 and steps[-1][0] == "square block"
    assert "triangle block" not in {a for step in steps for a in step}


def test_dont_move_this_or_that_keeps_both() -> None:
    steps = moves("dont move the a or the h, just put the other two in the box", LETTERS)
    assert set(steps) == {("letter F block", "box"), ("letter P block", "box")}


def test_lined_up_in_front_of_it_after_a_placement() -> None:
    steps = moves("put the chips in the box and line the other snacks up in front of it", SNACKS)
    assert steps[0] == ("bag of chips", "box")
    assert all(step[1:] == ("box", "front") for step in steps[1:]) and len(steps) == 4


def test_the_other_two_are_of_the_kind_said_before() -> None:
    obs = scene("apple", "banana", "square_block", "pentagon_block", "hexagon_block", "plate",
                "box")  # fmt: skip
    steps = moves("put the biggest block in the box and the other two on the plate", obs)
    assert [d for _, d in steps].count("plate") == 2
    assert {o for o, _ in steps} == {"square block", "pentagon block", "hexagon block"}


def test_an_exception_named_by_colour_and_kind_is_found_by_its_description() -> None:
    # no 'blue block' in the catalog sense here: the blue one is the pentagon
    obs = scene("apple", "banana", "square_block", "pentagon_block", "hexagon_block", "plate")
    steps = moves("Put everything on the plate except the blue block and the banana.", obs)
    assert {o for o, _ in steps} == {"apple", "square block", "hexagon block"}


def test_an_object_sunk_a_little_into_the_table_is_on_it() -> None:
    from pfea_cli.knowledge.geometry import on_table

    pear = ObjectView("pear", "pear", "fruit", "green", (0.7, -0.24, 0.03), (0.69, -0.28, -0.02),
                      (0.78, -0.2, 0.077))  # fmt: skip
    assert on_table(pear, [])
    raised = ObjectView("pear", "pear", "fruit", "green", (0.7, -0.24, 0.08), (0.69, -0.28, 0.03),
                        (0.78, -0.2, 0.127))  # fmt: skip
    assert not on_table(raised, [])


def test_the_other_one_is_one_and_not_one_already_named() -> None:
    plan = RulesBrain().plan("put the other one in the box", TOOLS)
    assert not plan.steps and plan.choices  # asked which, nothing moved
    steps = moves("put the triangle on the square and the other block on the hexagon", CORNERS)
    assert steps == [("triangle block", "square block"), ("pentagon block", "hexagon block")]


def test_a_word_the_grammar_rewrites_is_no_near_miss_of_an_absent_object() -> None:
    from pfea_cli.language import near_miss

    text, fixes = near_miss.correct("put each block in a bowl, one block per bowl", BLOCKS, 0.34)
    assert "pear" not in text and not fixes  # 'per' is 'one in each', not the pear
    assert near_miss.correct("put the pair on the plate", BLOCKS, 0.34)[0].endswith(
        "pear on the plate"
    )


def test_right_at_the_top_is_the_top() -> None:
    said = "build a tower with the P at the bottom, the H on it, then the F, and the A right at"
    steps = moves(said + " the top? Thanks.", LETTERS)
    assert steps == [("letter H block", "letter P block"), ("letter F block", "letter H block"),
                     ("letter A block", "letter F block")]  # fmt: skip
