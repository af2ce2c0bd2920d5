"""tabletop-seg's segments become named ObjectViews: recognised, tracked from frame to frame.

Each segment is described (describe.py) and measured (measure.py); a Recognizer (recognize.py
over the catalog and the user's taught objects) reads it. A confident reading names it (name,
label, category, colour and catalog facts); close readings leave it described ("yellow object")
with `attributes["maybe"]`; no reading leaves it described. Every view carries
`attributes["readings"]`: [(name, probability), ...] best first.

What was seen in the last frame carries over (tracking.py).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

from pfea_cli.messages import ObjectView
from pfea_cli.perception.describe import Description
from pfea_cli.perception.looking import READINGS_KEPT, Recognizer, Seen
from pfea_cli.perception.measure import Measurement
from pfea_cli.perception.recognize import Candidate, Verdict, assign
from pfea_cli.perception.tracking import (
    HIDDEN_FRACTION,
    hidden_under,
    kept_identities,
    moved,
    rest_on,
    same_place,
    still,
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
    kept = kept_identities(descs, readings, previous, recognizer)
    for i, s in enumerate(seen):
        if s.container is not None:
            kept[i] = (str(s.container.attributes.get("reading", s.container.name)), s.container)
    fixed = {i: name for i, (name, _) in kept.items()}
    verdicts = assign(readings, recognizer.min_p, recognizer.ratio, fixed)
    carried = moved(seen, verdicts, previous)
    if carried:
        fixed.update(carried)
        verdicts = assign(readings, recognizer.min_p, recognizer.ratio, fixed)
    cands = recognizer.by_name()
    views = [
        still(_named(s.desc, s.measurement, v, cands, previous), kept.get(i))
        for i, (s, v) in enumerate(zip(seen, verdicts))
        if s.measurement is not None
    ]
    return _unique_names(rest_on(views + hidden_under(views, previous)))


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
    p = same_place(view, previous)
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
