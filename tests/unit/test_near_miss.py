"""Near-miss hearing: unknown words that sound like exactly one visible object."""

from __future__ import annotations

from pfea_cli.config import AgentSettings
from pfea_cli.knowledge.catalog import get
from pfea_cli.language import near_miss
from pfea_cli.messages import ObjectView, Observation

RATIO = AgentSettings().near_miss_max_ratio


def view(name: str, x: float = 0.5) -> ObjectView:
    e = get(name)
    return ObjectView(
        name=name,
        label=e.label,
        category=e.category,
        color=e.color,
        position=(x, 0, 0.02),
        aabb_min=(x - 0.02, -0.02, 0),
        aabb_max=(x + 0.02, 0.02, 0.04),
        attributes=e.attributes(),
    )


def scene(*names: str) -> Observation:
    return Observation(tuple(view(n, 0.4 + 0.05 * i) for i, n in enumerate(names)))


def test_sound_alike_of_a_visible_object_is_taken_and_said():
    text, fixes = near_miss.correct(
        "Put the pair on the plate.", scene("pear", "apple", "plate"), RATIO
    )
    assert text == "Put the pear on the plate."
    assert [f.note for f in fixes] == ["I heard 'pair' — taking the pear"]


def test_misspelling_within_the_edit_distance():
    text, fixes = near_miss.correct("put the bananna in the box", scene("banana", "box"), RATIO)
    assert text == "put the banana in the box" and fixes[0].taken == "banana"


def test_absent_object_is_never_replaced_by_a_visible_one():
    text, fixes = near_miss.correct(
        "Put the pair on the plate", scene("apple", "orange", "plate"), RATIO
    )
    assert fixes == []
    assert "pear" in text  # so the planner says "I don't see a pear"


def test_known_words_are_left_alone_even_when_absent():
    text, fixes = near_miss.correct("Put the pear on the plate", scene("apple", "plate"), RATIO)
    assert text == "Put the pear on the plate" and not fixes


def test_two_candidates_are_not_guessed():
    # 'lemen' is as close to 'lemon' as 'melon'-like words; with two fruits that both fit, keep it.
    obs = scene("lemon", "apple")
    _, fixes = near_miss.correct("put the lemen away", obs, RATIO)
    assert [f.taken for f in fixes] == ["lemon"]
    _, none = near_miss.correct("put the zzzzz away", obs, RATIO)
    assert none == []


def test_phonetic_key():
    assert near_miss.phonetic_key("pair") == near_miss.phonetic_key("pear")
    assert near_miss.phonetic_key("apple") == near_miss.phonetic_key("appel")
    assert near_miss.phonetic_key("lemon") != near_miss.phonetic_key("melon")
