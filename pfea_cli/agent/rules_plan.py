"""The rules brain's planner: a Command (what was said) on a Scene (what is seen) -> ordered skill
steps and the goal that says the command is done, including what must NOT move.

Each action of the command becomes steps and goal clauses; everything the command does not move
is held to `unmoved`, so "Done" means what was said holds and nothing else was disturbed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import permutations
from typing import Any

from pfea_cli.agent.resolve import (
    Refusal,
    Scene,
    measure,
    resolve,
    resolve_dest,
    supports,
    the,
)
from pfea_cli.agent.rules_stack import plan_line, plan_stack
from pfea_cli.language.frames import Command, Keep, LineUp, Pick, Place, Ref, Stack
from pfea_cli.messages import ObjectView, Step

DEFAULT_DEST = {"tool": "box", "snack": "box", "daily": "box", "fruit": "plate",
                "block": "box", "letter": "box", "stationery": "box"}  # fmt: skip
"""Where 'tidy / organize / pack away the X' puts things when no destination is said."""
SIDE = {"near": "", "left_of": "left", "right_of": "right", "in_front_of": "front",
        "behind": "behind"}  # fmt: skip
LOCATION_WORDS = {"in": "in", "on": "on", "near": "next to", "out_of": "out of"}


@dataclass
class Draft:
    steps: list[Step] = field(default_factory=list)
    checks: list[dict[str, Any] | None] = field(default_factory=list)
    """Per step: the clause that holds once it is done (to skip it on a re-plan)."""
    goal: list[dict[str, Any]] = field(default_factory=list)
    outcome: list[str] = field(default_factory=list)
    moved: set[str] = field(default_factory=set)
    dests: set[str] = field(default_factory=set)
    """Where earlier clauses put things ('on one plate ... and the pear on the other')."""
    anchors: set[str] = field(default_factory=set)
    """Objects others are placed on or next to: they must stay where they are too."""
    picked: list[tuple[int, list[ObjectView]]] = field(default_factory=list)

    def add(self, step: Step, check: dict[str, Any] | None) -> None:
        same = [s for s in self.steps if s.args[:1] == step.args[:1]]
        if step.args and same and (same[-1].skill, same[-1].args) == (step.skill, step.args):
            return  # 'get rid of the gum, put it in the box': the same move said twice
        self.steps.append(step)
        self.checks.append(check)


def plan_command(cmd: Command, scene: Scene) -> Draft:
    draft = Draft()
    keeps = [a for a in cmd.actions if isinstance(a, Keep) and not a.objects.rest]
    for keep in keeps:  # first, so 'everything' and 'the blocks' leave them out
        scene.kept |= {o.name for o in _kept(keep, scene)}
    for action in cmd.actions:
        if isinstance(action, Keep):
            continue
        elif isinstance(action, Pick):
            draft.picked.append((len(draft.steps), resolve(action.objects, scene)))
        elif isinstance(action, Place):
            _place(action, scene, draft)
        elif isinstance(action, Stack):
            plan_stack(action, scene, draft)
        elif isinstance(action, LineUp):
            plan_line(action, scene, draft)
        scene.taken = set(draft.moved) | draft.anchors  # what 'the other(s)' cannot mean
    for n, objs in draft.picked:  # 'pick up X and put it ...': moved by a later clause
        if not {o.label for o in objs} <= {s.args[0] for s in draft.steps[n:] if s.args}:
            raise Refusal(f"where should I put {the(objs)}?", asks=True)
    _stay_put(keeps, scene, draft)
    return draft


def _stay_put(keeps: list[Keep], scene: Scene, draft: Draft) -> None:
    """'leave the rest', 'don't touch the cup', and every object the command does not move."""
    for keep in keeps:
        kept = _kept(keep, scene)  # 'don't touch the mug' with no mug in view holds by itself
        clash = [o for o in kept if o.name in draft.moved]
        if clash:
            raise Refusal(f"you asked me to move {the(clash)} and to leave it where it is; "
                          "which do you mean?")  # fmt: skip
    if not draft.steps and not draft.goal:
        raise Refusal("I don't know what to move; say for example 'put the apple on the plate'")
    still = [o.name for o in scene.movable if o.name not in draft.moved]
    if still:
        draft.goal.append({"pred": "unmoved", "objects": still})
        views = [v for v in (scene.find(n) for n in still) if v is not None]
        verb = "stays where it is" if len(views) == 1 else "stay where they are"
        draft.outcome.append(f"{the(views)} {verb}")


def _named_here(ref: Ref, scene: Scene) -> list[ObjectView]:
    """Everything in view `ref` may mean (nothing when it means nothing there)."""
    try:
        return resolve(ref.with_(plural=True), scene, list(scene.obs.objects))
    except Refusal:
        return []


def _kept(keep: Keep, scene: Scene) -> list[ObjectView]:
    """What a leave-alone keeps: 'don't move the a or the h' keeps both (not either)."""
    out: list[ObjectView] = []
    for ref in keep.objects.alternatives or (keep.objects,):
        try:
            out += [o for o in resolve(ref.with_(plural=True), scene) if o not in out]
        except Refusal:
            continue
    return out


def _place(p: Place, scene: Scene, draft: Draft) -> None:
    if p.location:
        _refuse_location(p, scene)
    if p.relation == "out_of":
        return _take_out(p, scene, draft)
    spread = p.spread or p.per_dest is not None
    ref = p.objects.with_(plural=True, count=None) if p.per_dest is not None else p.objects
    # 'and the other block on the hexagon': not the hexagon either
    here = _named_here(p.dest[0], scene) if ref.rest and p.dest else []
    said = resolve(ref, scene, [o for o in scene.movable if o not in here])
    objs = [o for o in said if o.name not in draft.moved or p.objects.names]
    if not objs:
        return _said_twice(p, said, scene, draft)
    if p.order is not None:  # the moves one by one in the order said
        key, direction = p.order
        objs = sorted(objs, key=measure("letter" if key == "auto" else key, scene),
                      reverse=direction == "desc")  # fmt: skip
    if p.objects.quantity in ("some", "half") and not p.objects.rest and not spread:
        scene.rest_of = list(objs)  # 'some of the fruits here and the rest there'
        objs = sorted(objs, key=_size)[: max(1, len(objs) // 2)]
    one = len(objs) == 1 and len(p.dest) == 2 and p.per_dest is None  # 'the pliers': one thing
    if p.relation == "between" and (not spread or one):
        return _between(p, objs, scene, draft)
    if p.relation in SIDE:
        return _beside(p, objs, scene, draft)
    match = p.dest[0].match if p.dest else ""
    if match:
        return _matched(objs, scene, p, match, draft)
    dests = _destinations(p, objs, scene, draft)
    if p.spread or p.per_dest or (len(dests) > 1 and not _is_choice(p)):
        return _spread(p, objs, dests, draft)
    if len(dests) > 1:  # 'either the green or the blue bowl': the first will do
        return _into(objs, dests[0], draft, alternatives=dests)
    dest = dests[0]
    if not dest.is_container:
        return _onto(objs, dest, draft)
    _into(objs, dest, draft)


def _said_twice(p: Place, said: list[ObjectView], scene: Scene, draft: Draft) -> None:
    """'clear the table, everything goes into the box': said twice, done once. Another place
    for things placed already ('the fruit on the plate, and put them next to the cup') is
    asked about: never dropped."""
    if not p.dest:
        return
    where = {v.label for v in _named_here(p.dest[0], scene)}
    for o in said:
        before = [s for s in draft.steps if s.args and s.args[0] == o.label and len(s.args) > 1]
        if not before:
            continue
        last = before[-1]
        if last.args[1] in where and (p.relation in SIDE) == (last.skill == "put_near"):
            continue
        rel = _side_words(p.relation) if p.relation in SIDE else LOCATION_WORDS.get(p.relation)
        first = last.text.rstrip(".").split(f"the {o.label} ", 1)[-1]
        raise Refusal(f"you asked me to put {the(said)} in two places ({first}, and {rel} "
                      f"{p.dest[0].words}); where should "
                      f"{'it' if len(said) == 1 else 'they'} end up?", asks=True)  # fmt: skip


def _is_choice(p: Place) -> bool:
    return len(p.dest) > 1 or any(r.alternatives for r in p.dest)


def _refuse_location(p: Place, scene: Scene) -> None:
    holders = [o for o in scene.obs.objects if o.is_container]
    can = " or ".join(f"{'on' if o.category == 'plate' else 'in'} the {o.label}" for o in holders)
    place = p.location if p.location.split()[0] in ("my", "your", "the") else f"the {p.location}"
    where = f"{LOCATION_WORDS.get(p.relation, p.relation.replace('_', ' '))} {place}"
    try:
        what = the(resolve(p.objects, scene))
    except Refusal:
        what = p.objects.words or "things"
    lead = f"I can put things {can}; " if can else ""
    raise Refusal(f"{lead}I can't put {what} {where}")


def _destinations(p: Place, objs: list[ObjectView], scene: Scene, draft: Draft) -> list[ObjectView]:
    if not p.dest:
        if not p.tidy:  # 'put the cup': where?
            raise Refusal(f"where should I put {the(objs)}?", asks=True)
        return [_default_dest(objs, scene)]
    out: list[ObjectView] = []
    for ref in p.dest:
        refs = ref.alternatives or (ref,)
        for r in refs:
            many = p.spread or p.per_dest or r.plural
            relation = "in" if p.relation == "between" else p.relation
            if r.rest:  # 'the other (plate)': a destination no earlier clause used
                found = [
                    d
                    for d in resolve_dest(r.with_(rest=False, plural=True), relation, scene)
                    if d.name not in draft.dests
                ]
                if len(found) > 1 and not (r.categories or r.names or r.colors):
                    # 'on one plate ... and the lemon on the other': of the kind used before
                    used = {o.category for o in scene.obs.objects if o.name in draft.dests}
                    found = [d for d in found if d.category in used] or found
                if len(found) != 1:
                    raise Refusal(f"which one do you mean by '{r.words}'?")
            else:
                found = resolve_dest(r.with_(plural=bool(many) or r.plural), relation, scene)
            out += [d for d in found if d not in out and d.name not in {o.name for o in objs}]
    if not out:
        raise Refusal(f"I don't see where to put {the(objs)}")
    return out


def _default_dest(objs: list[ObjectView], scene: Scene) -> ObjectView:
    conts = [o for o in scene.obs.objects if o.is_container]
    for cat in dict.fromkeys(o.category for o in objs):
        want = [c for c in conts if c.category == DEFAULT_DEST.get(cat)]
        if len(want) == 1:
            return want[0]
    if len(conts) == 1:
        return conts[0]
    raise Refusal(f"where should I put {the(objs)}?", asks=True)


def _step_text(o: ObjectView, dest: ObjectView) -> str:
    rel = "on" if dest.category == "plate" or not dest.is_container else "into"
    return f"Put the {o.label} {rel} the {dest.label}."


def _into(
    objs: list[ObjectView],
    dest: ObjectView,
    draft: Draft,
    alternatives: list[ObjectView] | None = None,
) -> None:
    # Small things first (the paper: a big apple placed first can crowd out the rest).
    for o in sorted(objs, key=_size):
        draft.add(Step(_step_text(o, dest), "pick_place", (o.label, dest.label)),
                  {"pred": "in", "objects": [o.name], "container": dest.name})  # fmt: skip
    names = [d.name for d in (alternatives or [dest])]
    draft.goal.append({"pred": "in", "objects": [o.name for o in objs],
                       "container": names if alternatives else dest.name})  # fmt: skip
    rel = "on" if dest.category == "plate" else "in"
    where = " or ".join(f"the {d.label}" for d in (alternatives or [dest]))
    draft.outcome.append(f"{the(objs)} {'is' if len(objs) == 1 else 'are'} {rel} {where}")
    draft.moved |= {o.name for o in objs}
    draft.anchors.add(dest.name)
    draft.dests.add(dest.name)


def _onto(objs: list[ObjectView], base: ObjectView, draft: Draft) -> None:
    """'put the F on the A', 'the cookie on the soap': one thing set on top of another."""
    if not supports(base):
        raise Refusal(f"I can't put anything on the {base.label}")
    if len(objs) > 1:
        raise Refusal(f"I can only set one thing on the {base.label}; which one?",
                      tuple(o.label for o in objs), "")  # fmt: skip
    o = objs[0]
    draft.add(Step(f"Stack the {o.label} on the {base.label}.", "stack_on", (o.label, base.label)),
              {"pred": "on", "objects": [o.name], "base": base.name})  # fmt: skip
    draft.goal.append({"pred": "on", "objects": [o.name], "base": base.name})
    draft.outcome.append(f"the {o.label} is on the {base.label}")
    draft.moved.add(o.name)
    draft.anchors.add(base.name)


def _beside(p: Place, objs: list[ObjectView], scene: Scene, draft: Draft) -> None:
    ref = resolve(p.dest[0].with_(plural=False), scene, list(scene.obs.objects)) if p.dest else []
    if not ref:
        raise Refusal(f"next to what should I put {the(objs)}?")
    anchor = ref[0]
    objs = [o for o in objs if o.name != anchor.name]
    side = SIDE[p.relation]
    for o in objs:
        clause = {"pred": p.relation, "objects": [o.name], "reference": anchor.name}
        draft.add(Step(f"Put the {o.label} {_side_words(p.relation)} the {anchor.label}.",
                       "put_near", (o.label, anchor.label, side)), clause)  # fmt: skip
    draft.goal.append({"pred": p.relation, "objects": [o.name for o in objs],
                       "reference": anchor.name})  # fmt: skip
    draft.outcome.append(f"{the(objs)} {'is' if len(objs) == 1 else 'are'} "
                         f"{_side_words(p.relation)} the {anchor.label}")  # fmt: skip
    draft.moved |= {o.name for o in objs}
    draft.anchors.add(anchor.name)


def _between(p: Place, objs: list[ObjectView], scene: Scene, draft: Draft) -> None:
    """'put the eraser between the stapler and the box'."""
    pool = list(scene.obs.objects)
    refs = [resolve(r.with_(plural=False), scene, pool)[0] for r in p.dest]
    if len(refs) != 2 or len(objs) != 1:
        raise Refusal("between which two? Say for example 'between the cup and the plate'")
    (o,), (a, b) = objs, refs
    clauses = [{"pred": "near", "objects": [o.name], "reference": r.name} for r in (a, b)]
    text = f"Put the {o.label} between the {a.label} and the {b.label}."
    draft.add(Step(text, "put_between", (o.label, a.label, b.label)), None)
    draft.goal += clauses
    draft.outcome.append(f"the {o.label} is between the {a.label} and the {b.label}")
    draft.moved.add(o.name)
    draft.anchors |= {a.name, b.name}


def _side_words(relation: str) -> str:
    return {"near": "next to", "left_of": "to the left of", "right_of": "to the right of",
            "in_front_of": "in front of", "behind": "behind"}[relation]  # fmt: skip


def _take_out(p: Place, scene: Scene, draft: Draft) -> None:
    from pfea_cli.agent.resolve import is_inside

    box = resolve_dest(p.dest[0], "in", scene)[0] if p.dest else None
    objs = resolve(p.objects, scene)
    for o in objs:
        inside = is_inside(o, scene)
        if box is None or inside is None or inside.name != box.name:
            where = f"the {box.label}" if box else "anything"
            raise Refusal(f"the {o.label} is not in {where}, so there is nothing to take out")
        draft.add(Step(f"Take the {o.label} out of the {box.label}.", "put_near",
                       (o.label, box.label, "")), {"pred": "not_in", "objects": [o.name],
                                                   "container": box.name})  # fmt: skip
    draft.goal.append({"pred": "not_in", "objects": [o.name for o in objs],
                       "container": box.name if box else ""})  # fmt: skip
    draft.outcome.append(f"{the(objs)} out of the {box.label if box else 'container'}")
    draft.moved |= {o.name for o in objs}


def _spread(p: Place, objs: list[ObjectView], dests: list[ObjectView], draft: Draft) -> None:
    """'divide the fruit between the plates', 'two fruits on each plate', 'one block in each
    bowl': every destination gets its share."""
    per = p.per_dest
    if per is not None:
        need = per * len(dests)
        if len(objs) < need:
            raise Refusal(f"I see only {len(objs)} of them, not {need}")
        objs = sorted(objs, key=_size)[:need]
    ordered = sorted(objs, key=_size)
    share = per or max(1, -(-len(ordered) // len(dests)))
    for i, d in enumerate(dests):
        part = ordered[i * share : (i + 1) * share] if i < len(dests) - 1 else ordered[i * share :]
        if per is not None:
            part = ordered[i * per : (i + 1) * per]
        if part:
            _into(part, d, draft)


def _matched(objs: list[ObjectView], scene: Scene, p: Place, match: str, draft: Draft) -> None:
    """'each block in the bowl of its colour' / 'of another colour'."""
    head = p.dest[0]
    conts = resolve_dest(head.with_(plural=True, match=""), p.relation, scene)
    pairs = _pairs_by_color(objs, conts, match == "same_color")
    for o, c in pairs:
        draft.add(Step(_step_text(o, c), "pick_place", (o.label, c.label)),
                  {"pred": "in", "objects": [o.name], "container": c.name})  # fmt: skip
    draft.goal.append({"pred": "in", "objects": [o.name for o in objs],
                       "container": [c.name for c in conts], "match": match})  # fmt: skip
    kind = "its own colour" if match == "same_color" else "a different colour"
    draft.outcome.append(f"every one of {the(objs)} is in a {conts[0].category} of {kind}")
    draft.moved |= {o.name for o in objs}
    draft.anchors |= {c.name for c in conts}


def _pairs_by_color(
    objs: list[ObjectView], conts: list[ObjectView], same: bool
) -> list[tuple[ObjectView, ObjectView]]:
    if same:
        pairs = []
        for o in objs:
            match = [c for c in conts if c.color == o.color]
            if not match:
                raise Refusal(f"there is no {o.color} {conts[0].category} for the {o.label}")
            pairs.append((o, match[0]))
        return pairs
    for order in permutations(conts, min(len(conts), len(objs))):
        pairs = [(o, order[i % len(order)]) for i, o in enumerate(objs)]
        if all(o.color != c.color for o, c in pairs):
            return pairs
    raise Refusal("I can't give every one of them a container of another colour")


def _size(v: ObjectView) -> float:
    return float(v.attributes.get("size_m", max(v.aabb_max[0] - v.aabb_min[0],
                                                v.aabb_max[1] - v.aabb_min[1])))  # fmt: skip


def describe_ref(ref: Ref) -> str:
    return ref.words or "them"
