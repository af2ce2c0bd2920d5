"""Grounding phrases to objects: exact names, aliases, colour + category, ambiguity, absence."""

from __future__ import annotations

import pytest

from pfea_cli.knowledge.catalog import get
from pfea_cli.messages import ObjectView, Observation
from pfea_cli.perception.grounding import GroundingError, ground, normalise

SCENE = (
    "apple", "lemon", "banana", "red_plate", "white_plate", "chips", "wrench", "cup",
    "red_block", "red_bowl", "letter_a", "box",
)  # fmt: skip


def view(name: str, x: float = 0.5) -> ObjectView:
    e = get(name)
    return ObjectView(
        name, e.label, e.category, e.color, (x, 0.0, 0.02), (x - 0.02, -0.02, 0.0),
        (x + 0.02, 0.02, 0.04), attributes=e.attributes(),
    )  # fmt: skip


@pytest.fixture(scope="module")
def obs() -> Observation:
    return Observation(tuple(view(n) for n in SCENE))


@pytest.mark.parametrize(
    "phrase, name",
    [
        ("the apple", "apple"),
        ("Red Block!", "red_block"),  # case, punctuation
        ("red_bowl", "red_bowl"),  # the catalog name itself
        ("letter A block", "letter_a"),  # the full label
        ("box", "box"),
    ],
)
def test_exact_names_and_labels(obs: Observation, phrase: str, name: str) -> None:
    assert ground(phrase, obs).name == name


@pytest.mark.parametrize(
    "phrase, name",
    [("spanner", "wrench"), ("the mug", "cup"), ("a red cube", "red_block"),
     ("letter a", "letter_a"), ("crisps", "chips"), ("the red dish", "red_plate")],
)  # fmt: skip
def test_aliases(obs: Observation, phrase: str, name: str) -> None:
    assert ground(phrase, obs).name == name


@pytest.mark.parametrize(
    "phrase, name",
    [("the red fruit", "apple"), ("white plates", "white_plate"), ("the tool", "wrench")],
)
def test_colour_and_category(obs: Observation, phrase: str, name: str) -> None:
    assert ground(phrase, obs).name == name


@pytest.mark.parametrize(
    "phrase, candidates",
    [
        ("the plate", ("red_plate", "white_plate")),
        ("the yellow fruit", ("lemon", "banana")),
        ("fruit", ("apple", "lemon", "banana")),
    ],
)
def test_ambiguity_asks_back_listing_the_candidates(
    obs: Observation, phrase: str, candidates: tuple[str, ...]
) -> None:
    with pytest.raises(GroundingError) as err:
        ground(phrase, obs)
    assert err.value.candidates == candidates
    message = str(err.value)
    assert message.startswith("which ") and message.endswith("?")
    for name in candidates:
        assert get(name).label in message


def test_ambiguity_message_reads_as_a_question(obs: Observation) -> None:
    with pytest.raises(GroundingError, match=r"^which plate: the red plate or the white plate\?$"):
        ground("the plate", obs)


@pytest.mark.parametrize(
    "phrase, message",
    [("the pear", "I don't see a pear"), ("an eggplant", "I don't see an eggplant")],
)
def test_absent_object(obs: Observation, phrase: str, message: str) -> None:
    with pytest.raises(GroundingError) as err:
        ground(phrase, obs)
    assert str(err.value) == message and err.value.candidates == ()


def test_exclude_removes_an_object_from_the_choice(obs: Observation) -> None:
    assert ground("the plate", obs, exclude=("red_plate",)).name == "white_plate"
    with pytest.raises(GroundingError, match="I don't see"):
        ground("apple", obs, exclude=("apple",))


def test_empty_phrase() -> None:
    with pytest.raises(GroundingError, match="no object named"):
        ground(" ?! ", Observation(()))
    assert normalise("  The  Red_Block. ") == "red block"


def test_a_fruit_named_like_a_colour_is_not_grounded_to_that_colour(obs: Observation) -> None:
    with pytest.raises(GroundingError, match="I don't see an orange"):
        ground("the orange", obs)
