"""The Brain protocol: the three roles of the PFEA agent, whatever does the thinking.

A brain is chosen by name in `[agent] brain` (`rules`, `openai`). The loop (loop.py) calls
plan -> convert (per step) -> [sandbox executes] -> evaluate, and feeds the verdict's reason back
into the next plan() and convert() as `feedback`.
"""

from __future__ import annotations

from typing import Protocol

from pfea_cli.messages import Observation, Plan, Program, Step, Verdict


class BrainError(RuntimeError):
    """The brain could not produce a usable answer (unreachable LLM, malformed output ...)."""


class Brain(Protocol):
    name: str

    def plan(self, instruction: str, obs: Observation, feedback: str = "") -> Plan:
        """Decompose `instruction` into ordered steps plus the expected outcome."""

    def convert(self, step: Step, index: int, obs: Observation, feedback: str = "") -> Program:
        """Turn one step into Python source that calls only the vlamove API."""

    def evaluate(self, plan: Plan, obs: Observation) -> Verdict:
        """Judge the new scene against `plan.expected_outcome` (not the raw instruction)."""


# The skill API the converter targets. Docstrings here are the API section of the converter
# prompt; skills/vlamove.py implements exactly these.
SKILL_API: dict[str, str] = {
    "pick_place": "vlamove.pick_place(obj, target): pick up `obj` and put it in/on `target` "
    "(a container, plate or another object); then return home.",
    "stack_on": "vlamove.stack_on(obj, base): pick up `obj` and set it squarely on top of `base`.",
    "pick": "vlamove.pick(obj): grasp `obj` and lift it.",
    "place": "vlamove.place(target): put the held object in/on `target` and release it.",
    "home": "vlamove.home(): move the arm to its home pose, out of the camera's view.",
    "open_gripper": "vlamove.open_gripper(): open the gripper.",
    "close_gripper": "vlamove.close_gripper(): close the gripper.",
    "say": "say(text): speak a short sentence to the user.",
}
"""Object arguments are phrases naming what the camera sees: 'apple', 'red plate',
'letter A block', 'hexagon block'."""
