"""Questions whose answer completes the instruction: 'Which object do you mean by "it"?' and
'Where should I put the apple?' are asked, and the answer is carried out; no answer cancels."""

from __future__ import annotations

import pytest

from pfea_cli.agent.loop import AgentLoop
from pfea_cli.agent.rules import RulesBrain
from pfea_cli.config import Config
from pfea_cli.knowledge import goals
from pfea_cli.rigs.sim_rig import make_rig


@pytest.fixture
def rig():
    with make_rig(Config(), 10, 0) as r:  # a plate and a box: no default place for an apple
        yield r


def run(rig, instruction, answers):
    asked: list[str] = []
    replies = iter(answers)

    def ask(question: str):
        asked.append(question)
        return next(replies, None)

    before = rig.world.arm.motion_steps
    result = AgentLoop(RulesBrain(), rig.skills, rig.detector, 3, ask=ask).run(instruction)
    return result, asked, rig.world.arm.motion_steps - before


def test_it_without_an_antecedent_is_asked_about(rig):
    result, asked, moved = run(rig, "put it in the box", ["the banana"])
    assert asked == ["Which object do you mean by 'it'?"]
    assert result.success and moved > 0
    clause = {"pred": "in", "objects": "banana", "container": "box"}
    assert goals.holds(rig.world.true_views(), [clause])


def test_where_is_asked_and_the_answer_completes_it(rig):
    result, asked, _ = run(rig, "pick up the apple", ["on the plate"])
    assert asked == ["Where should I put the apple?"]
    assert result.success
    clause = {"pred": "in", "objects": "apple", "container": "plate"}
    assert goals.holds(rig.world.true_views(), [clause])


def test_no_answer_cancels_and_nothing_moves(rig):
    result, asked, moved = run(rig, "put it in the box", [])
    assert asked and not result.success and moved == 0
    assert "nothing moved" in result.message
