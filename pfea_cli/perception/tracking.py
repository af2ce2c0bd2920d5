"""What tabletop-seg remembers from the last frame (things do not vanish or change between looks).

A thing now partly hidden (under a block stacked on it) keeps the identity and place it was
recognised with; a stack of same-coloured blocks that depth and colour cannot cut apart is cut
at the tops of the blocks that stood there before; a container whose image something lying on it
cut in two is one container still; a thing the arm moved keeps its name where it lands; the
bottom block of a stack, out of sight, is still there under the others.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from pfea_cli.messages import ObjectView
from pfea_cli.perception.describe import Description
from pfea_cli.perception.looking import Recognizer, Seen, a_thing, join, sure
from pfea_cli.perception.recognize import Reading, Verdict
from pfea_cli.perception.segments import Plane, Segment
from pfea_cli.perception.splitting import is_hollow

TRACK_M = 0.01
"""A view centred within this of one of the last observation's boxes (xy), with its top as high
(within this), is the same object."""
HIDDEN_FRACTION = 0.7
"""A thing that stayed put but shows less than this fraction of its pixels is partly hidden: it
keeps the identity it was seen with."""
SAME_SIZE = (0.6, 1.5)
"""...and measures at most the second of these fractions of it across, and (when it was a
container) at least the first: a block in a bowl is not the bowl."""
STACK_STEP_M = 0.015
"""A segment rising this far above the top of a thing seen there before has something on it."""
STACK_SLACK_M = 0.003
"""Points up to this above the lower thing's top still belong to it."""
STACK_INSIDE = 0.8
"""...and at least this share of the points below the cut lie within its box."""


def split_stacks(
    segments: list[Segment], plane: Plane, previous: Sequence[ObjectView], min_pixels: int
) -> list[Segment]:
    """Cut segments at the tops of the non-containers that stood there in the last frame."""
    out: list[Segment] = []
    for seg in segments:
        out.extend(_cut(seg, plane, previous, min_pixels))
    return out


def _cut(
    seg: Segment, plane: Plane, previous: Sequence[ObjectView], min_pixels: int
) -> list[Segment]:
    if is_hollow(seg):
        return [seg]  # what stands in a container was split off it already
    lo, hi = seg.pts[:, :2].min(axis=0), seg.pts[:, :2].max(axis=0)
    top = float(np.percentile(seg.heights, 99))
    under: dict[float, ObjectView] = {}
    for p in previous:
        h = round(p.aabb_max[2] - plane.z_at(p.position[0], p.position[1]), 4)
        if (
            not p.is_container
            and lo[0] <= p.position[0] <= hi[0]
            and lo[1] <= p.position[1] <= hi[1]
            and seg.floor_m + STACK_STEP_M < h < top - STACK_STEP_M
        ):
            under[h] = p
    parts, rest, floor = [], np.ones(seg.size, bool), seg.floor_m
    for h in sorted(under):
        below = rest & (seg.heights <= h + STACK_SLACK_M)
        if below.sum() < min_pixels or (rest & ~below).sum() < min_pixels:
            continue
        if _inside(seg.pts[below, :2], under[h]) < STACK_INSIDE:
            continue  # what lies below is not that thing (a box's walls around it)
        parts.append(_part(seg, below, floor))
        rest &= ~below
        floor = h
    if not parts:
        return [seg]
    return [*parts, _part(seg, rest, floor)]


def _inside(xy: np.ndarray, v: ObjectView) -> float:
    m = TRACK_M
    x_in = (xy[:, 0] >= v.aabb_min[0] - m) & (xy[:, 0] <= v.aabb_max[0] + m)
    y_in = (xy[:, 1] >= v.aabb_min[1] - m) & (xy[:, 1] <= v.aabb_max[1] + m)
    return float((x_in & y_in).mean())


def _part(seg: Segment, sel: np.ndarray, floor: float) -> Segment:
    return Segment(seg.vs[sel], seg.us[sel], seg.pts[sel], seg.heights[sel], floor_m=floor)


def keep_containers(
    seen: list[Seen], previous: tuple[ObjectView, ...], recognizer: Recognizer | None
) -> list[Seen]:
    """Join the pieces of each container recognised in the last frame into one, named as it was
    (a banana across a plate cuts the plate's image in two)."""
    out = list(seen)
    for p in previous:
        if not (p.is_container and p.attributes.get("recognised")):
            continue
        colour = p.attributes.get("seen_color", p.color)
        pieces = [
            s
            for s in out
            if s.container is None
            and s.desc.attributes.get("seen_color") == colour
            and p.aabb_min[0] - TRACK_M <= s.desc.position[0] <= p.aabb_max[0] + TRACK_M
            and p.aabb_min[1] - TRACK_M <= s.desc.position[1] <= p.aabb_max[1] + TRACK_M
            and s.desc.aabb_max[2] > p.aabb_max[2] - TRACK_M  # (or more: a tool over its rim)
            and _across(s.desc.view("")) <= SAME_SIZE[1] * _across(p)
            and not (recognizer and a_thing(s, recognizer))  # a red block in the red bowl
        ]
        if not pieces:
            continue
        big = max(pieces, key=lambda s: s.seg.size)
        joined = join([s.seg for s in pieces]) if len(pieces) > 1 else big.seg
        whole = dataclasses.replace(big, seg=joined, container=p)
        drop = {id(s) for s in pieces if s is not big}
        out = [whole if s is big else s for s in out if id(s) not in drop]
    return out


def rest_on(views: list[ObjectView]) -> list[ObjectView]:
    """A thing whose lowest visible point is at the top of what stands under it rests on that
    (its own bottom is hidden behind it): its box starts there."""
    out = []
    for v in views:
        low = v.attributes.get("low_z")
        under = [
            u.aabb_max[2]
            for u in views
            if u is not v
            and not u.is_container
            and low is not None
            and u.aabb_min[0] - TRACK_M <= v.position[0] <= u.aabb_max[0] + TRACK_M
            and u.aabb_min[1] - TRACK_M <= v.position[1] <= u.aabb_max[1] + TRACK_M
            and v.aabb_min[2] + STACK_STEP_M < u.aabb_max[2] <= low + STACK_STEP_M
        ]
        if under and not v.is_container:
            z0, z1 = max(under), v.aabb_max[2]
            v = dataclasses.replace(
                v,
                position=(v.position[0], v.position[1], (z0 + z1) / 2),
                aabb_min=(v.aabb_min[0], v.aabb_min[1], z0),
                attributes={**v.attributes, "height_m": round(z1 - z0, 3)},
            )
        out.append(v)
    return out


def hidden_under(views: list[ObjectView], previous: tuple[ObjectView, ...]) -> list[ObjectView]:
    """Things recognised in the last frame, now out of sight, with something standing over where
    they were: they are still there, under it (the bottom block of a stack)."""
    names = {v.name for v in views}
    out = []
    for p in previous:
        if p.name in names or p.is_container or not p.attributes.get("recognised"):
            continue
        over = [
            v
            for v in views
            if p.aabb_min[0] - TRACK_M <= v.position[0] <= p.aabb_max[0] + TRACK_M
            and p.aabb_min[1] - TRACK_M <= v.position[1] <= p.aabb_max[1] + TRACK_M
            and v.aabb_max[2] > p.aabb_max[2] + STACK_STEP_M
            and not v.is_container
        ]
        if over:
            out.append(dataclasses.replace(p, attributes={**p.attributes, "hidden": True}))
    return out


def moved(
    seen: Sequence[Seen], verdicts: Sequence[Verdict], previous: tuple[ObjectView, ...]
) -> dict[int, str]:
    """Things recognised in the last frame and gone from sight, and unnamed things of their
    colour and size newly in view: the arm moved them (index -> name, when the pairing is the
    only one for that colour)."""
    named = {v.name for v in verdicts if v.name}
    gone = [
        p
        for p in previous
        if p.attributes.get("recognised") and not p.is_container and p.name not in named
    ]
    pairs: dict[int, list[ObjectView]] = {}
    for i, (s, v) in enumerate(zip(seen, verdicts)):
        if v.name is not None:
            continue
        colour = s.desc.attributes.get("seen_color")
        pairs[i] = [
            p
            for p in gone
            if p.attributes.get("seen_color", p.color) == colour
            and _across(s.desc.view("")) <= SAME_SIZE[1] * _across(p)
        ]
    out: dict[int, str] = {}
    for i, ps in pairs.items():
        if len(ps) == 1 and sum(any(q is ps[0] for q in other) for other in pairs.values()) == 1:
            out[i] = str(ps[0].attributes.get("reading", ps[0].name))
    return out


def still(view: ObjectView, kept: tuple[str, ObjectView | None] | None) -> ObjectView:
    """A thing now partly hidden (under a block stacked on it) is where it was: the centre of
    what is left in view is off-centre."""
    if kept is None or kept[1] is None:
        return view
    p = kept[1]
    return dataclasses.replace(
        view,
        yaw=p.yaw,
        position=(p.position[0], p.position[1], view.position[2]),
        aabb_min=(p.aabb_min[0], p.aabb_min[1], view.aabb_min[2]),
        aabb_max=(p.aabb_max[0], p.aabb_max[1], view.aabb_max[2]),
        attributes={
            **view.attributes,
            **({"footprint": p.attributes["footprint"]} if "footprint" in p.attributes else {}),
            "pixels_seen": p.attributes.get("pixels_seen", p.attributes["pixels"]),
        },
    )


def kept_identities(
    descs: Sequence[Description],
    readings: Sequence[Reading],
    previous: tuple[ObjectView, ...],
    recognizer: Recognizer,
) -> dict[int, tuple[str, ObjectView | None]]:
    """Segments that keep the name they had: still there, now partly hidden or unsure (index ->
    name, and the last frame's view of it when it is partly hidden)."""
    fixed: dict[int, tuple[str, ObjectView | None]] = {}
    for i, (d, r) in enumerate(zip(descs, readings)):
        p = same_place(d.view(""), previous)
        if p is None or not p.attributes.get("recognised"):
            continue
        seen = p.attributes.get("pixels_seen", p.attributes.get("pixels", 0))
        hidden = d.attributes["pixels"] < HIDDEN_FRACTION * seen
        if p.name in r.scores and (hidden or not sure(r, recognizer)):
            fixed[i] = (str(p.attributes.get("reading", p.name)), p if hidden else None)
    return fixed


def _across(v: ObjectView) -> float:
    return max(v.aabb_max[0] - v.aabb_min[0], v.aabb_max[1] - v.aabb_min[1])


def _same_size(view: ObjectView, p: ObjectView) -> bool:
    """As large across (a thing now partly hidden may look smaller; a container may not)."""
    ratio = _across(view) / max(_across(p), 1e-6)
    return ratio <= SAME_SIZE[1] and (ratio >= SAME_SIZE[0] or not p.is_container)


def same_place(view: ObjectView, previous: tuple[ObjectView, ...]) -> ObjectView | None:
    x, y = view.position[:2]
    colour = view.attributes.get("seen_color", view.color)
    same = [
        p
        for p in previous
        if p.attributes.get("seen_color", p.color) == colour
        and p.aabb_min[0] - TRACK_M <= x <= p.aabb_max[0] + TRACK_M
        and p.aabb_min[1] - TRACK_M <= y <= p.aabb_max[1] + TRACK_M
        and abs(p.aabb_max[2] - view.aabb_max[2]) < TRACK_M
        and _same_size(view, p)
    ]
    return min(same, key=lambda o: math.dist(o.position[:2], view.position[:2]), default=None)
