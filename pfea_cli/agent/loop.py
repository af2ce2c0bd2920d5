"""The PFEA feedback loop: observe -> plan -> convert -> sandbox -> execute -> evaluate -> re-plan.

Bounded by `[agent] max_attempts`; every stage reports one line through `report` (printed by the
CLI, spoken by the daemon). Generated code only ever runs through skills/sandbox.py.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from pfea_cli.agent.brain import Brain, BrainError
from pfea_cli.language import dialog, near_miss
from pfea_cli.messages import Observation, Plan, Program, Said, SkillResult, Verdict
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


@dataclass(frozen=True)
class Prepared:
    """A command heard, corrected and planned ahead (the daemon's speculative turn, while the
    endpoint's silence runs): run() starts from it instead of planning again."""

    instruction: str
    """As heard (before near-miss correction): run() uses this only for the same text."""
    obs: Observation
    plan: Plan | None
    """The first plan; None when planning failed (run() then plans and reports as usual)."""
    first_reply: str
    """What pfea will say first: the acknowledgement, or the plan's message."""


@dataclass
class _Run:
    result: RunResult
    instruction: str
    feedback: str = ""
    initial: Observation | None = None
    """The scene when the user spoke: what 'leave it where it is' refers to."""
    first_plan: Plan | None = None
    """A plan made ahead (Prepared) for the first attempt."""


def _held_since_start(plan: Plan, initial: Observation) -> Plan:
    """`unmoved` clauses measure from where things were when the instruction was given, not
    from where a failed attempt left them."""
    if not any(c.get("pred") == "unmoved" for c in plan.goal):
        return plan
    goal = []
    for clause in plan.goal:
        if clause.get("pred") == "unmoved":
            at = {}
            for name in clause.get("objects", []):
                view = initial.find(name) if isinstance(name, str) else None
                if view is not None:
                    at[name] = [round(view.position[0], 4), round(view.position[1], 4)]
            clause = {**clause, "at": at}
        goal.append(clause)
    return replace(plan, goal=tuple(goal))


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
                Said(
                    f"The {self.brain.name} brain is unreachable ({exc}); using the {self.fallback.name} brain."  # noqa: E501
                )
            )
            self.brain, self.fallback = self.fallback, None
            result.brain = self.brain.name
            return self._timed(result, stage, lambda: fn(self.brain))

    def prepare(self, instruction: str, obs: Observation) -> Prepared:
        """Correct and plan `instruction` on `obs` without acting or reporting."""
        text = instruction
        if self.near_miss_max_ratio > 0:
            text, _ = near_miss.correct(instruction, obs, self.near_miss_max_ratio)
        try:
            plan: Plan | None = self.brain.plan(text, obs, "")
        except BrainError:
            plan = None
        first = ""
        if plan is not None:
            steps = [s.text for s in plan.steps]
            first = dialog.acknowledge(text, steps) if steps else plan.message
        return Prepared(instruction, obs, plan, first)

    def run(
        self, instruction: str, seen: Observation | None = None, prepared: Prepared | None = None
    ) -> RunResult:
        """`seen`: an observation of the scene as it is now, already taken (the daemon's look
        before transcribing), used for the first attempt instead of observing again;
        `prepared`: the same instruction planned ahead on such an observation."""
        run = _Run(RunResult(instruction, brain=self.brain.name), instruction)
        if prepared is not None and prepared.instruction == instruction:
            seen, run.first_plan = prepared.obs, prepared.plan
        self.stopped = False
        for attempt_no in range(1, self.max_attempts + 1):
            if attempt_no == 1 and seen is not None:
                obs = seen
            else:
                obs = self._timed(run.result, "observe", self.detector.observe)
            if run.initial is None:
                run.initial = obs
                self._hear_near_misses(run, obs)
            if self._attempt(run, attempt_no, obs):
                return run.result
        return self._give_up(run.result, run.feedback)

    def _hear_near_misses(self, run: _Run, obs: Observation) -> None:
        if self.near_miss_max_ratio <= 0:
            return
        text, fixes = near_miss.correct(run.instruction, obs, self.near_miss_max_ratio)
        for fix in fixes:
            self.report(Said(fix.note[:1].upper() + fix.note[1:] + "."))
        run.instruction = text
        run.result.heard_as = text if fixes else ""

    def _attempt(self, run: _Run, attempt_no: int, obs: Observation) -> bool:
        """One round of plan -> execute -> evaluate; True when the run is over."""
        result = run.result
        try:
            plan, run.first_plan = run.first_plan, None
            if plan is None:
                plan = self._think(
                    result, "plan", lambda b: b.plan(run.instruction, obs, run.feedback)
                )
        except BrainError as exc:
            return self._finish(result, f"I could not plan that: {exc}")
        plan = _held_since_start(plan, run.initial or obs)
        attempt = Attempt(plan)
        result.attempts.append(attempt)
        if not plan.steps and plan.choices and self.ask is not None:
            clarified = self._clarify(run.instruction, plan)
            if clarified is None:
                return self._finish(result, "Cancelled; nothing moved.")
            run.instruction = result.heard_as = clarified
            return False
        if not plan.steps:
            return self._nothing_to_do(result, attempt, obs)
        replan = any(a.plan.steps for a in result.attempts[:-1])
        header = f"New plan (attempt {attempt_no})" if replan else "Plan"
        steps = [s.text for s in plan.steps]
        ack = dialog.acknowledge(run.instruction, steps) if not replan else ""
        text = f"{header}: " + " ".join(f"{i}) {s}" for i, s in enumerate(steps, 1))
        self.report(Said(text, "plan", ack=ack))
        self._execute(result, attempt, obs, run.feedback)
        if self.stopped:
            return self._finish(result, "Stopped.")
        if not self.use_evaluator:
            result.success = all(r.ok for r in attempt.results)
            return self._finish(result, "Done." if result.success else "Some steps failed.")
        return self._judge(run, attempt, attempt_no)

    def _nothing_to_do(self, result: RunResult, attempt: Attempt, obs: Observation) -> bool:
        plan = attempt.plan
        if not plan.goal:
            return self._finish(result, plan.message or "I have no steps for that.")
        # Nothing left to do by the plan's reckoning: the evaluator still has the last word.
        verdict = self._think(result, "evaluate", lambda b: b.evaluate(plan, obs))
        attempt.verdict = verdict
        result.success = verdict.success
        return self._finish(
            result, plan.message if verdict.success else f"I am stuck: {verdict.reason}"
        )

    def _judge(self, run: _Run, attempt: Attempt, attempt_no: int) -> bool:
        result = run.result
        after: Observation = self._timed(result, "observe", self.detector.observe)
        try:
            verdict: Verdict = self._think(
                result, "evaluate", lambda b: b.evaluate(attempt.plan, after)
            )
        except BrainError as exc:
            verdict = Verdict(False, f"the evaluator failed: {exc}")
        if verdict.success and not any(r.skill != "say" for r in attempt.results):
            # Nothing ran this round, and the goal did not hold before it: not done.
            verdict = Verdict(False, "none of the steps ran")
        attempt.verdict = verdict
        if verdict.success:
            result.success = True
            return self._finish(result, f"Done: {verdict.reason}")
        run.feedback = verdict.reason
        more = attempt_no < self.max_attempts
        self.report(
            Said(f"Not done yet: {verdict.reason}." + (" Trying again." if more else ""), "retry")
        )
        return False

    def _finish(self, result: RunResult, message: str) -> bool:
        result.message = message
        self.report(Said(message[:1].upper() + message[1:], "done"))
        return True

    def _give_up(self, result: RunResult, feedback: str) -> RunResult:
        result.message = f"I gave up after {self.max_attempts} attempts; still left: {feedback}"
        self.report(Said(result.message, "done"))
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
                self.report(
                    Said(f"Step {i + 1} of {n}: I could not turn it into code ({exc}).", "failed")
                )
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
                        self.report(
                            Said(f"Step {i + 1} of {n}: refused unsafe code ({reason}).", "failed")
                        )
                        break
                    try:
                        program = self._think(
                            result, "convert", lambda b: b.convert(step, i, obs, reason)
                        )
                    except BrainError as exc2:
                        self.report(
                            Said(
                                f"Step {i + 1} of {n}: I could not turn it into code ({exc2}).",
                                "failed",
                            )
                        )
                        break
            attempt.programs.append(program)
            if results is None:
                continue
            attempt.results += results
            failed = next((r for r in results if not r.ok), None)
            if failed is not None:
                self.report(Said(f"Step {i + 1} of {n}: {failed.message}.", "failed"))
            else:
                last = [r for r in results if r.skill != "say"]
                msg = last[-1].message if last else program.reply
                # a long task says where it is once, halfway
                halfway = n >= 4 and i + 1 == n // 2
                text = f"Step {i + 1} of {n}: {msg[:1].upper() + msg[1:]}."
                self.report(Said(text, "step", milestone=halfway))

    def stop(self) -> None:
        self.stopped = True
