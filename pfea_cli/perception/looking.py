"""Looking at tabletop-seg's segments: each described (describe.py), measured (measure.py) and
read by a Recognizer (recognize.py over the catalog and the taught objects).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from pfea_cli.messages import ObjectView
from pfea_cli.perception.describe import Description, describe_segment
from pfea_cli.perception.measure import Measurement, measure
from pfea_cli.perception.recognize import Candidate, Reading, read
from pfea_cli.perception.segments import Plane, Segment
from pfea_cli.perception.taught import crop_features

READINGS_KEPT = 3
"""Readings an ObjectView carries (attributes["readings"])."""
PLATE_HEIGHT_M = 0.02
"""A segment this low may be (a piece of) a plate."""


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
        if len(idx) < 2 or any(sure(seen[i].reading, recognizer) for i in idx):
            continue  # a part is something known (the upper block of a stack): keep them apart
        whole = _look_at(join([seen[i].seg for i in idx]), plane, rgb, recognizer)
        if sure(whole.reading, recognizer):
            drop |= set(idx)
            joined.append(whole)
    return [s for i, s in enumerate(seen) if i not in drop] + joined


def a_thing(s: Seen, recognizer: Recognizer) -> bool:
    """Confidently something, and no container: neither hollow nor as low as a plate."""
    if s.measurement is None or not sure(s.reading, recognizer):
        return False
    return not s.measurement.hollow and s.measurement.height_m > PLATE_HEIGHT_M


def _look_at(seg: Segment, plane: Plane, rgb: np.ndarray, recognizer: Recognizer | None) -> Seen:
    d = describe_segment(seg, rgb, plane)
    if recognizer is None:
        return Seen(seg, d)
    m = measure(seg, rgb, d.shape)
    taught = any(c.features is not None for c in recognizer.candidates)
    feats = crop_features(rgb, seg) if taught else None
    return Seen(seg, d, m, read(m, recognizer.candidates, feats))


def join(parts: list[Segment]) -> Segment:
    """One segment of several (resting where the lowest of them does)."""
    return Segment(
        np.concatenate([p.vs for p in parts]),
        np.concatenate([p.us for p in parts]),
        np.concatenate([p.pts for p in parts]),
        np.concatenate([p.heights for p in parts]),
        floor_m=min(p.floor_m for p in parts),
    )


def sure(reading: Reading | None, recognizer: Recognizer) -> bool:
    """The best reading is probable enough and clearly ahead of the next."""
    ranked = reading.ranked if reading is not None else []
    return (
        bool(ranked)
        and ranked[0][1] >= recognizer.min_p
        and (len(ranked) < 2 or ranked[1][1] < recognizer.ratio * ranked[0][1])
    )
