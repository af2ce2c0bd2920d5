"""The PFEA feedback loop: observe -> plan -> convert -> sandbox -> execute -> evaluate -> re-plan.

Bounded by `[agent] max_attempts`; every stage reports one line through `report` (printed by the
CLI, spoken by the daemon). Generated code only ever runs through skills/sandbox.py.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from pfea_cli.agent.brain import Brain, BrainError, clip
from pfea_cli.agent.results import Attempt, Prepared, Refusal, RunResult
from pfea_cli.language import dialog, near_miss
from pfea_cli.messages import Observation, Plan, Program, Said, SkillResult, Verdict
from pfea_cli.perception.detect import Detector
from pfea_cli.skills.sandbox import SandboxError, run_program

log = logging.getLogger(__name__)

Report = Callable[[str], None]
Ask = Callable[[str], "str | None"]

MAX_INSTRUCTION_CHARS = 1000
"""Longest instruction taken; a longer one is refused before any brain sees it."""
STILL_THINKING_EVERY_S = 30.0
"""After the first "still thinking", how often it is said again while a brain keeps thinking."""


@dataclass
class _Run:
    result: RunResult
    instruction: str
    feedback: str = ""
    goal: tuple[dict[str, Any], ...] = ()
    """The goal of the first plan: what the user asked for, grounded when they spoke."""
    outcome: str = ""
    failed: tuple[str, ...] = ()
    """What the skills said when they failed in the last round."""
    initial: Observation | None = None
    """The scene when the user spoke: what 'leave it where it is' refers to."""
    brains: list[Any] = field(default_factory=list)
    """The brains this run started with (whose LLM calls it counts)."""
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
        still_thinking_s: float = 0.0,
    ) -> None:
        self.still_thinking_s = still_thinking_s
        """Say "still thinking" when a brain call takes this long (0: never)."""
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
        self.progress: Report | None = None
        """Told 'Step i of n: <step>' as each step starts (a window's or video's caption)."""
        self.stopped = False

    def _timed(self, result: RunResult, stage: str, fn: Callable[[], Any]) -> Any:
        t = time.perf_counter()
        try:
            return fn()
        finally:
            result.timings_ms[stage] = (
                result.timings_ms.get(stage, 0.0) + (time.perf_counter() - t) * 1000
            )

    def _pondering(self, result: RunResult, stage: str, fn: Callable[[], Any]) -> Any:
        """`fn` timed, saying "still thinking" while it takes long (from a timer thread)."""
        if self.still_thinking_s <= 0:
            return self._timed(result, stage, fn)
        done = threading.Event()

        def nag() -> None:
            wait, started = self.still_thinking_s, time.monotonic()
            while not done.wait(wait) and not self.stopped:
                self.report(f"Still thinking, {time.monotonic() - started:.0f} seconds so far.")
                wait = STILL_THINKING_EVERY_S

        threading.Thread(target=nag, name="pfea-still-thinking", daemon=True).start()
        try:
            return self._timed(result, stage, fn)
        finally:
            done.set()

    def _think(self, result: RunResult, stage: str, fn: Callable[[Brain], Any]) -> Any:
        """Call the brain; on an unavailable LLM switch to the fallback brain once and say so."""
        try:
            return self._pondering(result, stage, lambda: fn(self.brain))
        except BrainError as exc:
            from pfea_cli.agent.llm import LlmUnavailable

            if self.fallback is None or not isinstance(exc, LlmUnavailable) or self.stopped:
                raise
            self.report(
                Said(
                    f"The LLM is unavailable ({clip(exc)}); using the built-in "
                    f"{self.fallback.name} planner."
                )
            )
            self.brain, self.fallback = self.fallback, None
            result.brain = self.brain.name
            return self._pondering(result, stage, lambda: fn(self.brain))

    def _brains(self) -> list[Any]:
        return [b for b in (self.brain, self.fallback) if b is not None]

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
        if len(instruction) > MAX_INSTRUCTION_CHARS:
            self._finish(run.result, f"That instruction is {len(instruction)} characters long; "
                         f"say it in under {MAX_INSTRUCTION_CHARS}. Nothing moved.")  # fmt: skip
            return run.result
        start = {id(b): len(getattr(b, "llm_calls", ())) for b in self._brains()}
        try:
            return self._rounds(run, seen)
        finally:
            for b in {id(b): b for b in [*self._brains(), *run.brains]}.values():
                calls = list(getattr(b, "llm_calls", ()))
                run.result.llm_calls += calls[start.get(id(b), 0) :]

    def _rounds(self, run: _Run, seen: Observation | None) -> RunResult:
        run.brains = self._brains()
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
            if self.stopped:
                return self._finish(result, "Stopped; nothing moved.")
            return self._finish(result, f"I could not plan that: {clip(exc, 300)}")
        if plan.note:
            self.report(plan.note)
        plan = _held_since_start(plan, run.initial or obs)
        if run.goal:
            # A re-plan re-reads the scene as it is now; success is still judged on what the
            # user asked for when they spoke (an object that fell out of view stays asked for).
            plan = replace(
                plan, goal=run.goal, expected_outcome=run.outcome or plan.expected_outcome
            )
        elif plan.goal:
            run.goal, run.outcome = plan.goal, plan.expected_outcome
        attempt = Attempt(plan)
        result.attempts.append(attempt)
        if not plan.steps and (plan.asks or plan.choices) and self.ask is not None:
            clarified = self._clarify(run.instruction, plan)
            if clarified is None:
                return self._finish(result, "Cancelled; nothing moved.")
            run.instruction = result.heard_as = clarified
            return False
        if not plan.steps:
            return self._nothing_to_do(result, attempt, obs)
        replan = any(a.plan.steps for a in result.attempts[:-1])
        header = f"New plan (attempt {attempt_no})" if replan else "Plan"
        steps = [clip(s.text) for s in plan.steps]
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
            if self.stopped:
                return self._finish(result, "Stopped.")
            verdict = Verdict(False, f"the evaluator failed: {clip(exc, 300)}")
        moves = [r for r in attempt.results if r.skill != "say"]
        if verdict.success and not any(r.ok for r in moves):
            # Nothing ran (or all of it failed) this round, and the goal did not hold before it
            # (else the plan would have had no steps): not done, whatever the evaluator says.
            verdict = Verdict(
                False, "none of the steps succeeded" if moves else "none of the steps ran"
            )
        attempt.verdict = verdict
        if verdict.success:
            result.success = True
            return self._finish(result, f"Done: {verdict.reason}")
        failed = tuple(r.message for r in attempt.results if not r.ok)
        if failed and failed == run.failed:
            # The same steps failed the same way twice: trying again would only repeat it.
            return self._finish(result, f"I can't finish this: {failed[0]}; {verdict.reason}")
        run.failed = failed
        run.feedback = verdict.reason
        more = attempt_no < self.max_attempts
        self.report(
            Said(
                f"Not done yet: {clip(verdict.reason, 300)}." + (" Trying again." if more else ""),
                "retry",
            )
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
        if not plan.choices:  # 'where should I put the apple?' - 'in the box'
            kind, rest = dialog.read_answer(answer)
            if kind != "other" or not rest:
                return None
            return dialog.fill_slot(instruction, plan.ambiguous, rest)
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
        for i in range(n):
            if self.stopped:
                return
            if self.progress is not None:
                self.progress(f"Step {i + 1} of {n}: {attempt.plan.steps[i].text}")
            ran = self._run_step(result, attempt, i, obs, feedback)
            if ran is None:
                continue
            program, results = ran
            attempt.programs.append(program)
            attempt.results += results
            failed = next((r for r in results if not r.ok), None)
            if failed is not None:
                self.report(Said(f"Step {i + 1} of {n}: {failed.message}.", "failed"))
            else:
                last = [r for r in results if r.skill != "say"]
                msg = clip(last[-1].message if last else program.reply, 200)
                # a long task says where it is once, halfway
                halfway = n >= 4 and i + 1 == n // 2
                text = f"Step {i + 1} of {n}: {msg[:1].upper() + msg[1:]}."
                self.report(Said(text, "step", milestone=halfway))

    def _run_step(
        self, result: RunResult, attempt: Attempt, i: int, obs: Observation, feedback: str
    ) -> tuple[Program, list[SkillResult]] | None:
        """Convert step i and run it through the sandbox, once more with the refusal's reason
        when the sandbox refuses it; what ran, or None (each refusal is kept in `attempt`)."""
        step, n = attempt.plan.steps[i], len(attempt.plan.steps)
        for _ in (0, 1):  # the converter's code, and once more after a refusal
            try:
                program: Program = self._think(
                    result, "convert", lambda b: b.convert(step, i, obs, feedback)
                )
            except BrainError as exc:
                if self.stopped:
                    return None
                replies = getattr(exc, "replies", ())
                attempt.refused.append(Refusal(i + 1, replies[-1] if replies else "", str(exc)))
                said = f"Step {i + 1} of {n}: I could not turn it into code ({clip(exc, 400)})."
                self.report(Said(said, "failed"))
                return None
            try:
                return program, self._timed(
                    result, "execute", lambda: run_program(program.source, self.skills)
                )
            except SandboxError as refused:
                feedback = refused.reason
                attempt.refused.append(Refusal(i + 1, program.source, feedback))
                log.info("sandbox rejected step %d: %s", i + 1, feedback)
        self.report(Said(f"Step {i + 1} of {n}: refused unsafe code ({clip(feedback)}).", "failed"))
        return None

    def stop(self) -> None:
        """Halt: no further step starts, and a brain call in flight (an LLM request) ends."""
        self.stopped = True
        for brain in self._brains():
            halt = getattr(brain, "stop", None)
            if halt is not None:
                halt()
