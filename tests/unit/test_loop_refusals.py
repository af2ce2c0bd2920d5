"""Issue 15 items 2 and 8 in the loop itself, with a scripted brain: code the sandbox refuses is
recorded with its reason and never counts as done, whatever the evaluator says; a skill that
raises is a failed step, not a traceback."""

from __future__ import annotations

import json

from pfea_cli.agent.loop import AgentLoop
from pfea_cli.messages import Observation, Plan, Program, Step, Verdict
from tests.unit.test_sandbox import RecordingSkills


class Scripted:
    """A brain whose converter always answers `code` and whose evaluator always says done."""

    name = "scripted"

    def __init__(self, code: str) -> None:
        self.code = code
        self.feedback: list[str] = []

    def plan(self, instruction, obs, feedback=""):
        step = Step("Put the apple on the plate.", "pick_place", ("apple", "plate"))
        return Plan((step,), "the apple is on the plate", goal=({"pred": "on"},))

    def convert(self, step, index, obs, feedback=""):
        self.feedback.append(feedback)
        return Program(index, self.code)

    def evaluate(self, plan, obs):
        return Verdict(True, "the apple is on the plate")


class Still:
    def observe(self) -> Observation:
        return Observation(())


def test_refused_twice_and_a_complete_verdict_is_not_success():
    brain, skills, lines = Scripted("vlamove.pick_place(5, 0)"), RecordingSkills(), []
    result = AgentLoop(brain, skills, Still(), 2, report=lines.append).run("apple on plate")
    assert not result.success and skills.calls == []
    assert result.message.startswith("I gave up after 2 attempts; still left: none of the steps")
    for attempt in result.attempts:
        assert attempt.programs == [] and attempt.results == []
        assert [r.code for r in attempt.refused] == ["vlamove.pick_place(5, 0)"] * 2
        assert all("`obj` of vlamove.pick_place" in r.reason for r in attempt.refused)
    # the second conversion was told why the first was refused
    assert "`obj` of vlamove.pick_place" in brain.feedback[1]
    out = json.loads(json.dumps(result.to_json(), allow_nan=False))
    assert out["attempts"][0]["refused"][0] == {
        "step": 1,
        "code": "vlamove.pick_place(5, 0)",
        "reason": result.attempts[0].refused[0].reason,
    }
    assert any("refused unsafe code" in line for line in lines)
    assert not any(line.startswith("Done") for line in lines)


def test_a_skill_that_raises_is_a_failed_step_and_no_success():
    class Broken(RecordingSkills):
        def pick_place(self, obj, target):
            raise AttributeError("'NoneType' object has no attribute 'position'")

    lines: list[str] = []
    brain = Scripted('vlamove.pick_place("apple", "plate")')
    result = AgentLoop(brain, Broken(), Still(), 1, report=lines.append).run("apple on plate")
    (attempt,) = result.attempts
    (failed,) = attempt.results
    assert not failed.ok and "AttributeError" in failed.message
    assert attempt.programs[0].source == 'vlamove.pick_place("apple", "plate")'
    assert any(line.startswith("Step 1 of 1: pick_place failed unexpectedly") for line in lines)
    # every step failed: the evaluator's "complete" does not make it done
    assert not result.success and attempt.verdict == Verdict(False, "none of the steps succeeded")
