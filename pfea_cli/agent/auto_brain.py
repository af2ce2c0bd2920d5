"""The `auto` brain: the embedded rules brain first, the LLM only for what it cannot read.

When the rules parser cannot account for every phrase of an instruction (language.Unclear) and
an LLM is configured, the `openai` brain plans it instead and the plan's note says so. If the
LLM is unavailable or finds no plan either, the rules brain's answer stands: it names the words
it did not understand, or asks. Ambiguities the rules parser found ("which plate?") and objects
it could not find stay with the rules brain: there the words were understood. Converting and
judging follow whichever brain made the plan.
"""

from __future__ import annotations

import logging
import time
from dataclasses import replace
from typing import Any

from pfea_cli.agent.brain import Brain, BrainError, clip
from pfea_cli.agent.llm import LlmCancelled, LlmError
from pfea_cli.agent.rules import RulesBrain
from pfea_cli.language.frames import Unclear
from pfea_cli.language.parser import parse
from pfea_cli.messages import Observation, Plan, Program, Step, Verdict

log = logging.getLogger(__name__)

RETRY_DOWN_S = 60.0
"""After the LLM was unavailable, instructions go straight to the rules brain for this long."""


class AutoBrain:
    name = "auto"

    def __init__(self, rules: RulesBrain, llm: Brain, model: str = "the LLM") -> None:
        self.rules = rules
        self.llm = llm
        self.model = model
        self.active: Brain = rules
        """The brain whose plan is being carried out (it converts and judges it)."""
        self._down_until = 0.0

    @property
    def llm_calls(self) -> list[Any]:
        return list(getattr(self.llm, "llm_calls", []))

    def stop(self) -> None:
        halt = getattr(self.llm, "stop", None)
        if halt is not None:
            halt()

    def plan(self, instruction: str, obs: Observation, feedback: str = "") -> Plan:
        plan = self.rules.plan(instruction, obs, feedback)
        self.active = self.rules
        if plan.steps or plan.goal or plan.choices or not _unclear(instruction):
            return plan
        if time.monotonic() < self._down_until:
            return plan
        try:
            llm_plan = self.llm.plan(instruction, obs, feedback)
        except LlmCancelled:
            raise
        except LlmError as exc:
            self._down_until = time.monotonic() + RETRY_DOWN_S
            log.warning("auto brain: the LLM is unavailable (%s)", exc)
            note = f"The LLM is unavailable ({clip(exc, 80)}); I use the built-in planner."
            return _with_note(plan, note)
        except BrainError as exc:
            log.warning("auto brain: the LLM found no usable plan (%s)", exc)
            return plan
        if not llm_plan.steps and not llm_plan.goal:
            log.info("auto brain: the LLM has no plan either (%s)", llm_plan.message)
            return plan
        self.active = self.llm
        note = f"The built-in planner did not understand all of that; {self.model} planned it."
        return _with_note(llm_plan, note)

    def convert(self, step: Step, index: int, obs: Observation, feedback: str = "") -> Program:
        return self.active.convert(step, index, obs, feedback)

    def evaluate(self, plan: Plan, obs: Observation) -> Verdict:
        return self.active.evaluate(plan, obs)


def _unclear(instruction: str) -> bool:
    try:
        parse(instruction)
    except Unclear:
        return True
    return False


def _with_note(plan: Plan, note: str) -> Plan:
    return replace(plan, note=f"{plan.note} {note}".strip())
