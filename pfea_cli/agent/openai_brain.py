"""The `openai` brain: planner, converter and evaluator as prompts to one OpenAI-compatible model,
with everything that can be checked checked by pfea instead of asked again.

- Planner: one call (static prompt first, for the server's prefix cache) whose reply is held to a
  JSON schema where the server supports it: steps as skill calls over the labels in view, and the
  finished scene as goal predicates (knowledge/goals.py). The goal is completed (agent/llm_goal):
  each step's implied clause, the rules parser's goal when it understood the instruction too
  (`[agent] cross_check`), and `unmoved` for everything no step moves. A goal that moves objects
  the user never mentioned, or steps that disagree with it, go back to the planner once.
- Converter: a step whose skill and arguments name objects in view becomes code directly; only
  other steps cost a call.
- Evaluator: the goal's predicates on the perceived scene decide; the LLM is asked only when the
  goal cannot say it all, and its "not complete" is overruled when the scene shows the clauses it
  complains about hold (the verdict says so).

Replies are read tolerantly (code fences, prose around the object); an unusable one gets one
corrective retry that tells the model what was wrong, then a BrainError. Transport failures
come from the ChatModel as LlmError / LlmUnavailable (both BrainErrors) and are not retried here.
"""

from __future__ import annotations

import json
import logging
import re
import time
from collections.abc import Callable
from typing import Any

from pfea_cli.agent import llm_goal
from pfea_cli.agent.brain import BrainError, clip
from pfea_cli.agent.llm import ChatMessage, ChatModel, OpenAIChat
from pfea_cli.agent.llm_reply import (
    CONVERTER_SCHEMA,
    EVALUATOR_SCHEMA,
    Labels,
    Malformed,
    extract_json,
    parse_plan,
    parse_program_reply,
    parse_verdict,
    planner_schema,
)
from pfea_cli.agent.prompts import Prompt, Prompts
from pfea_cli.agent.rules import RulesBrain
from pfea_cli.config import Config
from pfea_cli.knowledge import goals
from pfea_cli.knowledge.geometry import DEFAULT_VIEW, View
from pfea_cli.messages import Observation, Plan, Program, Step, Verdict

__all__ = ["Malformed", "OpenAIBrain", "extract_json", "parse_plan", "parse_verdict"]

log = logging.getLogger(__name__)

_CORRECTION = (
    "Your reply could not be used: {reason}. Reply again with only the JSON object described "
    "above, starting with {{."
)
_DOUBT = "Check your plan: {reason}. Reply again with the whole JSON object, starting with {{."
_ARITY = {
    "pick_place": (2, 2),
    "stack_on": (2, 2),
    "put_near": (2, 3),
    "pick": (1, 1),
    "place": (1, 1),
    "home": (0, 0),
    "open_gripper": (0, 0),
    "close_gripper": (0, 0),
}
"""How many arguments each skill takes, for steps turned into code without the converter."""
_MOVES_WITH_SIDE = ("pick_place", "stack_on", "put_near")
_PAST = {"Put": "put", "Stack": "stacked", "Take": "took"}


Asked = set[str] | None
"""Names of the objects an instruction is about; None: it may be about anything."""


class _Doubtful(Exception):
    """A usable reply with something to send back once (the plan rides along)."""

    def __init__(self, reason: str, value: Any) -> None:
        super().__init__(reason)
        self.value = value


class OpenAIBrain:
    """Brain over a ChatModel (OpenAIChat in use, a scripted model in tests)."""

    name = "openai"
    cross_check: bool = True
    """When the rules parser understands the instruction too, check its goal besides the LLM's,
    and take its objects as what the user mentioned."""

    def __init__(
        self,
        cfg: Config,
        chat: ChatModel,
        *,
        prompts: Prompts | None = None,
        view: View = DEFAULT_VIEW,
    ) -> None:
        self.cfg = cfg
        self.chat = chat
        self.prompts = prompts or Prompts(cfg.agent.prompted, cfg.agent.prompts_dir or None)
        self.vision = cfg.llm.vision
        self.view = view
        self._asked: dict[str, tuple[tuple[dict[str, Any], ...], Asked]] = {}
        """instruction -> (the rules parser's goal, the objects it mentions), from the scene
        as it was when first planned."""

    @classmethod
    def from_config(cls, cfg: Config) -> OpenAIBrain:
        """The brain over OpenAIChat(cfg.llm); LlmError when the API key is missing."""
        return cls(cfg, OpenAIChat(cfg.llm))

    @property
    def llm_calls(self) -> list[Any]:
        """Every LLM call so far (agent.llm.CallStats), when the ChatModel keeps them."""
        return list(getattr(self.chat, "calls", []))

    def stop(self) -> None:
        cancel = getattr(self.chat, "cancel", None)
        if cancel is not None:
            cancel()

    def _images(self, obs: Observation) -> tuple[Any, ...]:
        return (obs.rgb,) if self.vision and obs.rgb is not None else ()

    def _ask(
        self,
        role: str,
        prompt: Prompt,
        images: tuple[Any, ...],
        parse: Callable[[str], Any],
        schema: dict[str, Any],
    ) -> Any:
        messages = [
            ChatMessage("system", prompt.static),
            ChatMessage("user", prompt.dynamic, images),
        ]
        reason, kept = "", None
        for attempt in (1, 2):
            started = time.perf_counter()
            reply = self.chat.complete(messages, schema=schema, role=role)
            seconds = time.perf_counter() - started
            log.debug("%s reply (%.2fs): %s", role, seconds, clip(reply, 2000))
            try:
                return parse(reply)
            except Malformed as exc:
                reason, template = str(exc), _CORRECTION
            except _Doubtful as doubt:
                if attempt == 2:
                    log.warning("%s still doubtful after a correction (%s)", role, doubt)
                    return doubt.value
                reason, template, kept = str(doubt), _DOUBT, doubt.value
            log.warning("%s reply not used (attempt %d of 2): %s", role, attempt, clip(reason, 300))
            messages += [
                ChatMessage("assistant", clip(reply, 2000)),
                ChatMessage("user", template.format(reason=reason)),
            ]
        if kept is not None:
            return kept
        raise BrainError(
            f"the {role}'s reply was unusable twice ({clip(reason, 300)}); "
            f'try another [llm] model, or [agent] brain = "rules"',
            replies=tuple(m.text for m in messages if m.role == "assistant"),
        )

    # --- planner -------------------------------------------------------------------------

    def _rules_view(self, instruction: str, obs: Observation) -> tuple[tuple[dict, ...], Asked]:
        """The rules parser's goal and the objects the instruction is about, remembered from the
        first time this instruction was planned."""
        if instruction in self._asked:
            return self._asked[instruction]
        goal: tuple[dict[str, Any], ...] = ()
        if self.cross_check:
            rules = RulesBrain(self.view)
            rules.skips_done = False
            try:
                goal = rules.plan(instruction, obs).goal
            except (BrainError, ValueError) as exc:  # the check is a help, never a failure
                log.warning("the rules parser's goal for cross-checking failed: %s", exc)
        asked: Asked = llm_goal.mentioned(instruction, obs)
        if goal:
            asked = set()
            for c in goal:
                if c.get("pred") != "unmoved":
                    asked |= {*llm_goal.clause_names(c, obs.objects), *llm_goal.targets(c)}
        self._asked[instruction] = (goal, asked)
        return goal, asked

    def _read_plan(self, reply: str, obs: Observation, instruction: str) -> Plan:
        plan = parse_plan(extract_json(reply), obs)
        if not plan.steps:
            return plan
        try:
            goals.check(obs.objects, plan.goal, view=self.view)
        except goals.GoalError as exc:
            raise Malformed(f"the goal does not fit the scene: {clip(exc, 200)}") from None
        rules_goal, asked = self._rules_view(instruction, obs)
        full = llm_goal.complete_goal(plan, obs, rules_goal)
        doubt = llm_goal.doubts(full, obs, asked, plan.goal)
        if doubt:
            # What the parser says the user asked about is reliable: if the planner insists on
            # moving something else, those moves are left out rather than carried out.
            if rules_goal and asked is not None:
                full = llm_goal.complete_goal(llm_goal.keep_to(plan, obs, asked), obs, rules_goal)
            raise _Doubtful(doubt, full)
        return full

    def plan(self, instruction: str, obs: Observation, feedback: str = "") -> Plan:
        prompt = self.prompts.planner(clip(instruction, 500), obs, clip(feedback, 600))
        if not feedback:
            self._asked.pop(instruction, None)
        self._rules_view(instruction, obs)
        plan = self._ask(
            "planner",
            prompt,
            self._images(obs),
            lambda r: self._read_plan(r, obs, instruction),
            planner_schema(obs),
        )
        log.info("planned %d step(s): %s", len(plan.steps), plan.expected_outcome or plan.message)
        return plan

    # --- converter -----------------------------------------------------------------------

    def direct(self, step: Step, index: int, obs: Observation) -> Program | None:
        """The step as code without asking, when its skill and arguments ground in the scene."""
        low, high = _ARITY.get(step.skill, (-1, -1))
        if not low <= len(step.args) <= high:
            return None
        labels = Labels(obs)
        objects = step.args[:2] if step.skill in _MOVES_WITH_SIDE else step.args
        if any(labels.find(a) is None for a in objects):
            return None
        if step.skill == "put_near" and len(step.args) == 3 and step.args[2] not in (
            "left", "right", "front", "behind", ""
        ):  # fmt: skip
            return None
        args = [labels.find(a).label for a in objects] + list(step.args[len(objects) :])  # type: ignore[union-attr]
        source = f"vlamove.{step.skill}({', '.join(json.dumps(a) for a in args)})"
        reply = re.sub(r"^(Put|Stack|Take)\b", lambda m: "I " + _PAST[m.group(1)], step.text)
        return Program(step_index=index, source=source, reply=reply)

    def convert(self, step: Step, index: int, obs: Observation, feedback: str = "") -> Program:
        program = self.direct(step, index, obs)
        if program is not None:
            return program
        prompt = self.prompts.converter(step, index, obs, clip(feedback, 600))
        return self._ask(
            "converter", prompt, (), lambda r: parse_program_reply(r, index), CONVERTER_SCHEMA
        )

    # --- evaluator -----------------------------------------------------------------------

    def evaluate(self, plan: Plan, obs: Observation) -> Verdict:
        if not plan.expected_outcome and not plan.goal:
            raise BrainError("evaluate() needs a plan with a goal or an expected_outcome")
        wrong, right = llm_goal.judge(plan, obs, self.view)
        if wrong:
            verdict = Verdict(False, "; ".join(wrong))
        elif llm_goal.checkable(plan):
            verdict = Verdict(True, plan.expected_outcome)
        else:
            verdict = llm_goal.overrule(self._ask_evaluator(plan, obs, right), plan, obs)
        log.info("verdict: %s (%s)", "complete" if verdict.success else "not complete",
                 verdict.reason)  # fmt: skip
        return verdict

    def _ask_evaluator(self, plan: Plan, obs: Observation, right: list[str]) -> Verdict:
        question = plan.unchecked or plan.expected_outcome
        prompt = self.prompts.evaluator(question, obs, "\n".join(f"- {r}" for r in right))
        return self._ask(
            "evaluator",
            prompt,
            self._images(obs),
            lambda r: parse_verdict(extract_json(r)),
            EVALUATOR_SCHEMA,
        )
