"""Goal predicates over a scene state: `in`, `not_in`, `on`, `stack`, `spread`, `unmoved`,
`near`, `left_of`, `right_of`, `in_front_of`, `behind`.

The same code checks the simulator's true state (task success) and a perceived Observation (the
rules evaluator), so a state is just a sequence of ObjectViews. `initial`, when given, is the
starting layout: selectors are resolved on it ("the leftmost block" is the one that was
leftmost) and `unmoved` measures against it. Objects are named directly or by selectors (see
knowledge/selectors.py); a clause may add `except`. `container`, `base` and `reference` may be
lists: any of them will do. Directions are the user's, who looks from the camera (`view`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from pfea_cli.knowledge.geometry import (
    DEFAULT_VIEW,
    NEAR_GAP_M,
    View,
    footprint_gap,
    is_in,
    is_on,
    on_table,
    side_problem,
)
from pfea_cli.knowledge.selectors import GoalError, select
from pfea_cli.messages import ObjectView

__all__ = ["GoalError", "PREDICATES", "check", "check_clause", "holds", "select", "validate"]

SIDE_OF = {"left_of": "left", "right_of": "right", "in_front_of": "front", "behind": "behind"}
PREDICATES = ("in", "not_in", "on", "stack", "spread", "unmoved", "near", *SIDE_OF)
_FIELDS: dict[str, set[str]] = {
    "in": {"container", "match", "count"},
    "not_in": {"container", "match"},
    "on": {"base", "match", "count"},
    "stack": {"base", "order", "top"},
    "spread": {"containers"},
    "unmoved": {"at"},
    **{p: {"reference"} for p in ("near", *SIDE_OF)},
}
_REQUIRED = {
    "in": "container",
    "not_in": "container",
    "on": "base",
    "spread": "containers",
    **{p: "reference" for p in ("near", *SIDE_OF)},
}
_COMMON = {"pred", "objects", "except"}
CLAUSE_FIELDS = frozenset(_COMMON.union(*_FIELDS.values()))
"""Every field any clause may have (task files are checked against the clause's own set)."""
UNMOVED_TOL_M = 0.03
"""`unmoved`: an object whose centre is at most this far (xy) from where it was has not moved."""
RELATION = {
    "in": "in",
    "on": "on",
    "near": "near",
    "left_of": "left of",
    "right_of": "right of",
    "in_front_of": "in front of",
    "behind": "behind",
}


def validate(clause: Any) -> None:
    """Raise GoalError naming what is wrong with a clause's shape (not with the scene)."""
    if not isinstance(clause, dict):
        raise GoalError(f"a goal clause must be a table, not {clause!r}")
    pred = clause.get("pred")
    if pred not in PREDICATES:
        raise GoalError(f"unknown goal predicate {pred!r}; use one of {', '.join(PREDICATES)}")
    allowed = _COMMON | _FIELDS[pred]
    bad = set(clause) - allowed
    if bad:
        raise GoalError(f"goal '{pred}' has unknown field(s) {sorted(bad)}; "
                        f"it takes {', '.join(sorted(allowed - {'pred'}))}")  # fmt: skip
    if pred in _REQUIRED and _REQUIRED[pred] not in clause:
        raise GoalError(f"goal '{pred}' needs '{_REQUIRED[pred]}'")
    count = clause.get("count")
    if count is not None and (isinstance(count, bool) or not isinstance(count, int) or count < 0):
        raise GoalError(f"goal '{pred}': count must be a whole number >= 0, not {count!r}")
    if clause.get("order", "given") not in ("given", "any"):
        raise GoalError(f"goal 'stack': order must be 'given' or 'any', not {clause['order']!r}")
    if "top" in clause and not isinstance(clause["top"], str):
        raise GoalError(f"goal 'stack': top must name one object, not {clause['top']!r}")
    if clause.get("match", "") not in ("", "same_color", "different_color"):
        raise GoalError(f"goal '{pred}': match must be same_color or different_color")
    _validate_at(clause.get("at"))


def _validate_at(at: Any) -> None:
    if at is None:
        return
    if not isinstance(at, dict):
        raise GoalError(f"goal 'unmoved': at must map names to [x, y], not {at!r}")
    for name, xy in at.items():
        ok = isinstance(xy, (list, tuple)) and len(xy) == 2
        if not ok or not all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in xy):
            raise GoalError(f"goal 'unmoved': at.{name} must be [x, y] in metres, not {xy!r}")


class _Scene:
    """The state to judge, the layout selectors are resolved on, and the user's view."""

    def __init__(
        self, state: Sequence[ObjectView], initial: Sequence[ObjectView] | None, view: View
    ) -> None:
        self.state = list(state)
        self.initial = None if initial is None else list(initial)
        self.base: list[ObjectView] = self.state if self.initial is None else self.initial
        self.view = view
        self.by_name = {v.name: v for v in self.state}

    def names(self, selector: Any, exclude: Sequence[str] = ()) -> list[str]:
        return [v.name for v in select(self.base, selector, exclude, self.view)]

    def pick(self, selector: Any, exclude: Sequence[str] = (), what: str = "") -> list[ObjectView]:
        """The selected objects as they are in the state; an out-of-view one is a GoalError."""
        out = []
        for name in self.names(selector, exclude):
            if name not in self.by_name:
                raise GoalError(f"goal names '{name}', which is not in the scene")
            out.append(self.by_name[name])
        if not out and what:
            raise GoalError(f"goal {what}: '{selector}' selects nothing in this scene")
        return out


def _label(v: ObjectView) -> str:
    return f"the {v.label}"


def _labels(views: Sequence[ObjectView], join: str = "or") -> str:
    names = [_label(v) for v in views]
    return names[0] if len(names) == 1 else f"{', '.join(names[:-1])} {join} {names[-1]}"


def check_clause(
    state: Sequence[ObjectView],
    clause: dict[str, Any],
    initial: Sequence[ObjectView] | None = None,
    view: View = DEFAULT_VIEW,
) -> list[str]:
    """Return what is wrong (empty when the clause holds)."""
    validate(clause)
    scene = _Scene(state, initial, view)
    pred = clause["pred"]
    exclude = clause.get("except", [])
    exclude = [exclude] if isinstance(exclude, str) else list(exclude)
    if pred == "unmoved":
        return _check_unmoved(scene, clause, exclude)
    objs = scene.pick(clause.get("objects", "all"), exclude)
    if not objs:
        raise GoalError(f"goal {clause}: its objects select nothing in this scene")
    if pred in ("in", "not_in", "on"):
        return _check_in_on(scene, objs, clause)
    if pred == "stack":
        return _check_stack(scene, objs, clause)
    if pred == "spread":
        return _check_spread(scene, objs, clause)
    return _check_beside(scene, objs, clause)


def _check_in_on(scene: _Scene, objs: list[ObjectView], clause: dict[str, Any]) -> list[str]:
    pred = clause["pred"]
    key = "base" if pred == "on" else "container"
    targets = scene.pick(clause[key], what=f"'{pred}'")
    match = clause.get("match", "")
    test = is_on if pred == "on" else is_in
    problems: list[str] = []
    placed: list[ObjectView] = []
    for o in objs:
        ok_targets = [t for t in targets if t.name != o.name]
        if match == "same_color":
            ok_targets = [t for t in ok_targets if t.color == o.color]
        elif match == "different_color":
            ok_targets = [t for t in ok_targets if t.color != o.color]
        if pred == "not_in":
            home = next((t for t in targets if is_in(o, t)), None)
            if home is not None:
                problems.append(f"{_label(o)} should not be in {_label(home)}")
        elif any(test(o, t) for t in ok_targets):
            placed.append(o)
        else:
            where = _labels(ok_targets[:3]) if ok_targets else "a matching container"
            problems.append(f"{_label(o)} is not {RELATION[pred]} {where}")
    count = clause.get("count")
    if count is None:
        return problems
    if len(placed) == count:
        return []
    which = f" ({_labels(placed, 'and')})" if placed else ""
    return [
        f"exactly {count} of {_labels(objs, 'and')} should be {RELATION[pred]} "
        f"{_labels(targets)}, not {len(placed)}{which}"
    ]


def _check_stack(scene: _Scene, objs: list[ObjectView], clause: dict[str, Any]) -> list[str]:
    bases = scene.pick(clause["base"], what="'stack'") if clause.get("base") else []
    if clause.get("order", "given") == "any":
        # Find the bottom (on the base, or lowest) and follow what rests on what.
        objs = sorted(objs, key=lambda v: v.aabb_min[2])
    problems = []
    bottom = objs[0]
    if bases and not any(is_on(bottom, b) for b in bases):
        problems.append(f"{_label(bottom)} is not on {_labels(bases)}")
    if not bases and bottom.aabb_min[2] > 0.01:
        problems.append(f"{_label(bottom)} should stand on the table at the bottom")
    for lower, upper in zip(objs, objs[1:]):
        if not is_on(upper, lower):
            problems.append(f"{_label(upper)} is not on {_label(lower)}")
    top = clause.get("top")
    if top:
        wants = scene.pick(top, what="'stack' top")
        want = wants[0]
        if len(wants) != 1 or want not in objs:
            raise GoalError(f"goal 'stack': top '{top}' is not one of the stacked objects")
        if clause.get("order", "given") == "given" and want is not objs[-1]:
            raise GoalError(f"goal 'stack': top '{top}' is not the last of the given order")
        if objs[-1] is not want:
            problems.append(f"{_label(want)} should be at the top, not {_label(objs[-1])}")
    return problems


def _check_spread(scene: _Scene, objs: list[ObjectView], clause: dict[str, Any]) -> list[str]:
    conts = scene.pick(clause.get("containers", []))
    if len(conts) < 2:
        raise GoalError("goal 'spread' needs at least two containers")
    counts = {c.name: 0 for c in conts}
    problems = []
    for o in objs:
        home = [c for c in conts if is_in(o, c)]
        if not home:
            problems.append(f"{_label(o)} is in none of {', '.join(_label(c) for c in conts)}")
        else:
            counts[home[0].name] += 1
    return problems + [f"the {c.label} has nothing on it" for c in conts if counts[c.name] == 0]


def _check_unmoved(scene: _Scene, clause: dict[str, Any], exclude: list[str]) -> list[str]:
    at = clause.get("at") or {}
    names = _unmoved_names(scene, clause.get("objects", "all"), at, exclude)
    was = {v.name: v for v in scene.initial or ()}
    problems = []
    for name in names:
        if name in at:
            x0, y0 = at[name]
        elif name in was:
            x0, y0 = was[name].position[:2]
        else:
            raise GoalError(f"goal 'unmoved': where was '{name}'? give at.{name} = [x, y] "
                            "or check against the initial state")  # fmt: skip
        now = scene.by_name.get(name)
        if now is None:
            problems.append(f"I can't see the {name.replace('_', ' ')} to tell it stayed put")
            continue
        moved = math.hypot(now.position[0] - x0, now.position[1] - y0)
        if moved > UNMOVED_TOL_M:
            problems.append(f"{_label(now)} was moved ({moved:.2f} m) but should have stayed put")
    return problems


def _unmoved_names(scene: _Scene, selector: Any, at: dict, exclude: list[str]) -> list[str]:
    """Whom the clause is about; a name with a position in `at` counts even out of view."""
    known = {v.name for v in scene.base}
    names: list[str] = []
    for s in [selector] if isinstance(selector, str) else list(selector):
        found = [s] if s in at and s not in known else scene.names(s, exclude)
        names += [n for n in found if n not in names and n not in exclude]
    return names


def _check_beside(scene: _Scene, objs: list[ObjectView], clause: dict[str, Any]) -> list[str]:
    pred = clause["pred"]
    refs = scene.pick(clause["reference"], what=f"'{pred}'")
    problems = []
    for o in objs:
        others = [r for r in refs if r.name != o.name]
        if not others:
            raise GoalError(f"goal '{pred}': {o.name} cannot be {RELATION[pred]} itself")
        if not on_table(o, scene.state):
            problems.append(f"{_label(o)} should stand on the table {RELATION[pred]} "
                            f"{_labels(others)}")  # fmt: skip
            continue
        if pred == "near":
            gap = min(footprint_gap(o, r) for r in others)
            if gap > NEAR_GAP_M:
                problems.append(
                    f"{_label(o)} is not near {_labels(others)} ({gap:.2f} m between them)"
                )
            continue
        why = [side_problem(o, r, SIDE_OF[pred], scene.view) for r in others]
        if all(why):
            problems.append(f"{_label(o)} is not {RELATION[pred]} {_labels(others)} ({why[0]})")
    return problems


def check(
    state: Sequence[ObjectView],
    goal: Sequence[dict[str, Any]],
    initial: Sequence[ObjectView] | None = None,
    view: View = DEFAULT_VIEW,
) -> list[str]:
    problems: list[str] = []
    for clause in goal:
        problems += check_clause(state, clause, initial, view)
    return problems


def holds(
    state: Sequence[ObjectView],
    goal: Sequence[dict[str, Any]],
    initial: Sequence[ObjectView] | None = None,
    view: View = DEFAULT_VIEW,
) -> bool:
    return not check(state, goal, initial, view)
