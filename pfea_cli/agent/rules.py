"""The embedded `rules` brain: a deterministic grounded planner, converter and evaluator.

Planner: rules_lang.parse -> Intents, grounded against the Observation (what the camera sees) and
the catalog's facts -> ordered steps + a goal. Converter: one vlamove call per step. Evaluator:
the plan's goal predicates checked on the NEW observation (result-oriented, not the instruction).
"""

from __future__ import annotations

import json
import re

from pfea_cli.agent.brain import BrainError
from pfea_cli.knowledge import catalog as catalog_mod
from pfea_cli.knowledge import geometry, goals
from pfea_cli.language.grammar import Intent, ParseError, Selector, parse
from pfea_cli.messages import ObjectView, Observation, Plan, Program, Step, Verdict
from pfea_cli.perception.grounding import GroundingError, ground

DEFAULT_DEST = {
    "tool": "box",
    "snack": "box",
    "daily": "box",
    "fruit": "plate",
    "block": "box",
    "letter": "box",
}
"""Where 'organize/tidy the X' puts things when no destination is said."""


class _Refuse(Exception):
    def __init__(self, message: str, choices: tuple[str, ...] = (), phrase: str = "") -> None:
        super().__init__(message)
        self.choices = choices
        self.phrase = phrase


def _size(v: ObjectView) -> float:
    return float(
        v.attributes.get(
            "size_m", max(v.aabb_max[0] - v.aabb_min[0], v.aabb_max[1] - v.aabb_min[1])
        )
    )


def select(sel: Selector, obs: Observation, taken: set[str]) -> list[ObjectView]:
    movable = [o for o in obs.objects if not o.is_container]
    visible = {o.name for o in obs.objects}
    for name in sel.names:
        if name not in visible:
            label = catalog_mod.get(name).label
            raise _Refuse(f"I don't see {'an' if label[0] in 'aeiou' else 'a'} {label}")
    if sel.names:
        chosen = [o for o in movable if o.name in sel.names]
        chosen += [o for o in movable if o.category in sel.categories and o not in chosen]
    elif sel.categories:
        chosen = [o for o in movable if o.category in sel.categories]
        if not chosen:
            words = ", ".join(sel.categories)
            raise _Refuse(f"I don't see any {words} here")
    elif sel.everything:
        chosen = [o for o in movable if o.name not in taken]
    else:
        chosen = []
    if sel.colors:
        chosen = [o for o in chosen if o.color in sel.colors] or _refuse(
            f"I don't see any {sel.words}"
        )
    if sel.symmetric is not None:
        chosen = [o for o in chosen if o.attributes.get("symmetric") is sel.symmetric]
    if sel.superlative:
        key = "sides"
        have = [o for o in chosen if o.attributes.get(key) is not None]
        if not have:
            raise _Refuse(f"none of the {sel.words or 'objects'} has a number of sides I know")
        best = (max if sel.superlative[0] == "most" else min)(o.attributes[key] for o in have)
        chosen = [o for o in have if o.attributes[key] == best]
    chosen = [
        o
        for o in chosen
        if o.name not in sel.exclude_names and o.category not in sel.exclude_categories
    ]
    if sel.count is not None:
        if len(chosen) < sel.count:
            raise _Refuse(f"I see only {len(chosen)} {sel.words}, not {sel.count}")
        chosen = chosen[: sel.count]
    return chosen


def _refuse(msg: str) -> list[ObjectView]:
    raise _Refuse(msg)


def _dest(intent: Intent, obs: Observation, objs: list[ObjectView]) -> ObjectView | None:
    if intent.dest:
        try:
            return ground(intent.dest, obs, exclude=tuple(o.name for o in objs))
        except GroundingError as exc:
            labels = tuple(o.label for o in obs.objects if o.name in exc.candidates)
            raise _Refuse(str(exc), labels, intent.dest) from None
    if intent.kind == "stack":
        return None
    cats = {o.category for o in objs}
    for cat in cats:
        want = DEFAULT_DEST.get(cat)
        cands = [o for o in obs.objects if o.is_container and o.category == want]
        if len(cands) == 1:
            return cands[0]
    conts = [o for o in obs.objects if o.is_container]
    if len(conts) == 1:
        return conts[0]
    raise _Refuse("where should I put them? Say for example 'into the box'")


def _place_dest(intent: Intent, obs: Observation, objs: list[ObjectView]) -> ObjectView:
    """Where a placing intent puts `objs` (only a stack may stand on no base)."""
    dest = _dest(intent, obs, objs)
    if dest is None:
        raise _Refuse("where should I put them? Say for example 'into the box'")
    return dest


def _stack_order(objs: list[ObjectView], order: tuple[str, str] | None) -> list[ObjectView]:
    if order is None:
        return sorted(objs, key=lambda o: -_size(o))  # widest at the bottom is the stable default
    key, direction = order
    if key == "letter":
        missing = [o.label for o in objs if not o.attributes.get("letter")]
        if missing:
            raise _Refuse(f"the {missing[0]} has no letter, so I can't order it alphabetically")
        ranked = sorted(objs, key=lambda o: o.attributes["letter"])
    elif key == "sides":
        missing = [o.label for o in objs if o.attributes.get("sides") is None]
        if missing:
            raise _Refuse(f"I don't know how many sides the {missing[0]} has")
        ranked = sorted(objs, key=lambda o: o.attributes["sides"])
    else:
        ranked = sorted(objs, key=_size)
    return ranked[::-1] if direction == "desc" else ranked


def _pairs_by_color(
    objs: list[ObjectView], conts: list[ObjectView], same: bool
) -> list[tuple[ObjectView, ObjectView]]:
    if same:
        pairs = []
        for o in objs:
            match = [c for c in conts if c.color == o.color]
            if not match:
                raise _Refuse(f"there is no {o.color} {conts[0].category} for the {o.label}")
            pairs.append((o, match[0]))
        return pairs
    # A pairing where no object meets its own colour; with several bowls per colour any works.
    from itertools import permutations

    for order in permutations(conts, min(len(conts), len(objs))):
        pairs = [(o, order[i % len(order)]) for i, o in enumerate(objs)]
        if all(o.color != c.color for o, c in pairs):
            return pairs
    raise _Refuse("I can't give every block a bowl of another colour")


class RulesBrain:
    name = "rules"

    def plan(self, instruction: str, obs: Observation, feedback: str = "") -> Plan:
        try:
            intents = parse(instruction)
            return self._ground(intents, obs)
        except ParseError as exc:
            return Plan(steps=(), expected_outcome="", message=str(exc))
        except _Refuse as exc:
            return Plan(
                steps=(),
                expected_outcome="",
                message=str(exc),
                choices=exc.choices,
                ambiguous=exc.phrase,
            )

    def _ground(self, intents: list[Intent], obs: Observation) -> Plan:
        steps: list[Step] = []
        goal: list[dict] = []
        outcome: list[str] = []
        taken: set[str] = set()
        pending_split: tuple[list[ObjectView], ObjectView] | None = None
        for intent in intents:
            if intent.rest:
                if pending_split is None:
                    raise _Refuse("the rest of what? Say which objects go where")
                objs, first = pending_split
                dest = _place_dest(intent, obs, objs)
                half = max(1, len(objs) // 2)
                assign = [(o, first) for o in objs[:half]] + [(o, dest) for o in objs[half:]]
                goal.append(
                    {
                        "pred": "spread",
                        "objects": [o.name for o in objs],
                        "containers": [first.name, dest.name],
                    }
                )
                outcome.append(
                    f"the {', '.join(o.label for o in objs)} are spread over the {first.label} and the {dest.label}"  # noqa: E501
                )
                steps += self._moves(assign, obs)
                pending_split = None
                continue
            objs = [o for o in select(intent.objects, obs, taken) if o.name not in taken]
            if intent.kind == "stack":
                objs = objs or [
                    o
                    for o in obs.objects
                    if not o.is_container and o.category in ("block", "letter")
                ]
                if len(objs) < 2 and not intent.dest:
                    raise _Refuse("I need at least two objects to stack")
                base = _dest(intent, obs, objs)
                ordered = _stack_order(objs, intent.order)
                taken |= {o.name for o in ordered}
                clause = {"pred": "stack", "objects": [o.name for o in ordered]}
                if base is not None:
                    clause["base"] = base.name
                    steps.append(
                        Step(
                            f"Put the {ordered[0].label} on the {base.label}.",
                            "pick_place",
                            (ordered[0].label, base.label),
                        )
                    )
                for lower, upper in zip(ordered, ordered[1:]):
                    steps.append(
                        Step(
                            f"Stack the {upper.label} on the {lower.label}.",
                            "stack_on",
                            (upper.label, lower.label),
                        )
                    )
                goal.append(clause)
                seq = ", ".join(o.label for o in ordered)
                outcome.append(
                    f"a stack of, from the bottom: {seq}"
                    + (f", standing on the {base.label}" if base else "")
                )
                continue
            if not objs:
                raise _Refuse(f"I don't see any {intent.objects.words or 'objects'} to move")
            taken |= {o.name for o in objs}
            if intent.match:
                conts = [
                    o
                    for o in obs.objects
                    if o.is_container and (not intent.dest or intent.dest in o.label)
                ]
                if not conts:
                    raise _Refuse(f"I don't see any {intent.dest or 'containers'}")
                pairs = _pairs_by_color(objs, conts, intent.match == "same_color")
                goal.append(
                    {
                        "pred": "in",
                        "objects": [o.name for o in objs],
                        "container": [c.name for c in conts],
                        "match": intent.match,
                    }
                )
                outcome.append(
                    "every "
                    + (
                        "block is in the bowl of its own colour"
                        if intent.match == "same_color"
                        else "block is in a bowl of a different colour"
                    )
                )
                steps += self._moves(pairs, obs)
                continue
            dest = _place_dest(intent, obs, objs)
            if intent.split_with_next:
                pending_split = (sorted(objs, key=_size), dest)
                continue
            goal.append({"pred": "in", "objects": [o.name for o in objs], "container": dest.name})
            rel = "on" if dest.category == "plate" else "in"
            outcome.append(
                f"the {', '.join(o.label for o in objs)} {'is' if len(objs) == 1 else 'are all'} {rel} the {dest.label}"  # noqa: E501
            )
            # Small things first (the paper: a big apple placed first can crowd out the rest).
            steps += self._moves([(o, dest) for o in sorted(objs, key=_size)], obs)
            excluded = [o for o in obs.objects if o.name in intent.objects.exclude_names]
            for o in excluded:
                goal.append({"pred": "not_in", "objects": [o.name], "container": dest.name})
                outcome.append(f"the {o.label} is not {rel} the {dest.label}")
        if pending_split is not None:
            raise _Refuse(
                "some of them go there, and the rest where? Say for example 'and the rest into the red plate'"  # noqa: E501
            )
        plan = Plan(steps=tuple(steps), expected_outcome="; ".join(outcome) + ".", goal=tuple(goal))
        return self._skip_done(plan, obs)

    def _moves(self, pairs: list[tuple[ObjectView, ObjectView]], obs: Observation) -> list[Step]:
        steps = []
        for o, c in pairs:
            rel = "on" if c.category == "plate" else "into"
            steps.append(
                Step(f"Put the {o.label} {rel} the {c.label}.", "pick_place", (o.label, c.label))
            )
        return steps

    def _skip_done(self, plan: Plan, obs: Observation) -> Plan:
        """On a re-plan, leave out moves whose result already holds in the current scene."""
        by_label = {o.label: o for o in obs.objects}
        keep = []
        stack_ok = True
        for step in plan.steps:
            a = by_label.get(step.args[0]) if step.args else None
            b = by_label.get(step.args[1]) if len(step.args) > 1 else None
            done = (
                a is not None
                and b is not None
                and (geometry.is_in(a, b) if step.skill == "pick_place" else geometry.is_on(a, b))
            )
            if step.skill == "stack_on" or (
                step.skill == "pick_place" and b is not None and not b.is_container
            ):
                stack_ok = stack_ok and done
                done = stack_ok
            if not done:
                keep.append(step)
        if not keep and plan.steps:
            return Plan(
                steps=(),
                expected_outcome=plan.expected_outcome,
                goal=plan.goal,
                message="that is already done",
            )
        return Plan(steps=tuple(keep), expected_outcome=plan.expected_outcome, goal=plan.goal)

    def convert(self, step: Step, index: int, obs: Observation, feedback: str = "") -> Program:
        if not step.skill:
            raise BrainError(f"step {index + 1} has no skill call: {step.text}")
        args = ", ".join(json.dumps(a) for a in step.args)
        reply = (
            step.text.rstrip(".").replace("Put", "I put", 1).replace("Stack", "I stacked", 1) + "."
        )
        return Program(step_index=index, source=f"vlamove.{step.skill}({args})", reply=reply)

    def evaluate(self, plan: Plan, obs: Observation) -> Verdict:
        if not plan.goal:
            return Verdict(False, "the plan has no checkable goal")
        try:
            problems = goals.check(obs.objects, plan.goal)
        except goals.GoalError as exc:
            missing = re.search(r"goal names '(\w+)', which is not in the scene", str(exc))
            if missing:
                return Verdict(
                    False, f"I can't see the {missing.group(1).replace('_', ' ')} any more"
                )
            return Verdict(False, str(exc))
        if problems:
            return Verdict(False, "; ".join(problems))
        return Verdict(True, plan.expected_outcome)
