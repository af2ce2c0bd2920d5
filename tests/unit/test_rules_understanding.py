"""The rules brain on everyday phrasings, on hand-built scenes: what it moves, where to, and
what it leaves alone. Each case is a kind of sentence, not one sentence: negated attributes,
exceptions that name the destination, subjects that stay, 'there' after a move not wanted,
tags said as nouns, what a tool is for, counted sides, the letter after another, 'on it' for
an object just named, and a count per destination."""

from __future__ import annotations

import pytest

from pfea_cli.agent.rules import RulesBrain
from pfea_cli.knowledge.catalog import get
from pfea_cli.messages import ObjectView, Observation


def view(name: str, x: float, y: float) -> ObjectView:
    e = get(name)
    sx, sy = e.footprint_m
    sz = 0.04
    return ObjectView(
        name, e.label, e.category, e.color, (x, y, sz / 2), (x - sx / 2, y - sy / 2, 0.0),
        (x + sx / 2, y + sy / 2, sz), attributes=e.attributes(),
    )  # fmt: skip


def scene(*names: str) -> Observation:
    """The objects in a row, 15 cm apart, left to right as listed."""
    return Observation(tuple(view(n, 0.5, -0.45 + 0.15 * k) for k, n in enumerate(names)))


BLOCKS = scene("red_block", "green_block", "blue_block", "red_bowl", "green_bowl", "blue_bowl")
FRUIT = scene("apple", "banana", "orange", "pear", "plate", "cup")
PLATES = scene("apple", "lemon", "strawberry", "orange", "red_plate", "white_plate")
SNACKS = scene("chips", "chocolate_bar", "cookie", "chewing_gum", "box")
LETTERS = scene("letter_a", "letter_f", "letter_h", "letter_p", "box")
CORNERS = scene("triangle_block", "square_block", "pentagon_block", "hexagon_block")
TOOLS = scene("hammer", "screwdriver", "wrench", "pliers", "box")


def moves(text: str, obs: Observation) -> list[tuple[str, ...]]:
    plan = RulesBrain().plan(text, obs)
    assert plan.steps, plan.message
    return [tuple(s.args) for s in plan.steps]


@pytest.mark.parametrize(
    "text, obs, expected",
    [
        ("put the block that isn't red or blue in the red bowl", BLOCKS,
         [("green block", "red bowl")]),
        ("put the block that is neither red nor green in the red bowl", BLOCKS,
         [("blue block", "red bowl")]),
        ("put the strawberry on the plate that isn't red", PLATES,
         [("strawberry", "white plate")]),
        ("put the red block in the bowl that is not red or green", BLOCKS,
         [("red block", "blue bowl")]),
    ],
)  # fmt: skip
def test_a_negated_colour_excludes_it(text, obs, expected) -> None:
    assert moves(text, obs) == expected


def test_an_exception_list_that_names_the_destination_drops_all_of_it() -> None:
    moved = moves("put everything except the cup and the plate on the plate", FRUIT)
    assert sorted(m[0] for m in moved) == ["apple", "banana", "orange", "pear"]
    assert {m[1] for m in moved} == {"plate"}


@pytest.mark.parametrize(
    "text",
    [
        "the banana goes on the plate and the pear stays put",
        "put the banana on the plate; the pear should stay where it is",
        "put the banana on the plate but the pear remains where it is",
        "put the banana on the plate, keep your hands off the pear",
    ],
)
def test_a_subject_that_stays_is_kept(text) -> None:
    plan = RulesBrain().plan(text, FRUIT)
    assert [tuple(s.args) for s in plan.steps] == [("banana", "plate")]
    unmoved = [g for g in plan.goal if g["pred"] == "unmoved"]
    assert any("pear" in g["objects"] for g in unmoved), plan.goal


def test_two_subjects_that_stay_are_not_moved() -> None:
    tools = scene("hammer", "screwdriver", "cup", "banana", "box")
    moved = moves("put the tools in the box, the cup and the banana stay", tools)
    assert sorted(m[0] for m in moved) == ["hammer", "screwdriver"]


def test_there_after_a_move_not_wanted_is_its_destination() -> None:
    assert moves("dont put the banana on the plate, put the pear there", FRUIT) == [
        ("pear", "plate")
    ]


def test_a_tag_said_as_a_noun_means_all_of_them() -> None:
    moved = moves("put the sweets in the box but not the gum", SNACKS)
    assert sorted(m[0] for m in moved) == ["chocolate bar", "cookie"]  # not the salty chips
    candy = moves("put the candy in the box", SNACKS)
    assert sorted(m[0] for m in candy) == ["chewing gum", "chocolate bar", "cookie"]


def test_what_a_tool_is_for_in_any_verb_form() -> None:
    for text in ("put the thing for turning screws in the box",
                 "put the thing you turn screws with in the box"):  # fmt: skip
        assert moves(text, TOOLS) == [("screwdriver", "box")]


@pytest.mark.parametrize(
    "text, expected",
    [("put the block with four sides on the hexagon", ("square block", "hexagon block")),
     ("put the block with three corners on the square", ("triangle block", "square block"))],
)  # fmt: skip
def test_counted_sides_or_corners(text, expected) -> None:
    assert moves(text, CORNERS) == [expected]


def test_the_letter_after_another_is_the_next_one_on_the_table() -> None:
    assert moves("put the letter that comes after G in the box", LETTERS) == [
        ("letter H block", "box")
    ]
    assert moves("put the letter before H in the box", LETTERS) == [("letter F block", "box")]
    assert len(moves("put the letters after B in the box", LETTERS)) == 3


def test_on_it_is_the_object_the_description_measured_from() -> None:
    assert moves("put the fruit that is furthest from the plate on it", FRUIT) == [
        ("apple", "plate")
    ]


def test_a_count_per_destination_after_a_comma() -> None:
    for text in ("put the fruits on the plates, two on each",
                 "put the fruit on the plates, two on each plate"):  # fmt: skip
        moved = moves(text, PLATES)
        assert sorted(m[1] for m in moved) == ["red plate"] * 2 + ["white plate"] * 2


def test_short_typos_that_drop_one_letter() -> None:
    assert moves("put the aple on the plat", FRUIT) == [("apple", "plate")]
    assert moves("put the gren block in the red bowl", BLOCKS) == [("green block", "red bowl")]
    plan = RulesBrain().plan("put the bana on the plate", FRUIT)  # two letters short: asked
    assert not plan.steps and "'bana'" in plan.message


def test_a_sequence_without_verbs_and_there_too() -> None:
    moved = moves("first the banana on the plate, then the pear, and finally the apple next "
                  "to the cup", FRUIT)  # fmt: skip
    assert moved[0] == ("banana", "plate") and moved[-1] == ("apple", "cup", "")
    tools = scene("hammer", "screwdriver", "wrench", "cup", "box")
    moved = moves("I need the hammer and the wrench in the box, and the screwdriver can go "
                  "there too, but don't touch the cup", tools)  # fmt: skip
    assert sorted(m[0] for m in moved) == ["hammer", "screwdriver", "wrench"]


BLOCK_BOWLS = BLOCKS


def test_biggest_first_is_the_biggest_at_the_bottom_by_volume() -> None:
    moved = moves("stack the hexagon, pentagon and square, biggest first", CORNERS)
    assert moved == [("pentagon block", "hexagon block"), ("square block", "pentagon block")]


@pytest.mark.parametrize(
    "text",
    ["can you stack the blocks into one pile", "put the blocks in a stack",
     "stack the blocks with the hexagon at the very bottom"],
)  # fmt: skip
def test_a_pile_said_as_a_place_is_a_stack(text) -> None:
    moved = moves(text, CORNERS)
    assert len(moved) == 3 and all(len(m) == 2 for m in moved)
    bases = {m[1] for m in moved}
    tops = {m[0] for m in moved}
    assert len(bases - tops) == 1  # one block stays at the bottom


def test_on_it_after_a_block_on_a_block_is_the_top_of_the_pile() -> None:
    assert moves("put the square on the hexagon and the triangle on it", CORNERS) == [
        ("square block", "hexagon block"), ("triangle block", "square block")]  # fmt: skip
    assert moves("put the pentagon on the hexagon and then put the square on top of that",
                 CORNERS)[-1] == ("square block", "pentagon block")  # fmt: skip
    plates = moves("put the apple on the plate and then the orange on it", FRUIT)
    assert plates == [("apple", "plate"), ("orange", "plate")]  # a plate holds both


def test_the_red_one_that_could_be_a_bowl_or_a_block_is_asked() -> None:
    plan = RulesBrain().plan("put the blue block on top of the red one", BLOCK_BOWLS)
    assert not plan.steps and set(plan.choices) == {"red bowl", "red block"}


@pytest.mark.parametrize(
    "text, obs, expected",
    [
        ("get rid of the chewing gum", SNACKS, [("chewing gum", "box")]),
        ("throw away the cookie and the chips", SNACKS,
         [("cookie", "box"), ("bag of chips", "box")]),
        # said twice (the tidy verb, then where): done once
        ("get rid of the chewing gum, put it in the box", SNACKS, [("chewing gum", "box")]),
    ],
)  # fmt: skip
def test_getting_rid_of_a_thing_puts_it_away(text, obs, expected) -> None:
    assert sorted(moves(text, obs)) == sorted(expected)


@pytest.mark.parametrize(
    "text",
    ["put the letters that look the same in a mirror in the box",
     "put the mirror-symmetric letters in the box", "put the symmetrical letters in the box"],
)  # fmt: skip
def test_mirror_symmetry_is_symmetry(text) -> None:
    assert sorted(moves(text, LETTERS)) == [("letter A block", "box"), ("letter H block", "box")]


@pytest.mark.parametrize("where", ["on the desk", "on the table", ""])
def test_a_row_on_the_desk_is_a_row_on_the_table(where) -> None:
    tools = scene("hammer", "box", "screwdriver", "wrench", "pliers")
    plan = RulesBrain().plan(f"line up the tools {where}", tools)
    assert plan.steps, plan.message
    assert {s.skill for s in plan.steps} == {"put_near"}
    assert all(s.args[0] in ("hammer", "screwdriver", "wrench", "pliers") for s in plan.steps)


def test_a_count_said_once_carries_to_the_next_one() -> None:
    text = "put the shape with three corners on top of the one with four"
    plan = RulesBrain().plan(text, CORNERS)
    assert [(s.skill, *s.args) for s in plan.steps] == [
        ("stack_on", "triangle block", "square block")
    ]


def test_a_count_of_nothing_is_asked_not_guessed() -> None:
    plan = RulesBrain().plan("put the triangle on the one with four", CORNERS)
    assert not plan.steps and "with four' what?" in plan.message


def test_everything_else_with_a_tag_is_the_rest_of_them() -> None:
    things = scene("chips", "chocolate_bar", "cookie", "chewing_gum", "toothbrush", "box")
    got = moves("put the cookie and everything else edible in the box", things)
    assert sorted(got) == [("bag of chips", "box"), ("chocolate bar", "box"), ("cookie", "box")]


MIXED = scene("pentagon_block", "triangle_block", "hexagon_block", "square_block")


@pytest.mark.parametrize(
    "text, obs_name, first",
    [
        ("put the letters in alphabetical order", "LETTERS", "letter A block"),
        ("arrange the letters in alphabetical order", "LETTERS", "letter A block"),
        ("order the blocks by number of corners", "MIXED", "triangle block"),
        ("put the blocks in order of their number of corners, most first", "MIXED",
         "hexagon block"),
    ],
)  # fmt: skip
def test_an_order_with_no_place_is_a_row(text, obs_name, first) -> None:
    plan = RulesBrain().plan(text, globals()[obs_name])
    assert plan.steps and {s.skill for s in plan.steps} == {"put_near"}, plan.message
    assert first in plan.steps[0].args or first in plan.steps[-1].args


def test_a_move_with_a_place_and_an_order_is_not_a_row() -> None:
    plan = RulesBrain().plan("put the fruits on the plate in order of size", FRUIT)
    assert not any(s.skill == "put_near" for s in plan.steps)


def test_the_other_plate_after_one_plate() -> None:
    got = moves("put the strawberry on one plate and the lemon on the other", PLATES)
    assert sorted(got) == [("lemon", "white plate"), ("strawberry", "red plate")] or sorted(
        got
    ) == [("lemon", "red plate"), ("strawberry", "white plate")]


def test_closer_to_is_a_place_when_no_other_is_said() -> None:
    plan = RulesBrain().plan("bring the apple closer to the cup", scene("apple", "plate", "cup"))
    assert [(s.skill, s.args[:2]) for s in plan.steps] == [("put_near", ("apple", "cup"))]


@pytest.mark.parametrize(
    "text, expected",
    [
        ("put the block that is the colour of grass in the blue bowl",
         ("green block", "blue bowl")),
        ("put the block with the same colour as the sky in the red bowl",
         ("blue block", "red bowl")),
        ("put the red block in the bowl the colour of the sky", ("red block", "blue bowl")),
    ],
)  # fmt: skip
def test_a_colour_said_by_a_thing_of_that_colour(text, expected) -> None:
    assert moves(text, BLOCKS) == [expected]


def test_starting_with_puts_that_one_at_the_bottom() -> None:
    plan = RulesBrain().plan(
        "put the blocks one on top of another, starting with the one with most corners", CORNERS
    )
    assert plan.steps and plan.steps[0].args[1] == "hexagon block"
    assert all(s.skill == "stack_on" for s in plan.steps)


def test_sour_and_what_you_can_see() -> None:
    assert moves("put the sour fruit on the red plate", PLATES) == [("lemon", "red plate")]
    got = moves("put the last letter of the alphabet you can see in the box", LETTERS)
    assert got == [("letter P block", "box")]


def test_an_order_word_inside_a_description_is_not_a_row() -> None:
    """'four-sided' is read as an order word; with a place said it is a move, not a row (it
    was lined up and reported Done)."""
    plan = RulesBrain().plan("Put the five-sided one on top of the four-sided one.", CORNERS)
    assert [(s.skill, *s.args) for s in plan.steps] == [
        ("stack_on", "pentagon block", "square block")
    ]


def test_the_second_from_the_left() -> None:
    row = scene("orange", "apple", "banana", "plate", "pear")  # left to right as listed
    assert moves("put the second fruit from the left on the plate", row) == [("apple", "plate")]
    assert moves("put the third fruit from the right on the plate", row) == [("apple", "plate")]
    plan = RulesBrain().plan("put the fifth fruit from the left on the plate", row)
    assert not plan.steps and "only 4" in plan.message


@pytest.mark.parametrize(
    "text, expected",
    [
        ("put the lemon on the red plate and the orange on the same one",
         [("lemon", "red plate"), ("orange", "red plate")]),
        ("put the orange on the white plate and the strawberry on that plate too",
         [("orange", "white plate"), ("strawberry", "white plate")]),
        ("put the orange on the white plate and the strawberry in the same place",
         [("orange", "white plate"), ("strawberry", "white plate")]),
    ],
)  # fmt: skip
def test_the_same_place_is_the_place_just_used(text, expected) -> None:
    assert moves(text, PLATES) == expected


def test_on_top_of_it_after_a_block_went_in_the_box_is_on_that_block() -> None:
    things = scene("hexagon_block", "pentagon_block", "apple", "banana", "box")
    plan = RulesBrain().plan("put the hexagon in the box and the pentagon on top of it", things)
    assert [(s.skill, *s.args) for s in plan.steps] == [
        ("pick_place", "hexagon block", "box"),
        ("stack_on", "pentagon block", "hexagon block"),
    ]
    got = moves("put the apple in the box and the banana on top of it", things)
    assert got == [("apple", "box"), ("banana", "box")]  # an apple holds nothing up


def test_left_hand_side() -> None:
    plan = RulesBrain().plan("put the banana on the left hand side of the box", TOOLS_AND_BANANA)
    assert [(s.skill, *s.args) for s in plan.steps] == [("put_near", "banana", "box", "left")]


TOOLS_AND_BANANA = scene("hammer", "box", "banana")


@pytest.mark.parametrize(
    "text, bottom",
    [("stack the blocks, the square first", "square block"),
     ("stack the blocks with the triangle first", "triangle block")],
)  # fmt: skip
def test_the_block_named_first_is_the_bottom(text, bottom) -> None:
    plan = RulesBrain().plan(text, CORNERS)
    assert plan.steps and all(s.skill == "stack_on" for s in plan.steps), plan.message
    assert plan.steps[0].args[1] == bottom


def test_first_after_a_name_says_when() -> None:
    got = moves("put the apple on the plate first, then the pear", FRUIT)
    assert sorted(got) == [("apple", "plate"), ("pear", "plate")]


@pytest.mark.parametrize(
    "text, obs, expected",
    [
        ("puth the appel on the plaet", FRUIT, [("apple", "plate")]),
        ("put the bleu block in the read bowl", BLOCKS, [("blue block", "red bowl")]),
        ("okay so first I want the apple on the plate, then the pear", FRUIT,
         [("apple", "plate"), ("pear", "plate")]),
    ],
)  # fmt: skip
def test_short_typos_homophones_and_an_opening_first(text, obs, expected) -> None:
    assert sorted(moves(text, obs)) == sorted(expected)


DESK = scene("marker", "box", "eraser", "tape_roll", "binder_clip", "stapler")  # none yet as said


@pytest.mark.parametrize(
    "text, expected",
    [
        # the same side twice: a row, 'that' / 'its' is the one just placed
        ("put the eraser to the left of the marker and the clip to the left of that",
         [("eraser", "marker", "left"), ("metal clip", "eraser", "left")]),
        ("put the stapler to the right of the marker, then the tape roll to its right",
         [("stapler", "marker", "right"), ("tape roll", "stapler", "right")]),
        # another side: 'it' stays the anchor
        ("put the clip in front of the box and the eraser behind it",
         [("metal clip", "box", "front"), ("eraser", "box", "behind")]),
        ("move the marker so it's to the right of the tape roll",
         [("marker", "tape roll", "right")]),
    ],
)  # fmt: skip
def test_sides_with_pronouns(text, expected) -> None:
    assert moves(text, DESK) == expected


def test_a_block_is_any_block_not_the_letter_a() -> None:
    things = scene("letter_a", "red_block", "green_block", "red_bowl", "box")
    got = moves("put a block in the box", things)
    assert len(got) == 1 and got[0][0] in ("red block", "green block")
    assert moves("put the a block in the box", things) == [("letter A block", "box")]


def test_the_middle_one_and_the_robots_side() -> None:
    row = scene("red_block", "green_block", "blue_block", "red_bowl")
    assert moves("put the middle block in the red bowl", row) == [("green block", "red bowl")]
    assert moves("put the block in the middle in the red bowl", row) == [
        ("green block", "red bowl")
    ]
    plan = RulesBrain().plan("put the fruit in the middle on the plate", FRUIT)
    assert not plan.steps and "none is in the middle" in plan.message  # four fruits
    assert moves("put the lemon in the middle of the red plate", PLATES) == [("lemon", "red plate")]


def test_closest_to_the_robot_is_the_back_of_the_table() -> None:
    back = view("red_block", 0.35, 0.0)  # the robot's base is at x = 0
    front = view("blue_block", 0.65, 0.1)
    obs = Observation((back, front, view("red_bowl", 0.5, -0.3)))
    assert moves("put the block closest to the robot in the red bowl", obs) == [
        ("red block", "red bowl")
    ]
    assert moves("put the block nearest me in the red bowl", obs) == [("blue block", "red bowl")]


def test_the_rest_after_a_count_is_the_rest_of_that_kind() -> None:
    plates = scene("apple", "lemon", "strawberry", "orange", "soap", "red_plate", "white_plate")
    got = moves("put two fruits on the red plate and the rest on the white one", plates)
    assert len(got) == 4 and all(obj != "bar of soap" for obj, _ in got)  # the soap stays
    assert sum(dest == "red plate" for _, dest in got) == 2


def test_an_order_with_a_container_is_the_order_of_the_moves() -> None:
    got = moves("put the letters in the box in alphabetical order", LETTERS)
    assert [obj for obj, _ in got] == [
        "letter A block", "letter F block", "letter H block", "letter P block"
    ]  # fmt: skip
    got = moves("put the letters in the box in reverse alphabetical order", LETTERS)
    assert [obj for obj, _ in got][0] == "letter P block"


def test_a_differently_coloured_bowl() -> None:
    got = moves("put every block into a differently coloured bowl", BLOCKS)
    assert len(got) == 3 and all(o.split()[0] != d.split()[0] for o, d in got)


TOOLS4 = scene("hammer", "screwdriver", "wrench", "pliers", "box")


@pytest.mark.parametrize(
    "text, obs, expected",
    [
        # an elided clause before 'but X stays' is still a move (the pliers were kept: Done)
        ("put the hammer into the box and after that the pliers too but the wrench and "
         "screwdriver should stay on the table", TOOLS4, [("hammer", "box"), ("pliers", "box")]),
        # a correction's list goes on past 'and' (the orange went to the red plate: Done)
        ("put the two citrus fruits on the white plate, I mean the lemon and the orange, and "
         "the strawberry on the red plate", PLATES,
         [("lemon", "white plate"), ("orange", "white plate"), ("strawberry", "red plate")]),
        ("alright so what I need is for you to take the pear and put it on the plate and then "
         "grab the banana and put that one on the plate as well", FRUIT,
         [("banana", "plate"), ("pear", "plate")]),
        ("put the red block in the blue bowl, then the blue block in the green bowl, and last "
         "the green block goes in the red bowl", BLOCKS,
         [("blue block", "green bowl"), ("green block", "red bowl"), ("red block", "blue bowl")]),
        ("please put the letter F in the box and then the letter H too and that's it", LETTERS,
         [("letter F block", "box"), ("letter H block", "box")]),
    ],
)  # fmt: skip
def test_long_everyday_instructions(text, obs, expected) -> None:
    assert sorted(moves(text, obs)) == sorted(expected)


@pytest.mark.parametrize(
    "text, expected",
    [
        # 'corners' after a number is what the block has, not an order (it asked 'four what?')
        ("stack the block with 4 corners on the block with 6 corners",
         [("stack_on", "square block", "hexagon block")]),
        ("put the triangle on top of the square on top of the hexagon",
         [("stack_on", "square block", "hexagon block"),
          ("stack_on", "triangle block", "square block")]),
        ("stack the hexagon, the pentagon and the square, in that order",
         [("stack_on", "pentagon block", "hexagon block"),
          ("stack_on", "square block", "pentagon block")]),
    ],
)  # fmt: skip
def test_stacks_said_every_way(text, expected) -> None:
    plan = RulesBrain().plan(text, MIXED)
    assert [(s.skill, *s.args) for s in plan.steps] == expected, plan.message


@pytest.mark.parametrize("word", ["base", "bottom", "foundation"])
def test_as_the_base(word) -> None:
    plan = RulesBrain().plan(f"stack the blocks with the triangle as the {word}", MIXED)
    assert plan.steps and plan.steps[0].args[1] == "triangle block", plan.message


def test_on_the_plate_on_the_left_is_one_place() -> None:
    got = moves("put the apple on the plate on the left", PLATES)
    assert got == [("apple", "red plate")] or got == [("apple", "white plate")]
