"""Teach pfea an object: `pfea teach NAME`, or by voice ("this is my stapler").

With the object alone in front of the camera (furniture such as a box or a mat may stay), the
tabletop-seg detector looks once, takes the one thing standing on the table, measures it and
stores its descriptor under NAME in the user catalog (taught.py). From the next look on,
recognition names it among others. A NAME the catalog knows ("stapler", "clip", "the metal clip")
is stored under the catalog's name and keeps its facts (category, tags); any other name is a new
object of category `category` (default "object").

`teach_detector(detector, phrase)` is what the daemon calls for a spoken "this is my stapler"
(language/teaching.py reads the phrase out of the transcript); it returns the sentence to say.
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np

from pfea_cli.knowledge.catalog import catalog
from pfea_cli.perception.describe import color_name
from pfea_cli.perception.measure import measure
from pfea_cli.perception.segments import Segment
from pfea_cli.perception.taught import Taught, TeachError, crop_features, stamp

AT_RADIUS_M = 0.05
"""`at`: the segment whose centre is nearest the given point, within this."""
_DETERMINERS = re.compile(r"^(?:my|our|the|a|an|this|that|your)(?:\s+|$)")


def catalog_name(phrase: str) -> tuple[str, str]:
    """(name, label) a taught phrase is stored under: the catalog's own when it knows the words
    ('my stapler' -> stapler; 'clip' -> binder_clip), else the words themselves."""
    words = re.sub(r"[^\w\s-]", "", phrase.strip().lower().replace("_", " "))
    words = re.sub(r"\s+", " ", words).strip()
    while _DETERMINERS.match(words):
        words = _DETERMINERS.sub("", words, count=1)
    if not words:
        raise TeachError("say what it is called, e.g. `pfea teach stapler`")
    for entry in catalog().values():
        known = {entry.name.replace("_", " "), entry.label.lower(), *entry.aliases}
        if words in known and not entry.fixture:
            return entry.name, entry.label
    return words.replace(" ", "_").replace("-", "_"), words


def _centre(seg: Segment) -> tuple[float, float]:
    xy = seg.pts[:, :2].mean(axis=0)
    return float(xy[0]), float(xy[1])


def pick_alone(
    segments: list[Segment], containers: list[bool], at: tuple[float, float] | None = None
) -> Segment:
    """The one thing to teach: the segment nearest `at`, else the only one that is not a
    container."""
    if at is not None:
        near = [s for s in segments if math.dist(_centre(s), at) <= AT_RADIUS_M]
        if not near:
            raise TeachError(
                f"nothing stands within {AT_RADIUS_M * 100:.0f} cm of ({at[0]:.2f}, {at[1]:.2f}) "
                "m; check --at (world metres) or leave it out with the object alone in view"
            )
        return min(near, key=lambda s: math.dist(_centre(s), at))
    things = [s for s, c in zip(segments, containers) if not c]
    if not things:
        raise TeachError("I see nothing on the table to learn; put the object alone in view")
    if len(things) > 1:
        where = ", ".join(f"({x:.2f}, {y:.2f})" for x, y in map(_centre, things))
        raise TeachError(
            f"I see {len(things)} things (at {where} m); leave only the one to teach in view, "
            "or say which with --at X,Y"
        )
    return things[0]


def teach_detector(
    detector: Any, phrase: str, category: str = "", at: tuple[float, float] | None = None
) -> Taught:
    """Look once with a tabletop-seg `detector`, measure the thing alone in view and store it
    under `phrase` in the detector's user catalog."""
    if getattr(detector, "name", "") != "tabletop-seg":
        raise TeachError(
            'teaching needs the tabletop-seg detector; set [perception] engine = "tabletop-seg"'
        )
    name, label = catalog_name(phrase)
    obs = detector.observe()
    segments: list[Segment] = list(detector.parts)
    containers = [bool(v.attributes.get("container")) for v in obs.objects]
    seg = pick_alone(segments, containers, at)
    rgb = np.asarray(obs.rgb)
    entry = catalog().get(name)
    taught = Taught(
        name=name,
        label=entry.label if entry is not None else label,
        category=entry.category if entry is not None else (category or "object"),
        color=entry.color if entry is not None else color_name(rgb[seg.vs, seg.us]),
        measurement=measure(seg, rgb),
        features=crop_features(rgb, seg),
        taught_at=stamp(),
    )
    detector.user_catalog.add(taught)
    return taught


def reply(taught: Taught) -> str:
    """What pfea says after learning an object."""
    m = taught.measurement
    size = f"{m.long_m * 100:.0f} by {m.short_m * 100:.0f} cm, {m.height_m * 100:.0f} cm tall"
    return f"Got it: this is your {taught.label} ({taught.color}, {size})."


def describe_taught(taught: Taught) -> str:
    """One line for `pfea teach --list`."""
    m = taught.measurement
    return (
        f"{taught.name}: {taught.label} ({taught.category}, {taught.color}; "
        f"{m.long_m * 100:.1f} x {m.short_m * 100:.1f} x {m.height_m * 100:.1f} cm; "
        f"{len(taught.features.orb) // 32} keypoints; taught {taught.taught_at})"
    )
