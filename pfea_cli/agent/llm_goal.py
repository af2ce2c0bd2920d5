"""The checkable side of an LLM's plan: its goal completed, doubted, and judged on the scene.

- `complete_goal`: the planner's goal clauses, plus a clause for each step whose object the goal
  leaves out (pick_place -> in/on, stack_on -> on, put_near -> near/left_of ...), plus any goal
  from elsewhere (the rules parser's, when it understood the instruction), plus `unmoved` for
  every object no step moves: what the user did not ask about stays where it is.
- `doubts`: what to send back to the planner before anything moves: a goal or a step that moves
  objects the user never mentioned, a step whose target disagrees with the goal.
- `judge`: the predicates checked on the perceived scene; an LLM evaluator is asked only about
  what they cannot express, and its verdict is overruled where it contradicts them.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import replace
from typing import Any

from pfea_cli.agent.brain import clip
from pfea_cli.agent.llm_reply import Labels
from pfea_cli.knowledge import goals
from pfea_cli.knowledge.catalog import CATEGORY_WORDS, catalog, tag_phrases
from pfea_cli.knowledge.geometry import DEFAULT_VIEW, View
from pfea_cli.messages import ObjectView, Observation, Plan, Step, Verdict

PLACING = ("in", "on", "stack", "near", "left_of", "right_of", "in_front_of", "behind")
"""Predicates that say where an object must end up (its `objects` are moved by the plan)."""
_SIDE_PRED = {"left": "left_of", "right": "right_of", "front": "in_front_of", "behind": "behind"}
_ALL_WORDS = {"all", "every", "everything", "each", "item", "object", "thing", "rest", "other",
              "remaining", "stuff", "them", "they", "desk", "table"}  # fmt: skip
_WORD = re.compile(r"[a-z]+")


def targets(clause: dict[str, Any]) -> list[str]:
    """The container(s), base(s) or reference(s) a clause names."""
    for key in ("container", "base", "reference"):
        value = clause.get(key)
        if value:
            return [value] if isinstance(value, str) else list(value)
    return []


def clause_names(clause: dict[str, Any], objs: Sequence[ObjectView]) -> list[str]:
    """The object names a clause is about (selectors resolved on `objs`)."""
    try:
        chosen = goals.select(objs, clause.get("objects", []), clause.get("except", []))
    except goals.GoalError:
        return []
    return [v.name for v in chosen]


def step_clause(step: Step, labels: Labels) -> dict[str, Any] | None:
    """The goal a grounded move step implies; None for other steps."""
    views = [labels.find(a) for a in step.args[:2]]
    if len(views) < 2 or views[0] is None or views[1] is None:
        return None
    obj, target = views[0].name, views[1]
    if step.skill == "pick_place":
        key, pred = ("container", "in") if target.is_container else ("base", "on")
        return {"pred": pred, "objects": [obj], key: target.name}
    if step.skill == "stack_on":
        return {"pred": "on", "objects": [obj], "base": target.name}
    if step.skill == "put_near":
        side = step.args[2] if len(step.args) > 2 else ""
        return {"pred": _SIDE_PRED.get(side, "near"), "objects": [obj], "reference": target.name}
    return None


def movers(plan: Plan, labels: Labels) -> list[str]:
    """Names of the objects the plan's steps pick up."""
    out = []
    for step in plan.steps:
        view = labels.find(step.args[0]) if step.args and step.skill != "say" else None
        if view is not None and view.name not in out:
            out.append(view.name)
    return out


def complete_goal(plan: Plan, obs: Observation, extra: Iterable[dict[str, Any]] = ()) -> Plan:
    labels = Labels(obs)
    goal = [dict(c) for c in plan.goal if c.get("pred") != "unmoved"]
    placed = {n for c in goal if c["pred"] in PLACING for n in clause_names(c, obs.objects)}
    for step in plan.steps:
        clause = step_clause(step, labels)
        if clause is not None and clause["objects"][0] not in placed:
            goal.append(clause)
            placed.add(clause["objects"][0])
    for clause in extra:
        if clause not in goal and clause.get("pred") != "unmoved":
            goal.append(dict(clause))
    moving = set(movers(plan, labels)) | placed
    still = [v for v in obs.objects if v.name not in moving]
    extra_unmoved = [c for c in extra if c.get("pred") == "unmoved"]
    if still:
        at = {v.name: [round(v.position[0], 4), round(v.position[1], 4)] for v in still}
        goal.append({"pred": "unmoved", "objects": [v.name for v in still], "at": at})
    goal += [dict(c) for c in extra_unmoved]
    outcome = plan.expected_outcome or outcome_text(goal, obs)
    return replace(plan, goal=tuple(goal), expected_outcome=outcome)


def _label(name: str, obs: Observation) -> str:
    view = obs.find(name)
    return f"the {view.label}" if view is not None else f"'{name}'"


def _join(names: Sequence[str], obs: Observation) -> str:
    labels = [_label(n, obs) for n in names]
    return labels[0] if len(labels) == 1 else f"{', '.join(labels[:-1])} and {labels[-1]}"


def describe_clause(clause: dict[str, Any], obs: Observation) -> str:
    """One clause in words ('the apple is in the red plate')."""
    pred = clause["pred"]
    objs = clause.get("objects", [])
    names = [objs] if isinstance(objs, str) else list(objs)
    who = _join(names, obs) if names else "everything"
    be = "is" if len(names) == 1 else "are"
    if pred == "unmoved":
        return f"{who} {'stays where it was' if len(names) == 1 else 'stay where they were'}"
    if pred == "stack":
        base = targets(clause)
        on = f" on {_join(base, obs)}" if base else ""
        return f"{who} form a stack{on}, bottom to top"
    relation = goals.RELATION.get(pred, "not in" if pred == "not_in" else pred)
    aims = targets(clause)
    where = " or ".join(_label(t, obs) for t in aims) if aims else "its target"
    return f"{who} {be} {relation} {where}"


def outcome_text(goal: Sequence[dict[str, Any]], obs: Observation) -> str:
    parts = [describe_clause(c, obs) for c in goal if c.get("pred") != "unmoved"]
    text = "; ".join(parts) or "nothing moves"
    return text[:1].upper() + text[1:] + "."


def _words(text: str) -> set[str]:
    out = set()
    for w in _WORD.findall(text.lower()):
        out.add(w)
        if len(w) > 3 and w.endswith("s"):
            out.add(w[:-1])
        if len(w) > 4 and w.endswith("es"):
            out.add(w[:-2])
    return out


def _describes(view: ObjectView, said: set[str], text: str) -> bool:
    """Whether the words left once the scene's labels are taken out could describe `view`: its
    colour, category, aliases or what it is for ('the red things', 'the fruit')."""
    entry = catalog().get(view.name)
    words = _words(f"{view.color} {view.category}")
    phrases = list(CATEGORY_WORDS.get(view.category, ()))
    if entry is not None:
        words |= _words(" ".join(entry.aliases))
        phrases += [p for p, tag in tag_phrases().items() if tag in entry.tags]
    return bool(words & said) or any(re.search(rf"\b{re.escape(p)}\b", text) for p in phrases)


def mentioned(instruction: str, obs: Observation) -> set[str] | None:
    """Names of the objects the instruction may be about, by its words; None when it speaks of
    everything ('all items', 'the rest')."""
    text = " " + " ".join(_WORD.findall(instruction.lower())) + " "
    if _words(text) & _ALL_WORDS:
        return None
    named = set()
    for view in sorted(obs.objects, key=lambda v: -len(v.label)):
        label = " " + " ".join(_WORD.findall(view.label.lower())) + " "
        if label in text or label.rstrip() + "s " in text:
            named.add(view.name)
            text = text.replace(label, " ").replace(label.rstrip() + "s ", " ")
    said = _words(text)
    return named | {v.name for v in obs.objects if _describes(v, said, text)}


def doubts(
    plan: Plan, obs: Observation, asked: set[str] | None, own: Sequence[dict[str, Any]] = ()
) -> str:
    """What to send back to the planner about its (completed) plan, whose own goal clauses
    were `own`; '' when nothing."""
    labels = Labels(obs)
    problems = []
    moving = set(movers(plan, labels))
    moving |= {n for c in plan.goal if c["pred"] in PLACING for n in clause_names(c, obs.objects)}
    if asked is not None:
        extra = sorted(moving - asked)
        if extra:
            problems.append(f"the instruction does not ask to move {_join(extra, obs)}; plan only "
                            "what it asks for and leave everything else where it is")  # fmt: skip
    for i, step in enumerate(plan.steps, 1):
        implied = step_clause(step, labels)
        if implied is None:
            continue
        obj, target = implied["objects"][0], targets(implied)[0]
        wants = [c for c in own if c["pred"] in ("in", "on") and obj in c.get("objects", [])]
        if wants and not any(target in targets(c) for c in wants):
            problems.append(f"step {i} puts {_label(obj, obs)} on {_label(target, obs)}, but "
                            f"the goal says {describe_clause(wants[0], obs)}")  # fmt: skip
    return "; ".join(problems)


def keep_to(plan: Plan, obs: Observation, asked: set[str]) -> Plan:
    """The plan without the steps and goal clauses that move objects outside `asked`."""
    labels = Labels(obs)
    steps = []
    for step in plan.steps:
        mover = labels.find(step.args[0]) if step.args else None
        if mover is None or mover.name in asked:
            steps.append(step)
    goal = []
    for clause in plan.goal:
        if clause["pred"] in PLACING:
            names = [n for n in clause_names(clause, obs.objects) if n in asked]
            if not names:
                continue
            clause = {**clause, "objects": names}
        goal.append(clause)
    return replace(plan, steps=tuple(steps), goal=tuple(goal))


def judge(plan: Plan, obs: Observation, view: View = DEFAULT_VIEW) -> tuple[list[str], list[str]]:
    """(what is wrong, what holds) for the plan's goal on the perceived scene."""
    wrong, right = [], []
    for clause in plan.goal:
        try:
            problems = goals.check_clause(obs.objects, clause, view=view)
        except goals.GoalError as exc:
            missing = re.search(r"names '(\w+)', which is not in the scene", str(exc))
            problems = [f"I can't see the {missing.group(1).replace('_', ' ')} any more"
                        if missing else str(exc)]  # fmt: skip
        if problems:
            wrong += [p for p in problems if p not in wrong]  # the parser's goal may repeat it
        else:
            right.append(describe_clause(clause, obs))
    return wrong, right


def checkable(plan: Plan) -> bool:
    """The goal says where things end up (not only what stays put) and nothing is left for an
    LLM to judge."""
    return not plan.unchecked and any(c.get("pred") != "unmoved" for c in plan.goal)


def overrule(llm: Verdict, plan: Plan, obs: Observation) -> Verdict:
    """The LLM evaluator's verdict, unless it says 'not complete' only about objects whose
    clauses all hold on the scene (judge found nothing wrong): then the scene wins, and the
    reason says what was overruled."""
    if llm.success:
        return llm
    text = llm.reason.lower()
    named = [v for v in obs.objects if v.label.lower() in text]
    covered = {n for c in plan.goal for n in [*clause_names(c, obs.objects), *targets(c)]}
    if not named or any(v.name not in covered for v in named):
        return llm
    facts = "; ".join(describe_clause(c, obs) for c in plan.goal
                      if set(clause_names(c, obs.objects)) & {v.name for v in named})  # fmt: skip
    return Verdict(True, f"{plan.expected_outcome} (the LLM evaluator said \"{clip(llm.reason)}\"; "
                         f"overruled: the scene shows {clip(facts, 240)})")  # fmt: skip
