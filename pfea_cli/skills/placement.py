"""Where to put something down on the table next to a reference: a free spot on a side.

Pure functions of the perceived views (no arm, no simulator): `spot_beside` proposes centres on
the asked side (or every side), a few centimetres off the reference's footprint, and keeps the
first whose footprint clears everything else, lies inside the workspace and in the camera's
view. The goal predicates (knowledge/goals) judge the same geometry afterwards.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from pfea_cli.knowledge.geometry import (
    NEAR_GAP_M,
    SIDES,
    WALLED,
    View,
    centre,
    footprint,
    footprint_gap,
    half_extent,
    inside,
    is_in,
    is_on,
    on_table,
    polygon_gap,
    side_problem,
)
from pfea_cli.messages import ObjectView

GAPS_M = (0.05, 0.045, 0.055, 0.04, 0.06)
"""Gaps between the two footprints to try, best first (the skill promises 4-6 cm)."""
MIN_GAP_M, MAX_GAP_M = 0.035, 0.08
"""Bounds on the footprint gap of a shifted candidate (a round reference curves away)."""
SIDED_GAPS_M = (0.08, 0.10, 0.12, 0.15, 0.18)
SIDED_MAX_GAP_M = 0.19
"""On a named side ('right of the box') a crowded table may push the spot further out: still
plainly on that side (the side predicate allows up to SIDE_MAX_M between centres)."""
SHIFTS_M = (0.0, 0.02, -0.02, 0.04, -0.04, 0.06, -0.06, 0.09, -0.09, 0.12, -0.12, 0.15, -0.15)
"""Sideways shifts (across the side's direction) to try when the straight spot is taken."""
CLEAR_M = 0.025
"""Free space kept between the put-down object's footprint and every other object's; the
opening fingers need about this much beside the object."""
PHRASES = {"": "next to", "left": "left of", "right": "right of",
           "front": "in front of", "behind": "behind"}  # fmt: skip


@dataclass(frozen=True)
class Spot:
    x: float
    y: float
    """Where the object's centre goes, metres (world)."""
    side: str
    """The side of the reference it is on ('left', 'right', 'front', 'behind')."""
    turn: float = 0.0
    """How far to turn the object about the vertical before setting it down, radians (a long
    object turned a quarter fits where it would not lengthwise)."""


def moved_to(view: ObjectView, x: float, y: float, z0: float) -> ObjectView:
    """The same object with its centre at (x, y) and its bottom at z0 (same orientation)."""
    cx, cy = centre(view)
    dx, dy, dz = x - cx, y - cy, z0 - view.aabb_min[2]
    fp = view.attributes.get("footprint")
    attrs = dict(view.attributes)
    if fp:
        attrs["footprint"] = [(px + dx, py + dy) for px, py in fp]
    (x0, y0, z0_), (x1, y1, z1) = view.aabb_min, view.aabb_max
    return dataclasses.replace(
        view,
        position=(x, y, view.position[2] + dz),
        aabb_min=(x0 + dx, y0 + dy, z0_ + dz),
        aabb_max=(x1 + dx, y1 + dy, z1 + dz),
        attributes=attrs,
    )


def turned(view: ObjectView) -> ObjectView:
    """The same object turned a quarter about its centre: its outline and bounding box."""
    cx, cy = centre(view)
    fp = view.attributes.get("footprint")
    attrs = dict(view.attributes)
    if fp:
        attrs["footprint"] = [(cx - (py - cy), cy + (px - cx)) for px, py in fp]
    (x0, y0, z0), (x1, y1, z1) = view.aabb_min, view.aabb_max
    hx, hy = (x1 - x0) / 2, (y1 - y0) / 2
    return dataclasses.replace(
        view, aabb_min=(cx - hy, cy - hx, z0), aabb_max=(cx + hy, cy + hx, z1), attributes=attrs
    )


def spot_beside(
    held: ObjectView,
    ref: ObjectView,
    others: Sequence[ObjectView],
    side: str,
    view: View,
    allowed: Callable[[ObjectView], bool] = lambda v: True,
) -> Spot | None:
    """A free spot for `held` next to `ref`: on `side`, or ('') on whichever free side is
    nearest to where `held` is now. `others`: everything else on the table (`held` and `ref`
    are skipped). `allowed`: the workspace / camera-view test for a candidate placement."""
    if side and side not in SIDES:
        raise ValueError(f"side must be one of {', '.join(SIDES)} or '' (any), not '{side}'")
    blockers = [o for o in others if o.name not in (held.name, ref.name)]
    sides = (side,) if side else SIDES
    found = (_first_free(held, ref, blockers, sd, view, allowed) for sd in sides)
    spots = [s for s in found if s is not None]
    if not spots:  # lengthwise there is no room: turned a quarter, then
        quarter = turned(held)
        found = (_first_free(quarter, ref, blockers, sd, view, allowed) for sd in sides)
        spots = [dataclasses.replace(s, turn=math.pi / 2) for s in found if s is not None]
    if not spots:
        return None
    hx, hy = centre(held)
    return min(spots, key=lambda s: math.hypot(s.x - hx, s.y - hy))


def in_the_way(
    held: ObjectView,
    ref: ObjectView,
    others: Sequence[ObjectView],
    side: str,
    view: View,
    allowed: Callable[[ObjectView], bool] = lambda v: True,
) -> list[str]:
    """When there is no free spot: the labels of what takes the room on that side, most in
    the way first (empty when the room is outside the workspace or the view instead)."""
    blockers = [o for o in others if o.name not in (held.name, ref.name)]
    counts: dict[str, int] = {}
    for sd in (side,) if side else SIDES:
        u = view.direction(sd)
        w = (-u[1], u[0])
        rx, ry = centre(ref)
        back = half_extent(held, (-u[0], -u[1]))
        for gap in GAPS_M:
            for shift in SHIFTS_M:
                along = half_extent(ref, u) + gap + back
                there = moved_to(held, rx + u[0] * along + w[0] * shift,
                                 ry + u[1] * along + w[1] * shift, held.aabb_min[2])  # fmt: skip
                if not allowed(there):
                    continue  # out of reach or view: nothing there is in the way
                fp = footprint(there)
                for o in blockers:
                    if polygon_gap(fp, footprint(o)) < CLEAR_M:
                        counts[o.label] = counts.get(o.label, 0) + 1
    total = len(GAPS_M) * len(SHIFTS_M) * (1 if side else len(SIDES))
    return [lab for lab, n in sorted(counts.items(), key=lambda kv: -kv[1]) if n >= total / 4]


def _first_free(
    held: ObjectView,
    ref: ObjectView,
    blockers: Sequence[ObjectView],
    side: str,
    view: View,
    allowed: Callable[[ObjectView], bool],
) -> Spot | None:
    u = view.direction(side)
    w = (-u[1], u[0])
    rx, ry = centre(ref)
    # The held object's reach back towards the reference, so the gap is footprint to footprint.
    back = half_extent(held, (-u[0], -u[1]))
    gaps, most = (GAPS_M + SIDED_GAPS_M, SIDED_MAX_GAP_M) if side else (GAPS_M, MAX_GAP_M)
    for gap in gaps:
        along = half_extent(ref, u) + gap + back
        for shift in SHIFTS_M:
            x, y = rx + u[0] * along + w[0] * shift, ry + u[1] * along + w[1] * shift
            there = moved_to(held, x, y, held.aabb_min[2])
            if side_problem(there, ref, side, view):
                continue
            if not MIN_GAP_M <= footprint_gap(there, ref) <= most:
                continue
            fp = footprint(there)
            if any(polygon_gap(fp, footprint(o)) < CLEAR_M for o in blockers):
                continue
            if gap > SIDED_GAPS_M[2] and _behind_others((rx, ry), (x, y), blockers):
                continue  # further out, but not past other things: it would be next to them
            if allowed(there):
                return Spot(x, y, side)
    return None


def _behind_others(
    a: tuple[float, float], b: tuple[float, float], others: Sequence[ObjectView]
) -> bool:
    """Whether the straight line from a to b passes over another object."""
    n = max(2, int(math.dist(a, b) / 0.01))
    pts = [(a[0] + (b[0] - a[0]) * k / n, a[1] + (b[1] - a[1]) * k / n) for k in range(n + 1)]
    return any(inside(pt, footprint(o)) for o in others for pt in pts)


def spot_between(
    held: ObjectView,
    a: ObjectView,
    b: ObjectView,
    others: Sequence[ObjectView],
    allowed: Callable[[ObjectView], bool] = lambda v: True,
) -> Spot | None:
    """A free spot for `held` between `a` and `b`: on the line between their centres (then a
    little to either side of it), no more than NEAR_GAP_M from either outline."""
    if math.dist(centre(a), centre(b)) < 1e-6:
        return None
    blockers = [o for o in others if o.name not in (held.name, a.name, b.name)]
    for turn, body in ((0.0, held), (math.pi / 2, turned(held))):
        spot = _between_free(body, a, b, blockers, allowed)
        if spot is not None:
            return dataclasses.replace(spot, turn=turn)
    return None


def _between_free(
    held: ObjectView,
    a: ObjectView,
    b: ObjectView,
    blockers: Sequence[ObjectView],
    allowed: Callable[[ObjectView], bool],
) -> Spot | None:
    ax, ay = centre(a)
    bx, by = centre(b)
    dx, dy = bx - ax, by - ay
    length = math.hypot(dx, dy)
    ux, uy = dx / length, dy / length
    for t in (0.5, 0.45, 0.55, 0.4, 0.6, 0.35, 0.65):
        for shift in (0.0, 0.02, -0.02, 0.04, -0.04, 0.06, -0.06, 0.08, -0.08):
            x, y = ax + dx * t - uy * shift, ay + dy * t + ux * shift
            there = moved_to(held, x, y, held.aabb_min[2])
            gaps = (footprint_gap(there, a), footprint_gap(there, b))
            if min(gaps) < MIN_GAP_M - 0.015 or max(gaps) > NEAR_GAP_M:
                continue
            fp = footprint(there)
            if any(polygon_gap(fp, footprint(o)) < CLEAR_M for o in blockers):
                continue
            if allowed(there):
                return Spot(x, y, "")
    return None


def where_it_rests(
    obj: ObjectView | None, ref: ObjectView, side: str, view: View, state: Sequence[ObjectView]
) -> tuple[bool, str]:
    """After putting `obj` down: whether it is where it was meant to be, and a sentence that
    says where it actually came to rest ('the apple is left of the cup')."""
    if obj is None:
        return False, f"I can't see it next to the {ref.label} after putting it down"
    if not on_table(obj, state):
        return False, f"the {obj.label} did not come to rest on the table"
    gap = footprint_gap(obj, ref)
    actual = next((s for s in SIDES if not side_problem(obj, ref, s, view)), "")
    if side and actual != side:
        why = side_problem(obj, ref, side, view)
        return False, (
            f"the {obj.label} came to rest {gap:.2f} m from the {ref.label}, "
            f"not {PHRASES[side]} it ({why})"
        )
    if gap > (SIDED_MAX_GAP_M + 0.02 if side else NEAR_GAP_M):
        return False, f"the {obj.label} came to rest {gap:.2f} m from the {ref.label}, too far"
    where = PHRASES[actual] if actual else "next to"
    return True, f"put the {obj.label} {where} the {ref.label}"


def came_to_rest(
    obj: ObjectView | None,
    label: str,
    target: ObjectView,
    relation: str,
    state: Sequence[ObjectView],
) -> tuple[bool, str]:
    """After letting go of `obj` (`label`) over `target`: whether it rests `relation` ('in' /
    'on') the target, judged as the goal predicates judge it, and where it ended up if not
    ('the apple ended up next to the red plate, not on it')."""
    if obj is None:
        return False, f"I can't see the {label} after putting it down {relation} the {target.label}"
    if is_on(obj, target):
        return True, ""
    return False, f"the {obj.label} ended up {_where(obj, target, state)}, not {relation} it"


def _where(obj: ObjectView, target: ObjectView, state: Sequence[ObjectView]) -> str:
    others = [o for o in state if o.name not in (obj.name, target.name)]
    for other in others:
        if other.is_container and is_in(obj, other):
            return f"{'on' if other.category == 'plate' else 'in'} the {other.label}"
    for other in others:
        if not other.is_container and is_on(obj, other):
            return f"on the {other.label}"
    if inside(centre(obj), footprint(target)):
        edge = "rim" if target.category in WALLED else "edge"
        return f"on the {edge} of the {target.label}"
    gap = footprint_gap(obj, target)
    if gap <= NEAR_GAP_M:
        return f"next to the {target.label}"
    return f"{gap:.2f} m from the {target.label}"
