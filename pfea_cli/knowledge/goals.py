"""Goal predicates over a scene state: `in`, `not_in`, `on`, `stack`, `spread`.

The same code checks the simulator's true state (task success) and a perceived Observation (the
rules evaluator), so a state is just a sequence of ObjectViews. Objects are named directly or by
selectors: `category:fruit`, `color:red`, `all` (every non-container), `most:sides`,
`fewest:sides`, comma-joined for AND (`category:block,most:sides`); a clause may add `except`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from pfea_cli.knowledge.geometry import is_in, is_on
from pfea_cli.messages import ObjectView

PREDICATES = ("in", "not_in", "on", "stack", "spread")


class GoalError(ValueError):
    """A goal clause is malformed or names objects the scene does not have."""


def select(
    state: Sequence[ObjectView], selector: str | Sequence[str], exclude: Sequence[str] = ()
) -> list[ObjectView]:
    """Resolve a selector (or a list of names/selectors) against the state."""
    if not isinstance(selector, str):
        out: list[ObjectView] = []
        for s in selector:
            out += [v for v in select(state, s, exclude) if v not in out]
        return out
    views = list(state)
    for term in [t.strip() for t in selector.split(",") if t.strip()]:
        key, _, val = term.partition(":")
        if term == "all":
            views = [v for v in views if not v.is_container]
        elif key == "category":
            views = [v for v in views if v.category == val]
        elif key == "color":
            views = [v for v in views if v.color == val]
        elif key in ("most", "fewest"):
            have = [v for v in views if v.attributes.get(val) is not None]
            if not have:
                raise GoalError(f"selector '{term}': no object has '{val}'")
            best = (max if key == "most" else min)(v.attributes[val] for v in have)
            views = [v for v in have if v.attributes[val] == best]
        elif not val:
            views = [v for v in views if v.name == term]
            if not views:
                raise GoalError(f"goal names '{term}', which is not in the scene")
        else:
            raise GoalError(
                f"unknown selector '{term}'; use a name, category:, color:, most:, fewest: or all"
            )
    return [v for v in views if v.name not in exclude]


def _label(v: ObjectView) -> str:
    return f"the {v.label}"


def check_clause(state: Sequence[ObjectView], clause: dict[str, Any]) -> list[str]:
    """Return what is wrong (empty when the clause holds)."""
    pred = clause.get("pred")
    if pred not in PREDICATES:
        raise GoalError(f"unknown goal predicate {pred!r}; use one of {', '.join(PREDICATES)}")
    exclude = clause.get("except", [])
    if isinstance(exclude, str):
        exclude = [exclude]
    objs = select(state, clause.get("objects", "all"), exclude)
    if not objs:
        raise GoalError(f"goal {clause}: its objects select nothing in this scene")
    problems: list[str] = []
    if pred in ("in", "not_in", "on"):
        key = "base" if pred == "on" else "container"
        if key not in clause:
            raise GoalError(f"goal '{pred}' needs '{key}'")
        targets = select(state, clause[key])
        if not targets:
            raise GoalError(f"goal {clause}: '{clause[key]}' selects nothing in this scene")
        match = clause.get("match", "")
        for o in objs:
            ok_targets = [t for t in targets if t.name != o.name]
            if match == "same_color":
                ok_targets = [t for t in ok_targets if t.color == o.color]
            elif match == "different_color":
                ok_targets = [t for t in ok_targets if t.color != o.color]
            test = is_on if pred == "on" else is_in
            inside = any(test(o, t) for t in ok_targets)
            if pred == "not_in" and any(is_in(o, t) for t in targets):
                problems.append(f"{_label(o)} should not be in {_label(targets[0])}")
            elif pred != "not_in" and not inside:
                where = " or ".join(_label(t) for t in ok_targets[:3]) or "a matching container"
                problems.append(f"{_label(o)} is not {'on' if pred == 'on' else 'in'} {where}")
    elif pred == "stack":
        problems += _check_stack(state, objs, clause)
    elif pred == "spread":
        conts = select(state, clause.get("containers", []))
        if len(conts) < 2:
            raise GoalError("goal 'spread' needs at least two containers")
        counts = {c.name: 0 for c in conts}
        for o in objs:
            home = [c for c in conts if is_in(o, c)]
            if not home:
                problems.append(f"{_label(o)} is in none of {', '.join(_label(c) for c in conts)}")
            else:
                counts[home[0].name] += 1
        problems += [f"the {c.label} has nothing on it" for c in conts if counts[c.name] == 0]
    return problems


def _check_stack(
    state: Sequence[ObjectView], objs: list[ObjectView], clause: dict[str, Any]
) -> list[str]:
    order = clause.get("order", "given")
    base = select(state, clause["base"])[0] if clause.get("base") else None
    if order == "any":
        # Find the bottom (on the base, or lowest) and follow what rests on what.
        objs = sorted(objs, key=lambda v: v.aabb_min[2])
    problems = []
    bottom = objs[0]
    if base is not None and not is_on(bottom, base):
        problems.append(f"{_label(bottom)} is not on {_label(base)}")
    if base is None and bottom.aabb_min[2] > 0.01:
        problems.append(f"{_label(bottom)} should stand on the table at the bottom")
    for lower, upper in zip(objs, objs[1:]):
        if not is_on(upper, lower):
            problems.append(f"{_label(upper)} is not on {_label(lower)}")
    return problems


def check(state: Sequence[ObjectView], goal: Sequence[dict[str, Any]]) -> list[str]:
    problems: list[str] = []
    for clause in goal:
        problems += check_clause(state, clause)
    return problems


def holds(state: Sequence[ObjectView], goal: Sequence[dict[str, Any]]) -> bool:
    return not check(state, goal)
