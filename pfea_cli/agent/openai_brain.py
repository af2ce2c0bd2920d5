"""The `openai` brain: planner, converter and evaluator as prompts to one OpenAI-compatible model.

Each role renders its prompt (prompts.py), sends it with the camera image when `[llm] vision` is
on (planner and evaluator; the converter is text-only, as the paper's ChatGLM converter was), and
reads one JSON object back. Replies are read tolerantly (code fences, prose around the object);
a reply that is still unusable, or converter code the sandbox rejects, gets one corrective retry
that tells the model what was wrong, then a BrainError. Transport failures come from the
ChatModel as LlmError / LlmUnavailable (both BrainErrors) and are not retried here.
"""

from __future__ import annotations

import json
import logging
import re
import time
from typing import Any

from pfea_cli.agent.brain import BrainError
from pfea_cli.agent.llm import ChatMessage, ChatModel, OpenAIChat
from pfea_cli.agent.prompts import Prompts
from pfea_cli.config import Config
from pfea_cli.messages import Observation, Plan, Program, Step, Verdict
from pfea_cli.skills.api import SKILL_API
from pfea_cli.skills.sandbox import SandboxError, parse_program, strip_fences

log = logging.getLogger(__name__)

MAX_STEPS = 30
"""Longest plan accepted; the paper's longest tasks need under ten moves."""

_FENCED_JSON = re.compile(r"```[ \t]*(?:json)?[ \t]*\n?(.*?)```", re.DOTALL | re.IGNORECASE)
_FENCED_CODE = re.compile(r"```[ \t]*(?:python|py)?[ \t]*\n(.*?)```", re.DOTALL | re.IGNORECASE)
_CORRECTION = (
    "Your reply could not be used: {reason}. Reply again with only the JSON object described "
    "above, starting with {{."
)


class Malformed(ValueError):
    """A reply that cannot be used; the message is what to tell the model."""


def extract_json(text: str) -> dict[str, Any]:
    """The first JSON object in `text`, which may be fenced or wrapped in prose."""
    if not text.strip():
        raise Malformed("the reply was empty")
    candidates = [m.group(1) for m in _FENCED_JSON.finditer(text)] + [text]
    decoder = json.JSONDecoder()
    error = "no JSON object found"
    for candidate in candidates:
        for start in [i for i, ch in enumerate(candidate) if ch == "{"][:20]:
            try:
                value, _ = decoder.raw_decode(candidate, start)
            except json.JSONDecodeError as exc:
                error = f"invalid JSON ({exc.msg} at line {exc.lineno} column {exc.colno})"
                continue
            if isinstance(value, dict):
                return value
    raise Malformed(error)


def _string(data: dict[str, Any], key: str, where: str = "") -> str:
    value = data.get(key, "")
    if value is None:
        return ""
    if not isinstance(value, str):
        raise Malformed(f'{where}"{key}" must be a string, got {type(value).__name__}')
    return value.strip()


def parse_plan(data: dict[str, Any]) -> Plan:
    raw_steps = data.get("steps")
    if not isinstance(raw_steps, list):
        raise Malformed('"steps" must be a list of {"text", "skill", "args"} objects')
    if len(raw_steps) > MAX_STEPS:
        raise Malformed(f'"steps" has {len(raw_steps)} items; at most {MAX_STEPS} are allowed')
    steps = []
    for i, raw in enumerate(raw_steps, 1):
        if isinstance(raw, str):
            raw = {"text": raw}
        if not isinstance(raw, dict):
            raise Malformed(f'step {i} must be an object with "text", "skill" and "args"')
        text = _string(raw, "text", f"step {i}: ")
        if not text:
            raise Malformed(f'step {i} has no "text"')
        skill = _string(raw, "skill", f"step {i}: ")
        if skill.startswith("vlamove."):
            skill = skill[len("vlamove.") :]
        if skill and skill not in SKILL_API:
            raise Malformed(
                f'step {i}: "{skill}" is not a skill; use one of {", ".join(SKILL_API)}'
            )
        args = raw.get("args") or []
        if not isinstance(args, list) or not all(
            isinstance(a, (str, int, float)) and not isinstance(a, bool) for a in args
        ):
            raise Malformed(f'step {i}: "args" must be a list of object labels (strings)')
        steps.append(Step(text=text, skill=skill, args=tuple(str(a) for a in args)))
    outcome = _string(data, "expected_outcome")
    message = _string(data, "message")
    if steps and not outcome:
        raise Malformed('"expected_outcome" must describe the finished scene')
    if not steps and not message:
        raise Malformed('there are no steps and no "message"; plan steps or say why not')
    objects = data.get("objects")
    if objects:
        log.debug("planner's relevant objects: %s", objects)
    return Plan(steps=tuple(steps), expected_outcome=outcome, message=message)


def parse_program_reply(text: str, index: int) -> Program:
    try:
        data = extract_json(text)
    except Malformed:
        # A bare program (fenced, or the first fenced block in prose) is usable as it stands.
        fenced = _FENCED_CODE.search(text)
        source = fenced.group(1) if fenced else text
        try:
            parse_program(source)
        except SandboxError:
            raise Malformed(
                'expected JSON {"code": ..., "reply": ...}; no JSON object found'
            ) from None
        return Program(step_index=index, source=strip_fences(source).strip())
    code = data.get("code")
    if isinstance(code, list) and all(isinstance(c, str) for c in code):
        code = "\n".join(code)
    if not isinstance(code, str) or not code.strip():
        raise Malformed('"code" must be a string of vlamove calls, one per line')
    try:
        parse_program(code)
    except SandboxError as exc:
        raise Malformed(f"the code was rejected: {exc.reason}") from None
    return Program(
        step_index=index, source=strip_fences(code).strip(), reply=_string(data, "reply")
    )


def parse_verdict(data: dict[str, Any]) -> Verdict:
    complete = data.get("complete")
    if isinstance(complete, str) and complete.strip().lower() in ("true", "false"):
        complete = complete.strip().lower() == "true"
    if not isinstance(complete, bool):
        raise Malformed('"complete" must be true or false')
    reason = _string(data, "reason") or "the evaluator gave no reason"
    return Verdict(success=complete, reason=reason)


class OpenAIBrain:
    """Brain over a ChatModel (OpenAIChat in use, a scripted model in tests)."""

    name = "openai"

    def __init__(
        self,
        cfg: Config,
        chat: ChatModel,
        *,
        prompts: Prompts | None = None,
        json_mode: bool = False,
    ) -> None:
        self.cfg = cfg
        self.chat = chat
        self.prompts = prompts or Prompts(cfg.agent.prompted, cfg.agent.prompts_dir or None)
        self.vision = cfg.llm.vision
        self.json_mode = json_mode
        """Ask the server for JSON-only replies; off by default, not every server accepts it."""

    @classmethod
    def from_config(cls, cfg: Config) -> OpenAIBrain:
        """The brain over OpenAIChat(cfg.llm); LlmError when the API key is missing."""
        return cls(cfg, OpenAIChat(cfg.llm))

    def _images(self, obs: Observation) -> tuple[Any, ...]:
        return (obs.rgb,) if self.vision and obs.rgb is not None else ()

    def _ask(self, role: str, prompt: str, images: tuple[Any, ...], parse: Any) -> Any:
        messages = [ChatMessage("user", prompt, images)]
        reason = ""
        for attempt in (1, 2):
            started = time.perf_counter()
            reply = self.chat.complete(messages, json_mode=self.json_mode)
            log.debug("%s reply (%.2fs): %s", role, time.perf_counter() - started, reply)
            try:
                return parse(reply)
            except Malformed as exc:
                reason = str(exc)
            log.warning("%s reply unusable (attempt %d of 2): %s", role, attempt, reason)
            messages += [
                ChatMessage("assistant", reply),
                ChatMessage("user", _CORRECTION.format(reason=reason)),
            ]
        raise BrainError(
            f"the {role}'s reply was unusable twice ({reason}); try another [llm] model, "
            f'or [agent] brain = "rules"',
            replies=tuple(m.text for m in messages if m.role == "assistant"),
        )

    def plan(self, instruction: str, obs: Observation, feedback: str = "") -> Plan:
        prompt = self.prompts.planner(instruction, obs, feedback)
        plan = self._ask(
            "planner", prompt, self._images(obs), lambda r: parse_plan(extract_json(r))
        )
        log.info("planned %d step(s): %s", len(plan.steps), plan.expected_outcome or plan.message)
        return plan

    def convert(self, step: Step, index: int, obs: Observation, feedback: str = "") -> Program:
        prompt = self.prompts.converter(step, index, obs, feedback)
        return self._ask("converter", prompt, (), lambda r: parse_program_reply(r, index))

    def evaluate(self, plan: Plan, obs: Observation) -> Verdict:
        if not plan.expected_outcome:
            raise BrainError("evaluate() needs a plan with an expected_outcome; re-plan first")
        prompt = self.prompts.evaluator(plan.expected_outcome, obs)
        verdict = self._ask(
            "evaluator", prompt, self._images(obs), lambda r: parse_verdict(extract_json(r))
        )
        log.info(
            "verdict: %s (%s)", "complete" if verdict.success else "not complete", verdict.reason
        )
        return verdict
