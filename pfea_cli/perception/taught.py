"""Objects a user taught (`pfea teach`, "this is my stapler"): descriptors in a user catalog file.

A descriptor is what the camera measured of the object alone on the table (measure.py: size,
outline, colours, a printed letter) plus OpenCV features of its image crop: a hue-saturation
histogram and ORB keypoint descriptors. The file is JSON ([perception] user_catalog; empty:
$XDG_DATA_HOME/pfea/taught.json). Recognition (recognize.py) scores segments against these as
it does against the catalog; a taught name the catalog knows ("stapler", "clip") keeps the
catalog's facts (category, tags, what it supports) and replaces only how it looks.
"""

from __future__ import annotations

import base64
import json
import logging
import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from pfea_cli.knowledge.appearance import ROUND, Appearance
from pfea_cli.knowledge.catalog import Entry, catalog
from pfea_cli.perception.measure import Measurement
from pfea_cli.perception.segments import Segment

log = logging.getLogger(__name__)

VERSION = 1
HIST_BINS = (18, 4)
"""Hue x saturation bins of a crop's colour histogram."""
ORB_FEATURES = 200
CROP_SCALE = 3
"""Crops are enlarged this much before ORB (a desk object is ~30 pixels across at 1 m)."""
TAUGHT_TOLERANCE = 0.08
"""Relative size spread of a taught object (the same object, measured again)."""


class TeachError(ValueError):
    """Teaching failed: one line naming the fix."""


@dataclass(frozen=True)
class Features:
    """OpenCV features of an object's image crop."""

    hist: list[float]
    """Normalised hue-saturation histogram of its pixels (HIST_BINS, row-major)."""
    orb: bytes = b""
    """ORB descriptors, N x 32 bytes."""

    def descriptors(self) -> np.ndarray | None:
        if not self.orb:
            return None
        return np.frombuffer(self.orb, np.uint8).reshape(-1, 32)


def crop_features(rgb: np.ndarray, seg: Segment) -> Features:
    """Colour histogram of the segment's pixels and ORB descriptors of its enlarged crop."""
    px = np.ascontiguousarray(rgb[seg.vs, seg.us], np.uint8).reshape(-1, 1, 3)
    hsv = cv2.cvtColor(px, cv2.COLOR_RGB2HSV)
    counts = cv2.calcHist([hsv], [0, 1], None, list(HIST_BINS), [0, 180, 0, 256]).ravel()
    hist = counts / max(float(counts.sum()), 1.0)
    v0, v1, u0, u1 = seg.vs.min(), seg.vs.max() + 1, seg.us.min(), seg.us.max() + 1
    mask = np.zeros((v1 - v0, u1 - u0), np.uint8)
    mask[seg.vs - v0, seg.us - u0] = 255
    gray = cv2.cvtColor(np.ascontiguousarray(rgb[v0:v1, u0:u1], np.uint8), cv2.COLOR_RGB2GRAY)
    big = cv2.resize(gray, None, fx=CROP_SCALE, fy=CROP_SCALE, interpolation=cv2.INTER_CUBIC)
    big_mask = cv2.resize(mask, None, fx=CROP_SCALE, fy=CROP_SCALE, interpolation=cv2.INTER_NEAREST)
    orb = cv2.ORB_create(  # type: ignore[attr-defined]  # opencv's stubs miss the factory
        nfeatures=ORB_FEATURES, edgeThreshold=15, patchSize=15
    )
    _, desc = orb.detectAndCompute(big, big_mask)
    return Features([round(float(h), 5) for h in hist], b"" if desc is None else desc.tobytes())


def hist_distance(a: Features, b: Features) -> float:
    """Bhattacharyya distance of two colour histograms (0 the same, 1 nothing shared)."""
    ha, hb = np.asarray(a.hist, np.float32), np.asarray(b.hist, np.float32)
    return float(cv2.compareHist(ha, hb, cv2.HISTCMP_BHATTACHARYYA))


def keypoint_match(a: Features, b: Features) -> float | None:
    """Share of `a`'s ORB descriptors with a distinct good match in `b` (None: too few)."""
    da, db = a.descriptors(), b.descriptors()
    if da is None or db is None or len(da) < 5 or len(db) < 5:
        return None
    pairs = cv2.BFMatcher(cv2.NORM_HAMMING).knnMatch(da, db, k=2)
    good = [m for m, *n in pairs if n and m.distance < 0.8 * n[0].distance and m.distance < 64]
    return len(good) / len(da)


@dataclass(frozen=True)
class Taught:
    """One taught object."""

    name: str
    label: str
    category: str
    color: str
    measurement: Measurement
    features: Features
    taught_at: str = ""

    def look(self) -> Appearance:
        m = self.measurement
        return Appearance(
            long_m=m.long_m,
            short_m=m.short_m,
            height_m=m.height_m,
            corners=m.corners if m.flat_top and m.corners else ROUND,
            fill=m.fill,
            flat_top=m.flat_top,
            hollow=m.hollow,
            tolerance=TAUGHT_TOLERANCE,
            glyph=m.letter is not None,
        )

    def entry(self) -> Entry | None:
        return catalog().get(self.name)

    def to_json(self) -> dict[str, Any]:
        return {
            "label": self.label,
            "category": self.category,
            "color": self.color,
            "measurement": self.measurement.to_json(),
            "hist": self.features.hist,
            "orb": base64.b64encode(self.features.orb).decode("ascii"),
            "taught_at": self.taught_at,
        }

    @staticmethod
    def from_json(name: str, d: dict[str, Any]) -> Taught:
        return Taught(
            name=name,
            label=str(d["label"]),
            category=str(d["category"]),
            color=str(d["color"]),
            measurement=Measurement.from_json(d["measurement"]),
            features=Features(list(d["hist"]), base64.b64decode(d.get("orb", ""))),
            taught_at=str(d.get("taught_at", "")),
        )


def default_path() -> Path:
    base = os.environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
    return Path(base) / "pfea" / "taught.json"


@dataclass
class UserCatalog:
    """The taught objects in one JSON file; re-read when the file changes."""

    path: Path
    _cache: tuple[float, dict[str, Taught]] | None = field(default=None, repr=False)

    @staticmethod
    def at(setting: str) -> UserCatalog:
        return UserCatalog(Path(setting).expanduser() if setting else default_path())

    def load(self) -> dict[str, Taught]:
        try:
            mtime = self.path.stat().st_mtime
        except FileNotFoundError:
            return {}
        if self._cache is not None and self._cache[0] == mtime:
            return self._cache[1]
        try:
            data = json.loads(self.path.read_text(encoding="utf-8"))
            objects = {n: Taught.from_json(n, d) for n, d in data.get("objects", {}).items()}
        except (ValueError, KeyError, TypeError) as exc:
            raise TeachError(
                f"{self.path} is not a pfea user catalog ({exc}); move it away or fix "
                "[perception] user_catalog"
            ) from None
        self._cache = (mtime, objects)
        return objects

    def _write(self, objects: dict[str, Taught]) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        data = {"version": VERSION, "objects": {n: t.to_json() for n, t in objects.items()}}
        fd, tmp = tempfile.mkstemp(dir=self.path.parent, prefix=".taught.", suffix=".json")
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            json.dump(data, f, indent=1)
        os.replace(tmp, self.path)  # a reader never sees half a file
        self._cache = None

    def add(self, taught: Taught) -> None:
        objects = dict(self.load())
        objects[taught.name] = taught
        self._write(objects)

    def forget(self, name: str) -> bool:
        objects = dict(self.load())
        if objects.pop(name, None) is None:
            return False
        self._write(objects)
        return True


def stamp() -> str:
    return time.strftime("%Y-%m-%d %H:%M:%S")
