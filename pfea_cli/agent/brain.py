"""The Brain protocol: the three roles of the PFEA agent, whatever does the thinking.

A brain is chosen by name in `[agent] brain` (`auto`, `rules`, `openai`). The loop (loop.py) calls
plan -> convert (per step) -> [sandbox executes] -> evaluate, and feeds the verdict's reason back
into the next plan() and convert() as `feedback`.
"""

from __future__ import annotations

from typing import Protocol

from pfea_cli.messages import Observation, Plan, Program, Step, Verdict


class BrainError(RuntimeError):
    """The brain could not produce a usable answer (unreachable LLM, malformed output ...)."""

    def __init__(self, message: str, *, replies: tuple[str, ...] = ()) -> None:
        super().__init__(message)
        self.replies = replies
        """The unusable replies, last one last (the loop records a refused converter reply)."""


class Brain(Protocol):
    name: str

    def plan(self, instruction: str, obs: Observation, feedback: str = "") -> Plan:
        """Decompose `instruction` into ordered steps plus the expected outcome."""

    def convert(self, step: Step, index: int, obs: Observation, feedback: str = "") -> Program:
        """Turn one step into Python source that calls only the vlamove API."""

    def evaluate(self, plan: Plan, obs: Observation) -> Verdict:
        """Judge the new scene against `plan.expected_outcome` (not the raw instruction)."""


# Brains may also have `stop()` (cancel a call in flight: an LLM request) and `llm_calls` (the
# list of agent.llm.CallStats so far); the loop uses them when they are there.


ECHO_CHARS = 120
"""Most characters of user, ASR or LLM text repeated back in one message."""


def clip(text: object, limit: int = ECHO_CHARS) -> str:
    """`text` on one line, cut to `limit` characters with "…" (what pfea echoes of foreign text)."""
    flat = " ".join(str(text).split())
    return flat if len(flat) <= limit else flat[: max(1, limit - 1)].rstrip() + "…"
