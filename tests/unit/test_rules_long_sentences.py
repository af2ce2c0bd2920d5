"""Long, chatty commands: greetings and closings ('hi there', 'thanks a lot', 'that'd be
great'), wishes ('i would like the apple to go next to the cup', 'the lemon can go on the white
plate'), 'right' opening a sentence (no side: 'right so i need the hammer and the wrench...'
moved only the wrench), 'next to the box on the left', and a tower told layer by layer ('the f
is on top of it')."""

from __future__ import annotations

import pytest

from tests.unit.test_rules_understanding import (
    BLOCKS,
    CORNERS,
    FRUIT,
    LETTERS,
    PLATES,
    TOOLS,
    moves,
    scene,
)


@pytest.mark.parametrize(
    "text, obs, expected",
    [
        ("hi there so what i would like is for you to take the apple and the strawberry and put "
         "them both on the red plate and then the lemon and the orange can go on the white plate "
         "thanks a lot", PLATES,
         {("apple", "red plate"), ("strawberry", "red plate"), ("lemon", "white plate"),
          ("orange", "white plate")}),
        ("okay could you please grab the pear first and put it on the plate and after that i "
         "would like the apple to go next to the cup but leave the orange exactly where it is "
         "thank you", FRUIT, {("pear", "plate"), ("apple", "cup", "")}),
        ("right so i need the hammer and the wrench in the box, the pliers can go next to the "
         "box on the left and please dont touch the screwdriver at all", TOOLS,
         {("hammer", "box"), ("wrench", "box"), ("pliers", "box", "left")}),
        ("could you maybe stack the letter a on top of the letter f and then if you can also put "
         "the h on top of the a thatd be great", LETTERS,
         {("letter A block", "letter F block"), ("letter H block", "letter A block")}),
        ("so what i want you to do is take the letter p and stack it on the letter h and then "
         "take the f and put it in the box", LETTERS,
         {("letter P block", "letter H block"), ("letter F block", "box")}),
    ],
)  # fmt: skip
def test_long_chatty_commands(text, obs, expected) -> None:
    assert set(moves(text, obs)) == expected


def test_a_tower_told_layer_by_layer() -> None:
    text = ("i would like you to stack the letters so that the a is at the bottom the f is on top "
            "of it then the h and finally the p at the very top")  # fmt: skip
    assert moves(text, LETTERS) == [
        ("letter F block", "letter A block"),
        ("letter H block", "letter F block"),
        ("letter P block", "letter H block"),
    ]


def test_the_curvy_bit_is_a_curve() -> None:
    got = moves("take the letter with the curvy bit and stick it on the f", LETTERS)
    assert got == [("letter P block", "letter F block")]


def test_mixing_them_up_so_each_sits_in_another_colour() -> None:
    got = moves("mix them up so every block sits in a bowl thats not its colour", BLOCKS)
    assert len(got) == 3 and all(o.split()[0] != b.split()[0] for o, b in got)


@pytest.mark.parametrize(
    "text, expected",
    [
        ("put the apple to the cups left", [("apple", "cup", "left")]),
        ("put the apple on the cup's left", [("apple", "cup", "left")]),
        ("plase put the apple on the plate", [("apple", "plate")]),
        ("pu the pear on the plate", [("pear", "plate")]),
        ("i'd really appreciate it if you could put the pear on the plate while leaving "
         "everything else exactly where it is", [("pear", "plate")]),
    ],
)  # fmt: skip
def test_sides_typos_and_manners(text, expected) -> None:
    assert moves(text, FRUIT) == expected


SNACKS_AND_BRUSH = scene("chips", "chocolate_bar", "cookie", "chewing_gum", "toothbrush", "box")


@pytest.mark.parametrize(
    "text, obs, expected",
    [
        ("here is what i need the lemon on the white plate", PLATES, {("lemon", "white plate")}),
        ("sort the blocks by putting each one into the bowl of the same colour", BLOCKS,
         {("red block", "red bowl"), ("green block", "green bowl"), ("blue block", "blue bowl")}),
        ("could you tidy up my desk by putting the hammer and the wrench in the box", TOOLS,
         {("hammer", "box"), ("wrench", "box")}),
        ("put the letters in the box but skip the h", LETTERS,
         {("letter A block", "box"), ("letter F block", "box"), ("letter P block", "box")}),
        ("can you pack up the tools", TOOLS,
         {("hammer", "box"), ("wrench", "box"), ("pliers", "box"), ("screwdriver", "box")}),
        ("put all the snacks in the box except the gum and the toothbrush should not be moved",
         SNACKS_AND_BRUSH,
         {("cookie", "box"), ("bag of chips", "box"), ("chocolate bar", "box")}),
    ],
)  # fmt: skip
def test_requests_wrapped_in_everyday_talk(text, obs, expected) -> None:
    assert set(moves(text, obs)) == expected


def test_a_tower_by_its_ranked_ends_is_of_all_of_them() -> None:
    got = moves("make a tower with the biggest at the bottom and the smallest on top", CORNERS)
    assert len(got) == 3
