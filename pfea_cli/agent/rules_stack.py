"""Stacks and lines for the rules planner: which object goes at the bottom (an order, an explicit
sequence, 'X at the bottom', 'Y on top'), and lines of objects side by side."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from pfea_cli.agent.resolve import Refusal, Scene, resolve, resolve_dest, supports, the
from pfea_cli.knowledge import geometry
from pfea_cli.language.frames import LineUp, Ref, Stack
from pfea_cli.messages import ObjectView, Step

if TYPE_CHECKING:
    from pfea_cli.agent.rules_plan import Draft

SIDE = {"near": "", "left_of": "left", "right_of": "right", "in_front_of": "front",
        "behind": "behind"}  # fmt: skip


def _one(ref: Ref, scene: Scene, pool: list[ObjectView]) -> ObjectView:
    return resolve(ref.with_(plural=False, quantity=""), scene, pool)[0]


def plan_stack(s: Stack, scene: Scene, draft: Draft) -> None:
    base = _base(s, scene)
    pool = [o for o in scene.movable if base is None or o.name != base.name]
    if s.sequence:
        objs = [_one(r, scene, pool) for r in s.sequence]
    else:
        objs = [o for o in resolve(s.objects.with_(plural=True), scene, pool)]
        objs = [o for o in objs if o.name not in scene.kept or o.name in s.objects.named()]
        if s.count is not None:
            if len(objs) < s.count:
                raise Refusal(f"I see only {len(objs)} of them, not {s.count}")
            objs = sorted(objs, key=_size, reverse=True)[: s.count]
        objs = _ordered(objs, s, scene)
    if len(objs) < 2 and base is None:
        raise Refusal("I need at least two objects to stack")
    _steps(objs, base, draft)


def _base(s: Stack, scene: Scene) -> ObjectView | None:
    if s.base is None:
        return None
    base = resolve_dest(s.base.with_(plural=False), "on", scene)[0]
    if not (base.is_container or supports(base)):
        raise Refusal(f"I can't stack things on the {base.label}")
    return base


def _key(key: str, objs: list[ObjectView]) -> str:
    if key != "auto":
        return key
    if all(o.attributes.get("sides") is not None for o in objs):
        return "sides"
    if all(o.attributes.get("letter") for o in objs):
        return "letter"
    return "size"


def _value(o: ObjectView, key: str) -> Any:
    if key == "letter":
        letter = o.attributes.get("letter")
        if not letter:
            raise Refusal(f"the {o.label} has no letter, so I can't order it alphabetically")
        return letter
    if key == "sides":
        sides = o.attributes.get("sides")
        if sides is None:
            raise Refusal(f"I don't know how many sides the {o.label} has")
        return sides
    return geometry.volume(o)  # 'biggest first': a hexagon outweighs a square of the same width


def _ordered(objs: list[ObjectView], s: Stack, scene: Scene) -> list[ObjectView]:
    """Bottom to top: the order said, then 'X at the bottom' / 'Y on top' put in place."""
    order = s.order or _order_from_ends(s)
    if order is not None:
        key = _key(order[0], objs)
        ranked = sorted(objs, key=lambda o: _value(o, key))
        if order[1] == "desc":
            ranked.reverse()
    else:  # widest (then heaviest) at the bottom stands best
        ranked = sorted(objs, key=lambda o: (_size(o), geometry.volume(o)), reverse=True)
    top = _one(s.top, scene, objs) if s.top is not None else None
    bottom = _one(s.bottom, scene, objs) if s.bottom is not None else None
    if top is not None and ranked[-1] is not top and order is not None and ranked[0] is top:
        ranked.reverse()  # 'alphabetically with the A on top'
    if bottom is not None:
        ranked = [bottom] + [o for o in ranked if o is not bottom]
    if top is not None:
        ranked = [o for o in ranked if o is not top] + [top]
    return ranked


def _order_from_ends(s: Stack) -> tuple[str, str] | None:
    """'with the most sides at the bottom' / 'the one with the fewest sides on top'."""
    for ref, at_bottom in ((s.bottom, True), (s.top, False)):
        if ref is not None and ref.superlative is not None and not ref.names:
            quantity, end = ref.superlative
            key = quantity if quantity in ("sides", "size") else "size"
            high_first = (end == "max") == at_bottom
            return (key, "desc" if high_first else "asc")
    return None


def _steps(objs: list[ObjectView], base: ObjectView | None, draft: Draft) -> None:
    names = [o.name for o in objs]
    if base is not None:
        first = objs[0]
        skill = "pick_place" if base.is_container else "stack_on"
        check = (
            {"pred": "in", "objects": [first.name], "container": base.name}
            if base.is_container
            else {"pred": "on", "objects": [first.name], "base": base.name}
        )
        draft.add(Step(f"Put the {first.label} on the {base.label}.", skill,
                       (first.label, base.label)), check)  # fmt: skip
        draft.anchors.add(base.name)
    for lower, upper in zip(objs, objs[1:]):
        draft.add(Step(f"Stack the {upper.label} on the {lower.label}.", "stack_on",
                       (upper.label, lower.label)),
                  {"pred": "on", "objects": [upper.name], "base": lower.name})  # fmt: skip
    clause: dict[str, Any] = {"pred": "stack", "objects": names}
    if base is not None:
        clause["base"] = base.name
    draft.goal.append(clause)
    seq = ", ".join(o.label for o in objs)
    draft.outcome.append(f"a stack of, from the bottom: {seq}"
                         + (f", standing on the {base.label}" if base else ""))  # fmt: skip
    draft.moved |= set(names[1:] if base is None else names)
    if base is None:
        draft.anchors.add(names[0])
        draft.moved.add(names[0])


def plan_line(line: LineUp, scene: Scene, draft: Draft) -> None:
    objs = resolve(line.objects.with_(plural=True), scene)
    if line.reference is not None:
        anchor = resolve(line.reference.with_(plural=False), scene, list(scene.obs.objects))[0]
        relation = line.relation if line.relation in SIDE else "near"
        return _around(objs, anchor, relation, draft)
    if len(objs) < 2:
        raise Refusal("I need at least two objects to line up")
    if line.order is not None:
        key = _key(line.order[0], objs)
        objs = sorted(objs, key=lambda o: _value(o, key), reverse=line.order[1] == "desc")
    side = line.direction or ""
    pred = {"right": "left_of", "left": "right_of"}.get(side, "near")
    pairs = list(zip(objs, objs[1:]))
    k = _anchor_index(objs, side, scene) if side else 0
    for j in range(k - 1, -1, -1):  # the row before the anchor, built away from it
        prev, nxt = objs[j], objs[j + 1]
        draft.add(Step(f"Put the {prev.label} {_words(_opposite(side))} the {nxt.label}.",
                       "put_near", (prev.label, nxt.label, _opposite(side))),
                  _line_clause(pred, prev, nxt))  # fmt: skip
    for j in range(k + 1, len(objs)):  # and after it
        prev, nxt = objs[j - 1], objs[j]
        step = Step(f"Put the {nxt.label} {_words(side)} the {prev.label}.", "put_near",
                    (nxt.label, prev.label, side))  # fmt: skip
        draft.add(step, _line_clause(pred, prev, nxt))
    for prev, nxt in pairs:
        draft.goal.append(_line_clause(pred, prev, nxt))
    draft.outcome.append(f"{the(objs)} stand in a row" + (", left to right" if side == "right"
                                                          else ""))  # fmt: skip
    anchor = objs[k]
    draft.moved |= {o.name for o in objs if o is not anchor}
    draft.anchors.add(anchor.name)


ROW_GAP_M = 0.05
"""The gap put_near leaves between neighbours in a row."""


def _anchor_index(objs: list[ObjectView], side: str, scene: Scene) -> int:
    """Which object of the row stays put: one with room for the objects before it on one side
    and those after it on the other, an end of the row if it can, else the one with the most
    room to spare (the skills then say what is in the way)."""
    n = len(objs)

    def slack(k: int) -> float:
        before = sum(_size(o) + ROW_GAP_M for o in objs[:k])
        after = sum(_size(o) + ROW_GAP_M for o in objs[k + 1 :])
        room_before = _room(objs[k], _opposite(side), objs, scene) - _size(objs[k]) / 2
        room_after = _room(objs[k], side, objs, scene) - _size(objs[k]) / 2
        return min(room_before - before, room_after - after)

    order = sorted(range(n), key=lambda k: (k not in (0, n - 1), abs(k - (n - 1) / 2)))
    fits = [k for k in order if slack(k) >= 0]
    return fits[0] if fits else max(order, key=slack)


def _opposite(side: str) -> str:
    return {"right": "left", "left": "right", "front": "behind", "behind": "front"}[side]


def _room(o: ObjectView, side: str, row: list[ObjectView], scene: Scene) -> float:
    """Clear table from `o` towards `side`: to the nearest object not in the row (within a
    band as wide as a block) or the edge of the workspace."""
    sign = -1.0 if side in ("left", "behind") else 1.0
    axis = scene.right if side in ("left", "right") else scene.front
    across = scene.front if side in ("left", "right") else scene.right

    def along(v: ObjectView) -> float:
        return sign * (v.position[0] * axis[0] + v.position[1] * axis[1])

    def side_off(v: ObjectView) -> float:
        return v.position[0] * across[0] + v.position[1] * across[1]

    names = {r.name for r in row}
    x0, y0, x1, y1 = scene.bounds
    limit = max(sign * (x * axis[0] + y * axis[1]) for x in (x0, x1) for y in (y0, y1))
    ahead = [
        along(v) - _size(v) / 2
        for v in scene.obs.objects
        if v.name not in names and along(v) > along(o) and abs(side_off(v) - side_off(o)) < 0.1
    ]
    return min([limit, *ahead]) - along(o)


def _line_clause(pred: str, prev: ObjectView, nxt: ObjectView) -> dict[str, Any]:
    if pred == "near":
        return {"pred": "near", "objects": [nxt.name], "reference": prev.name}
    return {"pred": pred, "objects": [prev.name], "reference": nxt.name}


def _words(side: str) -> str:
    return {"right": "to the right of", "left": "to the left of"}.get(side, "next to")


def _around(objs: list[ObjectView], anchor: ObjectView, relation: str, draft: Draft) -> None:
    objs = [o for o in objs if o.name != anchor.name]
    for o in objs:
        draft.add(Step(f"Put the {o.label} by the {anchor.label}.", "put_near",
                       (o.label, anchor.label, SIDE[relation])),
                  {"pred": relation, "objects": [o.name], "reference": anchor.name})  # fmt: skip
    draft.goal.append({"pred": relation, "objects": [o.name for o in objs],
                       "reference": anchor.name})  # fmt: skip
    draft.outcome.append(f"{the(objs)} are lined up by the {anchor.label}")
    draft.moved |= {o.name for o in objs}
    draft.anchors.add(anchor.name)


def _size(v: ObjectView) -> float:
    return float(v.attributes.get("size_m", max(v.aabb_max[0] - v.aabb_min[0],
                                                v.aabb_max[1] - v.aabb_min[1])))  # fmt: skip
