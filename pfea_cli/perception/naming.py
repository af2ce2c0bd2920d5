"""tabletop-seg's segments become named ObjectViews: recognised, tracked from frame to frame.

Each segment is described (describe.py) and measured (measure.py); a Recognizer (recognize.py
over the catalog and the user's taught objects) reads it. A confident reading names it (name,
label, category, colour and catalog facts); close readings leave it described ("yellow object")
with `attributes["maybe"]`; no reading leaves it described. Every view carries
`attributes["readings"]`: [(name, probability), ...] best first.

What was seen in the last frame carries over: a thing now partly hidden (under a block stacked
on it) keeps the identity it was recognised with, and a stack of same-coloured blocks that
depth and colour cannot cut apart is cut at the tops of the blocks that stood there before.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from pfea_cli.messages import ObjectView
from pfea_cli.perception.describe import Description, describe_segment
from pfea_cli.perception.measure import Measurement, measure
from pfea_cli.perception.recognize import Candidate, Reading, Verdict, assign, read
from pfea_cli.perception.segments import Plane, Segment
from pfea_cli.perception.splitting import is_hollow
from pfea_cli.perception.taught import crop_features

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

READINGS_KEPT = 3


@dataclasses.dataclass
class Recognizer:
    """Names segments from their measurements (see recognize.py)."""

    candidates: list[Candidate]
    min_p: float
    """A reading this probable (0..1) names a segment..."""
    ratio: float
    """...unless the next one is at least this fraction of it."""

    def by_name(self) -> dict[str, Candidate]:
        return {c.name: c for c in self.candidates}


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


@dataclasses.dataclass(eq=False)
class Seen:
    """One segment and what was made of it."""

    seg: Segment
    desc: Description
    measurement: Measurement | None = None
    reading: Reading | None = None
    container: ObjectView | None = None
    """The container of the last frame these are the pieces of (what lies on it may cut its
    image in two): containers stay where they are (the arm never moves one)."""


def keep_containers(seen: list[Seen], previous: tuple[ObjectView, ...]) -> list[Seen]:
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
            and abs(s.desc.aabb_max[2] - p.aabb_max[2]) < TRACK_M
            and _across(s.desc.view("")) <= SAME_SIZE[1] * _across(p)
            and not _a_thing(s)  # a red block in the red bowl is no piece of it
        ]
        if not pieces:
            continue
        big = max(pieces, key=lambda s: s.seg.size)
        joined = _join([s.seg for s in pieces]) if len(pieces) > 1 else big.seg
        whole = dataclasses.replace(big, seg=joined, container=p)
        drop = {id(s) for s in pieces if s is not big}
        out = [whole if s is big else s for s in out if id(s) not in drop]
    return out


def look(
    segments: Sequence[Segment], plane: Plane, rgb: np.ndarray, recognizer: Recognizer | None
) -> list[Seen]:
    """Describe, measure and read every segment; parts cut apart by colour of which none is a
    known thing, but which together are one (a two-coloured mug), are joined again."""
    seen = [_look_at(sg, plane, rgb, recognizer) for sg in segments]
    if recognizer is None:
        return seen
    groups: dict[int, list[int]] = {}
    for i, s in enumerate(seen):
        if s.seg.group >= 0:
            groups.setdefault(s.seg.group, []).append(i)
    drop: set[int] = set()
    joined: list[Seen] = []
    for idx in groups.values():
        if len(idx) < 2 or any(_sure(seen[i].reading, recognizer) for i in idx):
            continue  # a part is something known (the upper block of a stack): keep them apart
        whole = _look_at(_join([seen[i].seg for i in idx]), plane, rgb, recognizer)
        if _sure(whole.reading, recognizer):
            drop |= set(idx)
            joined.append(whole)
    return [s for i, s in enumerate(seen) if i not in drop] + joined


def _a_thing(s: Seen) -> bool:
    """Confidently something that is not a container."""
    r = s.reading
    if r is None or not r.ranked or r.ranked[0][1] < 0.5:
        return False
    return not s.measurement or not s.measurement.hollow and s.desc.attributes["height_m"] > 0.02


def _look_at(seg: Segment, plane: Plane, rgb: np.ndarray, recognizer: Recognizer | None) -> Seen:
    d = describe_segment(seg, rgb, plane)
    if recognizer is None:
        return Seen(seg, d)
    m = measure(seg, rgb, d.shape)
    taught = any(c.features is not None for c in recognizer.candidates)
    feats = crop_features(rgb, seg) if taught else None
    return Seen(seg, d, m, read(m, recognizer.candidates, feats))


def _join(parts: list[Segment]) -> Segment:
    return Segment(
        np.concatenate([p.vs for p in parts]),
        np.concatenate([p.us for p in parts]),
        np.concatenate([p.pts for p in parts]),
        np.concatenate([p.heights for p in parts]),
        floor_m=min(p.floor_m for p in parts),
    )


def _sure(reading: Reading | None, recognizer: Recognizer) -> bool:
    ranked = reading.ranked if reading is not None else []
    return (
        bool(ranked)
        and ranked[0][1] >= recognizer.min_p
        and (len(ranked) < 2 or ranked[1][1] < recognizer.ratio * ranked[0][1])
    )


def views_from(
    seen: Sequence[Seen],
    previous: tuple[ObjectView, ...] = (),
    recognizer: Recognizer | None = None,
) -> list[ObjectView]:
    """Name every looked-at segment (in order), uniquely."""
    if recognizer is None:
        views = [_inherit(s.desc.view(_base_name_of(s.desc)), previous) for s in seen]
        return _unique_names(views)
    descs = [s.desc for s in seen]
    readings = [s.reading for s in seen if s.reading is not None]
    kept = _kept_identities(descs, readings, previous, recognizer)
    for i, s in enumerate(seen):
        if s.container is not None:
            kept[i] = (str(s.container.attributes.get("reading", s.container.name)), s.container)
    fixed = {i: name for i, (name, _) in kept.items()}
    verdicts = assign(readings, recognizer.min_p, recognizer.ratio, fixed)
    cands = recognizer.by_name()
    views = [
        _still(_named(s.desc, s.measurement, v, cands, previous), kept.get(i))
        for i, (s, v) in enumerate(zip(seen, verdicts))
        if s.measurement is not None
    ]
    return _unique_names(_rest_on(views + _hidden_under(views, previous)))


def _rest_on(views: list[ObjectView]) -> list[ObjectView]:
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


def _hidden_under(views: list[ObjectView], previous: tuple[ObjectView, ...]) -> list[ObjectView]:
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


def _still(view: ObjectView, kept: tuple[str, ObjectView | None] | None) -> ObjectView:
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


def _kept_identities(
    descs: Sequence[Description],
    readings: Sequence[Reading],
    previous: tuple[ObjectView, ...],
    recognizer: Recognizer,
) -> dict[int, tuple[str, ObjectView | None]]:
    """Segments that keep the name they had: still there, now partly hidden or unsure (index ->
    name, and the last frame's view of it when it is partly hidden)."""
    fixed: dict[int, tuple[str, ObjectView | None]] = {}
    for i, (d, r) in enumerate(zip(descs, readings)):
        p = _same_place(d.view(""), previous)
        if p is None or not p.attributes.get("recognised"):
            continue
        seen = p.attributes.get("pixels_seen", p.attributes.get("pixels", 0))
        hidden = d.attributes["pixels"] < HIDDEN_FRACTION * seen
        if p.name in r.scores and (hidden or not _sure(r, recognizer)):
            fixed[i] = (str(p.attributes.get("reading", p.name)), p if hidden else None)
    return fixed


def _across(v: ObjectView) -> float:
    return max(v.aabb_max[0] - v.aabb_min[0], v.aabb_max[1] - v.aabb_min[1])


def _same_size(view: ObjectView, p: ObjectView) -> bool:
    """As large across (a thing now partly hidden may look smaller; a container may not)."""
    ratio = _across(view) / max(_across(p), 1e-6)
    return ratio <= SAME_SIZE[1] and (ratio >= SAME_SIZE[0] or not p.is_container)


def _same_place(view: ObjectView, previous: tuple[ObjectView, ...]) -> ObjectView | None:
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


_DESCRIBED = ("aliases", "name_base", "sides", "corners", "shape", "container", "footprint")
"""Attributes of a description that a recognised identity replaces."""


def _named(
    d: Description,
    m: Measurement,
    v: Verdict,
    cands: dict[str, Candidate],
    previous: tuple[ObjectView, ...],
) -> ObjectView:
    readings = [(n, round(p, 3)) for n, p in v.ranked[:READINGS_KEPT]]
    if v.name is None:
        view = _inherit(d.view(_base_name_of(d)), previous)
        attrs: dict[str, Any] = {**view.attributes, "readings": readings}
        if v.maybe:
            attrs["maybe"] = v.maybe
            cats = {cands[n].category for n in v.maybe}
            if len(cats) == 1 and view.category == "object":
                view = dataclasses.replace(view, category=cats.pop())
        return dataclasses.replace(view, attributes=attrs)
    c = cands[v.name]
    facts = c.entry.attributes() if c.entry is not None else {"container": c.look.hollow}
    attrs = {k: val for k, val in d.attributes.items() if k not in _DESCRIBED}
    attrs.update(facts)
    attrs.update(size_m=d.attributes["size_m"], readings=readings, recognised=True, reading=c.name)
    attrs["low_z"] = round(d.aabb_min[2] + m.low_m, 4)
    if m.letter is not None and c.letter:
        attrs["letter_p"] = round(m.letter.get(c.letter, 0.0), 3)
    pose = d.as_container if attrs.get("container") else d.as_object
    if attrs.get("container"):
        attrs["footprint"] = d.footprint
    assert pose is not None
    view = d.view(c.name)
    return dataclasses.replace(
        view,
        label=c.label,
        category=c.category,
        color=c.color,
        position=(pose.position[0], pose.position[1], view.position[2]),
        yaw=pose.yaw,
        attributes=attrs,
    )


def _inherit(view: ObjectView, previous: tuple[ObjectView, ...]) -> ObjectView:
    """A described block now partly hidden under another keeps the description it had."""
    p = _same_place(view, previous)
    if p is None:
        return view
    seen = p.attributes.get("pixels_seen", p.attributes.get("pixels", 0))
    hidden = view.attributes["pixels"] < HIDDEN_FRACTION * seen
    if p.category == "block" and (view.category == "object" or hidden):
        # It shows only its sides now: it is still the block it was, where it was (the
        # centroid of what is left in view is off-centre).
        kept: dict[str, Any] = {
            k: p.attributes[k]
            for k in ("sides", "corners", "shape", "aliases", "name_base")
            if k in p.attributes
        }
        return dataclasses.replace(
            view,
            name=_base_name(p),
            label=p.label,
            category=p.category,
            yaw=p.yaw,
            position=(p.position[0], p.position[1], view.position[2]),
            aabb_min=(p.aabb_min[0], p.aabb_min[1], view.aabb_min[2]),
            aabb_max=(p.aabb_max[0], p.aabb_max[1], view.aabb_max[2]),
            attributes={**view.attributes, **kept, "pixels_seen": seen},
        )
    return view


def _base_name_of(d: Description) -> str:
    return str(d.attributes.get("name_base") or d.label.replace(" ", "_"))


def _base_name(view: ObjectView) -> str:
    if view.attributes.get("recognised"):
        return str(view.attributes.get("reading", view.name))
    return str(view.attributes.get("name_base") or view.label.replace(" ", "_"))


def _unique_names(views: list[ObjectView]) -> list[ObjectView]:
    """Shared names get the colour in front, then a number: no one of several answers to the
    bare phrase ('square block') by accident. A shared label becomes the name in words."""
    for attempt in ("colour", "number"):
        names = [v.name for v in views]
        dup = {n for n in names if names.count(n) > 1}
        if not dup:
            break
        counts: dict[str, int] = {}
        out = []
        for v in views:
            name = v.name
            if name in dup and attempt == "colour" and not name.startswith(v.color):
                name = f"{v.color}_{name}"
            elif name in dup and attempt == "number":
                counts[name] = counts.get(name, 0) + 1
                name = f"{name}_{counts[name]}"
            out.append(dataclasses.replace(v, name=name))
        views = out
    labels = [v.label for v in views]
    return [
        dataclasses.replace(v, label=v.name.replace("_", " ")) if labels.count(v.label) > 1 else v
        for v in views
    ]
