"""What the camera measures of one segment: colours, size, outline, hollowness, a printed letter.

A Measurement is what recognition (recognize.py) scores against the catalog and what `pfea teach`
stores for a user's object. Everything comes from the segment's pixels and its world points.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import cv2
import numpy as np

from pfea_cli.perception import glyph
from pfea_cli.perception.segments import Segment

TOP_BAND_M = 0.006
"""Points within this of a segment's highest point form its top face."""
RASTER_M = 0.001
"""Cell size of the top-view raster the top face's outline is traced on."""
POLY_AREA_KEEP = 0.8
"""A polygon fit must keep this fraction of the top face's area (else it cut a corner off)."""
POLY_EPS = np.linspace(0.01, 0.08, 15)
"""approxPolyDP tolerances tried, as fractions of the outline's perimeter."""
POLY_STABLE = 5
"""A corner count must hold over this many of those tolerances (a circle's never does)."""
GLYPH_MAX_M = 0.09
"""Only tops smaller than this across are read for a letter (blocks, not trays)."""

COLOURS = (
    "red",
    "orange",
    "yellow",
    "green",
    "cyan",
    "blue",
    "purple",
    "pink",
    "brown",
    "tan",
    "white",
    "gray",
    "black",
)
"""The catalog's colour words, in the order of colour_words' indices."""
_HUE_BOUNDS = np.array([7, 22, 35, 80, 100, 125, 150])
_RED, _ORANGE, _PINK, _BROWN, _TAN, _WHITE, _GRAY, _BLACK = 0, 1, 7, 8, 9, 10, 11, 12


def colour_words(rgb_pixels: np.ndarray) -> np.ndarray:
    """Index into COLOURS per pixel of N x 3 uint8 RGB (the rules of describe.color_name, per
    pixel: pale red is pink, dark orange brown, pale orange tan; grey levels by brightness)."""
    px = np.asarray(rgb_pixels, np.uint8).reshape(-1, 1, 3)
    hsv = cv2.cvtColor(px, cv2.COLOR_RGB2HSV).reshape(-1, 3).astype(np.int32)
    h, s, v = hsv[:, 0], hsv[:, 1], hsv[:, 2]
    out = np.digitize(h, _HUE_BOUNDS)  # 0 red, 1 orange, 2 yellow ... 6 purple, 7 red again
    out[out == 7] = _RED
    out[(out == _RED) & (s < 150)] = _PINK
    orange = out == _ORANGE
    out[orange & (s < 140)] = _TAN
    out[orange & (s >= 140) & (v < 150)] = _BROWN
    grey = (s <= 60) | (v <= 40)
    out[grey] = np.where(v[grey] > 160, _WHITE, np.where(v[grey] > 60, _GRAY, _BLACK))
    return out


def colour_histogram(rgb_pixels: np.ndarray) -> dict[str, float]:
    """Fraction of the pixels per colour word (words with none are left out)."""
    if len(rgb_pixels) == 0:
        return {}
    counts = np.bincount(colour_words(rgb_pixels), minlength=len(COLOURS))
    total = counts.sum()
    return {COLOURS[i]: round(float(c / total), 4) for i, c in enumerate(counts) if c}


@dataclass(frozen=True)
class Shape:
    corners: int
    """Corners of the top face's outline; 0 when it is round or not flat."""
    flat_top: bool
    centre: tuple[float, float]
    yaw: float
    extent: tuple[float, float]
    """Long and short side of the top face's minimum-area rectangle, metres."""


def _raster(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    lo = xy.min(axis=0) - 5 * RASTER_M
    cells = np.floor((xy - lo) / RASTER_M).astype(int)
    w, h = cells.max(axis=0) + 6
    img = np.zeros((h, w), np.uint8)
    img[cells[:, 1], cells[:, 0]] = 255
    # Points are ~2 mm apart at 1 m: close the gaps between them.
    img = cv2.morphologyEx(img, cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8))
    return img, lo


def outline(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Largest outer contour of the top-view raster of `xy`, in metres, and its hull."""
    img, lo = _raster(xy)
    contours, _ = cv2.findContours(img, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    c = max(contours, key=cv2.contourArea).reshape(-1, 2).astype(np.float64)
    c = (c + 0.5) * RASTER_M + lo
    return c, cv2.convexHull(c.astype(np.float32)).reshape(-1, 2).astype(np.float64)


def footprint_area(xy: np.ndarray) -> float:
    """Area of the top-view raster of `xy` (every part), square metres."""
    img, _ = _raster(xy)
    contours, _ = cv2.findContours(img, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    return sum(cv2.contourArea(c) for c in contours) * RASTER_M * RASTER_M


def count_corners(hull: np.ndarray) -> int:
    """Corners of a convex outline: the polygon count that stays stable over a range of
    approxPolyDP tolerances (0: none is stable, it is round)."""
    h = hull.astype(np.float32)
    area = cv2.contourArea(h)
    if area <= 0:
        return 0
    perimeter = cv2.arcLength(h, True)
    counts = []
    for frac in POLY_EPS:
        poly = cv2.approxPolyDP(h, float(frac * perimeter), True)
        if len(poly) >= 3 and cv2.contourArea(poly) / area >= POLY_AREA_KEEP:
            counts.append(len(poly))
    if not counts:
        return 0
    values, freq = np.unique(counts, return_counts=True)
    best = int(values[int(np.argmax(freq))])
    return best if 3 <= best <= 8 and freq.max() >= POLY_STABLE else 0


def rect_yaw(hull: np.ndarray) -> tuple[float, tuple[float, float]]:
    """Yaw of the long side of the minimum-area rectangle, and its long and short side."""
    box = cv2.boxPoints(cv2.minAreaRect(hull.astype(np.float32)))
    e1, e2 = box[1] - box[0], box[2] - box[1]
    major, minor = (e1, e2) if np.linalg.norm(e1) >= np.linalg.norm(e2) else (e2, e1)
    return math.atan2(float(major[1]), float(major[0])), (
        float(np.linalg.norm(major)),
        float(np.linalg.norm(minor)),
    )


def top_shape(xy_top: np.ndarray, xy_all: np.ndarray) -> Shape:
    _, hull = outline(xy_top)
    _, hull_all = outline(xy_all)
    top_area = cv2.contourArea(hull.astype(np.float32))
    all_area = max(cv2.contourArea(hull_all.astype(np.float32)), 1e-9)
    flat = top_area / all_area > 0.6
    yaw, extent = rect_yaw(hull)
    m = cv2.moments(hull.astype(np.float32))
    centre = (m["m10"] / m["m00"], m["m01"] / m["m00"]) if m["m00"] > 0 else tuple(xy_top.mean(0))
    return Shape(
        count_corners(hull) if flat else 0, flat, (float(centre[0]), float(centre[1])), yaw, extent
    )


@dataclass(frozen=True)
class Measurement:
    """One segment as measured; sizes in metres."""

    pixels: int
    long_m: float
    """Longer side of the footprint's minimum-area rectangle."""
    short_m: float
    height_m: float
    """Top above what it stands on."""
    corners: int
    """Corners of the top face (0: round, or no flat top)."""
    flat_top: bool
    fill: float
    """Footprint outline area / its minimum-area rectangle's area."""
    hollow: bool
    """Its floor lies well below its rim (a bowl, a box)."""
    colours: dict[str, float]
    """Fraction of its pixels per colour word."""
    letter: dict[str, float] | None = None
    """Probability per capital letter of a mark printed on its top; None: no mark."""
    low_m: float = 0.0
    """Its lowest visible point above what it stands on: well above 0, it may rest on something
    hidden (a pile in a box) or its bottom is hidden (behind a rim)."""

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    @staticmethod
    def from_json(data: dict[str, Any]) -> Measurement:
        return Measurement(**data)


def measure(seg: Segment, rgb: np.ndarray, shape: Shape | None = None) -> Measurement:
    """Measure one segment (`shape`: its top_shape when the caller has it already)."""
    top_h = float(np.percentile(seg.heights, 99))
    top_sel = seg.heights > top_h - TOP_BAND_M
    xy = seg.pts[:, :2]
    # Every part counts (a screwdriver's shaft may join its handle by a pixel or two).
    hull = cv2.convexHull(xy.astype(np.float32)).reshape(-1, 2).astype(np.float64)
    _, (long_m, short_m) = rect_yaw(hull)
    fill = float(footprint_area(xy) / max(long_m * short_m, 1e-9))
    shape = shape or top_shape(xy[top_sel], xy)
    letter = None
    if shape.flat_top and long_m < GLYPH_MAX_M:
        gray = cv2.cvtColor(np.ascontiguousarray(rgb, dtype=np.uint8), cv2.COLOR_RGB2GRAY)
        uv = np.stack([seg.us[top_sel], seg.vs[top_sel]], axis=1)
        face = glyph.rectify(gray, uv, xy[top_sel])
        letter = glyph.read_letter(face) if face is not None else None
    return Measurement(
        pixels=seg.size,
        long_m=round(long_m, 4),
        short_m=round(short_m, 4),
        height_m=round(top_h - seg.floor_m, 4),
        corners=shape.corners,
        flat_top=shape.flat_top,
        fill=round(min(fill, 1.0), 3),
        hollow=bool(float(np.median(seg.heights)) < 0.5 * top_h),
        colours=colour_histogram(rgb[seg.vs, seg.us]),
        letter=letter,
        low_m=round(max(float(np.percentile(seg.heights, 2)) - seg.floor_m, 0.0), 4),
    )
