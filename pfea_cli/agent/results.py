"""What one agent run leaves behind: each attempt's plan, programs and results, the steps the
sandbox refused, and the run's outcome (printed, spoken, and written by `--json` and the bench)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from pfea_cli.messages import Observation, Plan, Program, SkillResult, Verdict


@dataclass(frozen=True)
class Refusal:
    """A step whose program did not run: the code refused (or the converter's last reply) and
    why."""

    step: int
    """1-based step number."""
    code: str
    reason: str


@dataclass
class Attempt:
    plan: Plan
    programs: list[Program] = field(default_factory=list)
    """Programs that passed the sandbox and ran."""
    results: list[SkillResult] = field(default_factory=list)
    verdict: Verdict | None = None
    refused: list[Refusal] = field(default_factory=list)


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
    llm_calls: list[Any] = field(default_factory=list)
    """The LLM calls this run made (agent.llm.CallStats), when the brain uses an LLM."""

    def llm_usage(self) -> dict[str, Any]:
        """Calls, tokens and seconds of this run's LLM calls, in all and per role."""
        from pfea_cli.agent.llm import usage_summary

        return usage_summary(self.llm_calls)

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
                    "refused": [
                        {"step": r.step, "code": r.code, "reason": r.reason} for r in a.refused
                    ],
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
            "llm": self.llm_usage(),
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
