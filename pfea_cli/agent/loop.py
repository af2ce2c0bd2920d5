"""The PFEA feedback loop: observe -> plan -> convert -> sandbox -> execute -> evaluate -> re-plan.

Bounded by `[agent] max_attempts`; every stage reports one line through `report` (printed by the
CLI, spoken by the daemon). Generated code only ever runs through skills/sandbox.py.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from pfea_cli.agent.brain import Brain, BrainError
from pfea_cli.language import dialog, near_miss
from pfea_cli.messages import Observation, Plan, Program, SkillResult, Verdict
from pfea_cli.perception.detect import Detector
from pfea_cli.skills.sandbox import SandboxError, run_program

log = logging.getLogger(__name__)

Report = Callable[[str], None]
Ask = Callable[[str], "str | None"]


@dataclass
class Attempt:
    plan: Plan
    programs: list[Program] = field(default_factory=list)
    results: list[SkillResult] = field(default_factory=list)
    verdict: Verdict | None = None


@dataclass
class RunResult:
    instruction: str
    attempts: list[Attempt] = field(default_factory=list)
    success: bool = False
    message: str = ""
    brain: str = ""
    timings_ms: dict[str, float] = field(default_factory=dict)
    heard_as: str = ""
    """The instruction after near-miss correction, when a word was corrected."""

    @property
    def moved(self) -> bool:
        return any(r.skill != "say" for a in self.attempts for r in a.results)

    def to_json(self) -> dict[str, Any]:
        return {
            "instruction": self.instruction,
            "heard_as": self.heard_as,
            "brain": self.brain,
            "success": self.success,
            "message": self.message,
            "attempts": [
                {
                    "plan": {
                        "steps": [s.text for s in a.plan.steps],
                        "expected_outcome": a.plan.expected_outcome,
                        "goal": list(a.plan.goal),
                        "message": a.plan.message,
                    },
                    "programs": [p.source for p in a.programs],
                    "results": [
                        {"skill": r.skill, "args": list(r.args), "ok": r.ok, "message": r.message}
                        for r in a.results
                    ],
                    "verdict": None
                    if a.verdict is None
                    else {"success": a.verdict.success, "reason": a.verdict.reason},
                }
                for a in self.attempts
            ],
            "timings_ms": {k: round(v, 1) for k, v in self.timings_ms.items()},
        }


class AgentLoop:
    def __init__(
        self,
        brain: Brain,
        skills: Any,
        detector: Detector,
        max_attempts: int = 3,
        report: Report | None = None,
        fallback: Brain | None = None,
        use_evaluator: bool = True,
        near_miss_max_ratio: float = 0.0,
        ask: Ask | None = None,
    ) -> None:
        self.brain = brain
        self.skills = skills
        self.detector = detector
        self.max_attempts = max(1, max_attempts)
        self.report = report or (lambda line: None)
        self.fallback = fallback
        self.use_evaluator = use_evaluator
        self.near_miss_max_ratio = near_miss_max_ratio
        self.ask = ask
        """Puts a question to the user; their answer, or None (timeout, nobody) to cancel."""
        self.stopped = False

    def _timed(self, result: RunResult, stage: str, fn: Callable[[], Any]) -> Any:
        t = time.perf_counter()
        try:
            return fn()
        finally:
            result.timings_ms[stage] = (
                result.timings_ms.get(stage, 0.0) + (time.perf_counter() - t) * 1000
            )

    def _think(self, result: RunResult, stage: str, fn: Callable[[Brain], Any]) -> Any:
        """Call the brain; on an unreachable LLM switch to the fallback brain once and say so."""
        try:
            return self._timed(result, stage, lambda: fn(self.brain))
        except BrainError as exc:
            from pfea_cli.agent.llm import LlmUnavailable

            if self.fallback is None or not isinstance(exc, LlmUnavailable):
                raise
            self.report(
                f"The {self.brain.name} brain is unreachable ({exc}); using the {self.fallback.name} brain."  # noqa: E501
            )
            self.brain, self.fallback = self.fallback, None
            result.brain = self.brain.name
            return self._timed(result, stage, lambda: fn(self.brain))

    def run(self, instruction: str, seen: Observation | None = None) -> RunResult:
        """`seen`: an observation of the scene as it is now, already taken (the daemon's look
        before transcribing), used for the first attempt instead of observing again."""
        result = RunResult(instruction, brain=self.brain.name)
        self.stopped = False
        feedback = ""
        for attempt_no in range(1, self.max_attempts + 1):
            if attempt_no == 1 and seen is not None:
                obs = seen
            else:
                obs = self._timed(result, "observe", self.detector.observe)
            if attempt_no == 1 and self.near_miss_max_ratio > 0:
                instruction, fixes = near_miss.correct(instruction, obs, self.near_miss_max_ratio)
                for fix in fixes:
                    self.report(fix.note[:1].upper() + fix.note[1:] + ".")
                result.heard_as = instruction if fixes else ""
            try:
                plan: Plan = self._think(
                    result, "plan", lambda b: b.plan(instruction, obs, feedback)
                )
            except BrainError as exc:
                result.message = f"I could not plan that: {exc}"
                self.report(result.message)
                return result
            attempt = Attempt(plan)
            result.attempts.append(attempt)
            if not plan.steps and plan.choices and self.ask is not None:
                clarified = self._clarify(instruction, plan)
                if clarified is None:
                    result.message = "Cancelled; nothing moved."
                    self.report(result.message)
                    return result
                instruction = result.heard_as = clarified
                continue
            if not plan.steps and plan.goal:
                # Nothing left to do by the plan's reckoning: the evaluator still has the last word.
                verdict: Verdict = self._think(result, "evaluate", lambda b: b.evaluate(plan, obs))
                attempt.verdict = verdict
                result.success = verdict.success
                result.message = (
                    plan.message if verdict.success else f"I am stuck: {verdict.reason}"
                )
                self.report(result.message[:1].upper() + result.message[1:])
                return result
            if not plan.steps:
                result.message = plan.message or "I have no steps for that."
                self.report(result.message[:1].upper() + result.message[1:])
                return result
            replan = any(a.plan.steps for a in result.attempts[:-1])
            header = f"New plan (attempt {attempt_no})" if replan else "Plan"
            self.report(
                f"{header}: " + " ".join(f"{i}) {s.text}" for i, s in enumerate(plan.steps, 1))
            )
            self._execute(result, attempt, obs, feedback)
            if self.stopped:
                result.message = "Stopped."
                self.report(result.message)
                return result
            if not self.use_evaluator:
                result.success = all(r.ok for r in attempt.results)
                result.message = "Done." if result.success else "Some steps failed."
                self.report(result.message)
                return result
            after: Observation = self._timed(result, "observe", self.detector.observe)
            try:
                verdict = self._think(result, "evaluate", lambda b: b.evaluate(plan, after))
            except BrainError as exc:
                verdict = Verdict(False, f"the evaluator failed: {exc}")
            attempt.verdict = verdict
            if verdict.success:
                result.success = True
                result.message = f"Done: {verdict.reason}"
                self.report(result.message)
                return result
            feedback = verdict.reason
            more = attempt_no < self.max_attempts
            self.report(f"Not done yet: {verdict.reason}." + (" Trying again." if more else ""))
        result.message = f"I gave up after {self.max_attempts} attempts; still left: {feedback}"
        self.report(result.message)
        return result

    def _clarify(self, instruction: str, plan: Plan) -> str | None:
        """Ask which object was meant; the instruction naming it, or None to cancel."""
        answer = self.ask(plan.message[:1].upper() + plan.message[1:]) if self.ask else None
        if not answer:
            return None
        choice = dialog.pick_choice(answer, plan.choices)
        if choice is None:
            self.report(f"I still don't know which one you mean by '{answer}'; nothing moved.")
            return None
        phrase = plan.ambiguous or choice.split()[-1]
        return dialog.substitute_choice(instruction, phrase, choice)

    def _execute(
        self, result: RunResult, attempt: Attempt, obs: Observation, feedback: str
    ) -> None:
        n = len(attempt.plan.steps)
        for i, step in enumerate(attempt.plan.steps):
            if self.stopped:
                return
            try:
                program: Program = self._think(
                    result, "convert", lambda b: b.convert(step, i, obs, feedback)
                )
            except BrainError as exc:
                self.report(f"Step {i + 1} of {n}: I could not turn it into code ({exc}).")
                continue
            results = None
            for retry in (0, 1):
                try:
                    results = self._timed(
                        result, "execute", lambda: run_program(program.source, self.skills)
                    )
                    break
                except SandboxError as exc:
                    reason = exc.reason
                    log.info("sandbox rejected step %d: %s", i + 1, reason)
                    if retry:
                        self.report(f"Step {i + 1} of {n}: refused unsafe code ({reason}).")
                        break
                    try:
                        program = self._think(
                            result, "convert", lambda b: b.convert(step, i, obs, reason)
                        )
                    except BrainError as exc2:
                        self.report(f"Step {i + 1} of {n}: I could not turn it into code ({exc2}).")
                        break
            attempt.programs.append(program)
            if results is None:
                continue
            attempt.results += results
            failed = next((r for r in results if not r.ok), None)
            if failed is not None:
                self.report(f"Step {i + 1} of {n}: {failed.message}.")
            else:
                last = [r for r in results if r.skill != "say"]
                msg = last[-1].message if last else program.reply
                self.report(f"Step {i + 1} of {n}: {msg[:1].upper() + msg[1:]}.")

    def stop(self) -> None:
        self.stopped = True
