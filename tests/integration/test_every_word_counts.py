"""The language invariant: every content word of an instruction ends up in the plan, or pfea
refuses naming the words it did not understand. Tested by mutation: correct instructions with an
unknown object, destination, relation or qualifier slipped in must move nothing."""

from __future__ import annotations

import pytest

from pfea_cli.agent.rules import RulesBrain
from pfea_cli.config import Config
from pfea_cli.language.frames import Unclear
from pfea_cli.language.parser import parse
from pfea_cli.messages import Observation
from pfea_cli.sim.scenes import build_scene

CORRECT = [
    "Put the apple and the pear on the plate.",
    "put the banana behind the cup",
    "Put all the fruits on the plate except the orange",
    "pick up the apple and put it on the plate",
    "put the pear on the plate, then do the same with the banana",
    "could you put the orange to the left of the cup please",
]
MUTATIONS = {
    "unknown object": ("the apple", "the zorble"),
    "unknown qualifier": ("the plate", "the glimmering plate"),
    "unknown destination": ("on the plate", "on the zorble"),
    "unknown reference": ("the cup", "the zorble"),
    "impossible destination": ("on the plate", "on the floor"),
    "unknown relation": ("on the plate", "under the plate"),
    "extra clause": (" the ", " the zorble and the "),
}


@pytest.fixture(scope="module")
def scene4() -> Observation:
    world = build_scene(Config(), 4, 0)
    try:
        return Observation(tuple(world.true_views()))
    finally:
        world.close()


def test_the_correct_instructions_are_planned(scene4: Observation) -> None:
    for text in CORRECT:
        plan = RulesBrain().plan(text, scene4)
        assert plan.steps, (text, plan.message)


@pytest.mark.parametrize("kind", sorted(MUTATIONS))
def test_a_word_pfea_does_not_understand_moves_nothing(kind: str, scene4: Observation) -> None:
    old, new = MUTATIONS[kind]
    mutated = [t.replace(old, new, 1) for t in CORRECT if old in t]
    assert mutated, kind
    for text in mutated:
        plan = RulesBrain().plan(text, scene4)
        assert not plan.steps, (text, [s.text for s in plan.steps])
        assert plan.message, text


def test_the_refusal_names_the_word() -> None:
    with pytest.raises(Unclear) as err:
        parse("put the glimmering apple on the plate")
    assert "glimmering" in str(err.value)
    with pytest.raises(Unclear) as err:
        parse("put the apple under the plate")
    assert "under" in str(err.value)
