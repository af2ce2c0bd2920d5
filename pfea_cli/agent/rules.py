"""The embedded `rules` brain: a deterministic grounded planner, converter and evaluator.

Planner: language/parser.parse -> a Command in which every word the user said is accounted for,
grounded against the Observation (agent/resolve.py) and planned (agent/rules_plan.py) into
ordered steps plus a goal that includes what must stay where it is. Converter: one vlamove call
per step. Evaluator: the goal predicates checked on the NEW observation.
"""

from __future__ import annotations

import json
import re

from pfea_cli.agent.brain import BrainError
from pfea_cli.agent.resolve import Refusal, Scene
from pfea_cli.agent.rules_plan import Draft, plan_command
from pfea_cli.knowledge import goals
from pfea_cli.knowledge.geometry import DEFAULT_VIEW, View
from pfea_cli.language import dialog
from pfea_cli.language.frames import Unclear
from pfea_cli.language.parser import parse
from pfea_cli.messages import Observation, Plan, Program, Step, Verdict


class RulesBrain:
    name = "rules"
    view: View = DEFAULT_VIEW
    """How the user sees the table (left/right/front), from the camera's pose."""
    skips_done: bool = True
    """Leave out steps whose result already holds (a re-plan redoes only what failed)."""

    def __init__(self, view: View = DEFAULT_VIEW) -> None:
        self.view = view

    def plan(self, instruction: str, obs: Observation, feedback: str = "") -> Plan:
        if dialog.asks_what_is_seen(instruction):
            return Plan(steps=(), expected_outcome="", message=_what_i_see(obs))
        try:
            cmd = parse(instruction)
        except Unclear as exc:
            slot = exc.slot if exc.slot is not None else ""
            return Plan(steps=(), expected_outcome="", message=str(exc), ambiguous=slot,
                        asks=exc.slot is not None)  # fmt: skip
        scene = Scene(obs, right=self.view.right, front=self.view.front)
        try:
            draft = plan_command(cmd, scene)
        except Refusal as exc:
            return Plan(steps=(), expected_outcome="", message=str(exc), choices=exc.choices,
                        ambiguous=exc.phrase, asks=exc.asks or bool(exc.choices))  # fmt: skip
        return self._finish(draft, obs)

    def _finish(self, draft: Draft, obs: Observation) -> Plan:
        goal = tuple(_with_positions(c, obs) for c in _final_places(draft.goal))
        outcome = "; ".join(draft.outcome) + "."
        keep: list[Step] = []
        pending = False
        moved: set[str] = set()  # what a kept step moves: later checks on it can't be read now
        for step, check in zip(draft.steps, draft.checks):
            done = (
                self.skips_done and check is not None and not pending
                and not moved.intersection(step.args) and _holds(obs, check, self.view)
            )  # fmt: skip
            if step.skill == "stack_on":
                pending = pending or not done  # a layer is only done when those below are
            if not done:
                keep.append(step)
                moved.update(step.args[:1])
        if not keep and draft.steps:
            return Plan(steps=(), expected_outcome=outcome, goal=goal,
                        message="that is already done")  # fmt: skip
        return Plan(steps=tuple(keep), expected_outcome=outcome, goal=goal)

    def convert(self, step: Step, index: int, obs: Observation, feedback: str = "") -> Program:
        if not step.skill:
            raise BrainError(f"step {index + 1} has no skill call: {step.text}")
        args = ", ".join(json.dumps(a) for a in step.args if a != "" or step.skill != "put_near")
        reply = re.sub(r"^(Put|Stack|Take)", lambda m: "I " + _past(m.group(1)), step.text)
        return Program(step_index=index, source=f"vlamove.{step.skill}({args})", reply=reply)

    def evaluate(self, plan: Plan, obs: Observation) -> Verdict:
        if not plan.goal:
            return Verdict(False, "the plan has no checkable goal")
        try:
            problems = goals.check(obs.objects, plan.goal, view=self.view)
        except goals.GoalError as exc:
            missing = re.search(r"names '(\w+)', which is not in the scene", str(exc))
            if missing:
                return Verdict(
                    False, f"I can't see the {missing.group(1).replace('_', ' ')} any more"
                )
            return Verdict(False, str(exc))
        if problems:
            return Verdict(False, "; ".join(problems))
        return Verdict(True, plan.expected_outcome)


def _what_i_see(obs: Observation) -> str:
    labels = [o.label for o in obs.objects]
    if not labels:
        return "I don't see anything on the table"
    listed = ", ".join(f"the {lab}" for lab in labels[:-1]) + f" and the {labels[-1]}"
    return f"I see {listed if len(labels) > 1 else 'the ' + labels[0]}"


def _past(verb: str) -> str:
    return {"Put": "put", "Stack": "stacked", "Take": "took"}[verb]


def _holds(obs: Observation, clause: dict, view: View) -> bool:
    try:
        return goals.holds(obs.objects, [clause], view=view)
    except goals.GoalError:
        return False


_PLACES = frozenset({"in", "on", "near", *goals.SIDE_OF})


def _final_places(goal: list[dict]) -> list[dict]:
    """'put the clip in the box, then put it next to the box': where a later clause puts the
    same objects, the earlier place is no longer part of the goal."""
    out = []
    for k, c in enumerate(goal):
        objs = c.get("objects")
        later = [d for d in goal[k + 1 :] if d.get("pred") in _PLACES]
        if (
            c.get("pred") in _PLACES
            and isinstance(objs, list)
            and any(
                isinstance(d.get("objects"), list) and set(objs) <= set(d["objects"]) for d in later
            )
        ):
            continue
        out.append(c)
    return out


def _with_positions(clause: dict, obs: Observation) -> dict:
    """`unmoved` clauses carry where the objects were when the plan was made."""
    if clause.get("pred") != "unmoved" or "at" in clause:
        return clause
    at = {}
    for name in clause.get("objects", []):
        view = obs.find(name)
        if view is not None:
            at[name] = [round(view.position[0], 4), round(view.position[1], 4)]
    return {**clause, "at": at}
