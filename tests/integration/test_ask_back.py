"""Asking back: an ambiguous command gets a question; yes / a correction / no / silence."""

from __future__ import annotations

import pytest

from pfea_cli.agent.loop import AgentLoop
from pfea_cli.agent.rules import RulesBrain
from pfea_cli.config import Config
from pfea_cli.rigs.sim_rig import make_rig


@pytest.fixture(scope="module")
def rig():
    with make_rig(Config(), 5, 0) as r:  # two plates: red and white
        yield r


def run(rig, answers, instruction="Put the apple on the plate"):
    asked: list[str] = []
    replies = iter(answers)

    def ask(question: str):
        asked.append(question)
        return next(replies)

    before = rig.world.arm.motion_steps
    result = AgentLoop(RulesBrain(), rig.skills, rig.detector, 3, ask=ask).run(instruction)
    return result, asked, rig.world.arm.motion_steps - before


def on_plate(rig, plate: str) -> bool:
    from pfea_cli.knowledge import goals

    return goals.holds(
        rig.world.true_views(), [{"pred": "in", "objects": "apple", "container": plate}]
    )


def test_no_answer_cancels_without_moving(rig):
    result, asked, moved = run(rig, [None])
    assert asked == ["Which plate: the red plate or the white plate?"]
    assert not result.success and moved == 0 and result.message.startswith("Cancelled")


def test_an_unclear_answer_cancels_without_moving(rig):
    result, _, moved = run(rig, ["the blue one"])
    assert not result.success and moved == 0


def test_yes_takes_the_first_reading(rig):
    result, asked, _ = run(rig, ["yes"])
    assert len(asked) == 1 and result.success and on_plate(rig, "red_plate")
    assert result.heard_as == "Put the apple on the red plate"


def test_a_correction_names_the_other_one(rig):
    result, _, _ = run(rig, ["no, the white one"])
    assert result.success and on_plate(rig, "white_plate")


def test_no_question_without_an_asker(rig):
    result = AgentLoop(RulesBrain(), rig.skills, rig.detector, 3).run("Put the apple on the plate")
    assert not result.success and "which plate" in result.message.lower()
