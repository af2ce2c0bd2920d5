"""Words for one segment: colour name (HSV), size, corners of its top face, container or not.

These are the attributes the paper's planner reasons with ("the block with the most corners",
"the yellow one", "the red bowl"); tabletop-seg turns them into an ObjectView label and name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np

from pfea_cli.messages import ObjectView
from pfea_cli.perception.segments import Plane, Segment

TOP_BAND_M = 0.006
"""Points within this of a segment's highest point form its top face."""
RASTER_M = 0.001
"""Cell size of the top-view raster the top face's outline is traced on."""
CONTAINER_MIN_M = 0.09
"""A footprint this long or longer may be a container (bowl, plate, box)."""
PLATE_MAX_M = 0.025
"""A large segment no taller than this is a plate."""
WALL_M = 0.008
"""Containers' walls: the usable footprint is the outline shrunk by this."""
POLY_AREA_KEEP = 0.8
"""A polygon fit must keep this fraction of the top face's area (else it cut a corner off)."""
POLY_EPS = np.linspace(0.01, 0.08, 15)
"""approxPolyDP tolerances tried, as fractions of the outline's perimeter."""
POLY_STABLE = 5
"""A corner count must hold over this many of those tolerances (a circle's never does)."""
SHAPE_WORDS = {3: "triangle", 4: "square", 5: "pentagon", 6: "hexagon", 7: "heptagon", 8: "octagon"}

# Hue (OpenCV 0..180) bands of the catalog's colours as the renderer and a camera see them.
_HUES = (
    (7, "red"),
    (22, "orange"),
    (35, "yellow"),
    (80, "green"),
    (100, "cyan"),
    (125, "blue"),
    (150, "purple"),
    (181, "red"),
)


def hue_classes(rgb: np.ndarray) -> np.ndarray:
    """H x W uint8 colour family per pixel: 0 achromatic, 1 red/pink, 2 orange/brown/tan,
    3 yellow, 4 green, 5 cyan, 6 blue, 7 purple (shading changes none of them)."""
    hsv = cv2.cvtColor(np.ascontiguousarray(rgb, dtype=np.uint8), cv2.COLOR_RGB2HSV)
    h, s, v = hsv[..., 0], hsv[..., 1], hsv[..., 2]
    out = np.digitize(h, [7, 22, 35, 80, 100, 125, 150]).astype(np.uint8) + 1
    out[out == 8] = 1  # hue wraps: >= 150 is red/pink again
    out[(s <= 60) | (v <= 40)] = 0
    return out


def color_name(rgb_pixels: np.ndarray) -> str:
    """One of the catalog's colour words for N x 3 uint8 RGB pixels of one object."""
    if len(rgb_pixels) == 0:
        return "gray"
    hsv = cv2.cvtColor(np.asarray(rgb_pixels, np.uint8).reshape(-1, 1, 3), cv2.COLOR_RGB2HSV)
    hsv = hsv.reshape(-1, 3).astype(np.int32)
    h, s, v = hsv[:, 0], hsv[:, 1], hsv[:, 2]
    chroma = (s > 60) & (v > 40)
    if chroma.mean() < 0.35:
        bright = float(np.percentile(v, 90))
        return "white" if bright > 160 else "gray" if bright > 60 else "black"
    hue = int(np.argmax(np.bincount(h[chroma], minlength=180)))
    sat = float(np.median(s[chroma]))
    val = float(np.median(v[chroma]))
    if hue >= 150 or hue < 7:
        return "pink" if sat < 150 else "red"
    if hue < 22:
        # Brown and tan are dark and pale oranges.
        return "tan" if sat < 140 else "brown" if val < 150 else "orange"
    return next(name for bound, name in _HUES if hue < bound)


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


def _outline(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Largest outer contour of the top-view raster of `xy`, in metres, and its hull."""
    img, lo = _raster(xy)
    contours, _ = cv2.findContours(img, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    c = max(contours, key=cv2.contourArea).reshape(-1, 2).astype(np.float64)
    c = (c + 0.5) * RASTER_M + lo
    return c, cv2.convexHull(c.astype(np.float32)).reshape(-1, 2).astype(np.float64)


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


def _rect_yaw(hull: np.ndarray) -> tuple[float, tuple[float, float]]:
    box = cv2.boxPoints(cv2.minAreaRect(hull.astype(np.float32)))
    e1, e2 = box[1] - box[0], box[2] - box[1]
    major, minor = (e1, e2) if np.linalg.norm(e1) >= np.linalg.norm(e2) else (e2, e1)
    return math.atan2(float(major[1]), float(major[0])), (
        float(np.linalg.norm(major)),
        float(np.linalg.norm(minor)),
    )


def top_shape(xy_top: np.ndarray, xy_all: np.ndarray) -> Shape:
    _, hull = _outline(xy_top)
    _, hull_all = _outline(xy_all)
    top_area = cv2.contourArea(hull.astype(np.float32))
    all_area = max(cv2.contourArea(hull_all.astype(np.float32)), 1e-9)
    flat = top_area / all_area > 0.6
    yaw, extent = _rect_yaw(hull)
    m = cv2.moments(hull.astype(np.float32))
    centre = (m["m10"] / m["m00"], m["m01"] / m["m00"]) if m["m00"] > 0 else tuple(xy_top.mean(0))
    return Shape(
        count_corners(hull) if flat else 0, flat, (float(centre[0]), float(centre[1])), yaw, extent
    )


@dataclass
class Description:
    color: str
    category: str
    label: str
    name_base: str
    position: tuple[float, float, float]
    aabb_min: tuple[float, float, float]
    aabb_max: tuple[float, float, float]
    yaw: float
    attributes: dict[str, Any] = field(default_factory=dict)

    def view(self, name: str) -> ObjectView:
        return ObjectView(
            name=name,
            label=self.label,
            category=self.category,
            color=self.color,
            position=self.position,
            aabb_min=self.aabb_min,
            aabb_max=self.aabb_max,
            yaw=self.yaw,
            attributes=dict(self.attributes),
        )


def describe_segment(seg: Segment, rgb: np.ndarray, plane: Plane) -> Description:
    top_h = float(np.percentile(seg.heights, 99))
    top_sel = seg.heights > top_h - TOP_BAND_M
    colour_px = rgb[seg.vs, seg.us]
    xy_all = seg.pts[:, :2]
    _, hull_all = _outline(xy_all)
    yaw_all, (long_m, short_m) = _rect_yaw(hull_all)
    lo_xy, hi_xy = xy_all.min(axis=0), xy_all.max(axis=0)
    attrs: dict[str, Any] = {"pixels": seg.size, "height_m": round(top_h - seg.floor_m, 3)}
    hollow = float(np.median(seg.heights)) < 0.5 * top_h
    if long_m >= CONTAINER_MIN_M and (top_h <= PLATE_MAX_M or hollow):
        color = color_name(colour_px)
        corners = count_corners(hull_all)
        category = "plate" if top_h <= PLATE_MAX_M else "box" if corners == 4 else "bowl"
        rect = cv2.minAreaRect(hull_all.astype(np.float32))
        cx, cy = float(rect[0][0]), float(rect[0][1])
        attrs.update(
            container=True,
            shape={"plate": "plate", "box": "tray"}.get(category, "bowl"),
            footprint=_shrink(hull_all, (cx, cy), WALL_M),
        )
        yaw = yaw_all
        label, name_base = f"{color} {category}", f"{color}_{category}"
    else:
        shape = top_shape(xy_all[top_sel], xy_all)
        # The top face says what a thing is: on a stack it is the upper block's colour.
        top_px = colour_px[top_sel]
        color = color_name(top_px if len(top_px) >= 20 else colour_px)
        cx, cy = shape.centre
        yaw = shape.yaw if shape.corners else _pca_yaw(xy_all[top_sel])
        attrs["container"] = False
        if shape.corners and long_m < CONTAINER_MIN_M:
            category = "block"
            label, name_base = _block_names(color, shape.corners, attrs)
        else:
            category = "object"
            attrs.update(shape="round" if not shape.flat_top else "irregular", corners=0)
            label, name_base = f"{color} object", f"{color}_object"
    attrs["name_base"] = name_base
    attrs["size_m"] = round(long_m, 3)
    attrs["extent_m"] = (round(long_m, 3), round(short_m, 3))
    bottom = plane.z_at(cx, cy) + seg.floor_m
    top = float(np.percentile(seg.pts[:, 2], 99))
    return Description(
        color=color,
        category=category,
        label=label,
        name_base=name_base,
        position=(cx, cy, (bottom + top) / 2),
        aabb_min=(float(lo_xy[0]), float(lo_xy[1]), bottom),
        aabb_max=(float(hi_xy[0]), float(hi_xy[1]), top),
        yaw=yaw,
        attributes=attrs,
    )


def _block_names(color: str, corners: int, attrs: dict[str, Any]) -> tuple[str, str]:
    """A block's label and name; its attributes get its corners and aliases."""
    word = SHAPE_WORDS[corners]
    attrs.update(sides=corners, corners=corners, shape="prism")
    attrs["aliases"] = [f"{color} block", f"{word} block", f"{color} {word} block", word]
    # Name and label carry the two phrases people use ('red block', 'square block'), so either
    # grounds exactly: grounding matches both.
    if corners == 4:
        return f"{color} block", "square_block"
    return f"{word} block", f"{color}_block"


def _pca_yaw(xy: np.ndarray) -> float:
    if len(xy) < 5:
        return 0.0
    w, v = np.linalg.eigh(np.cov((xy - xy.mean(axis=0)).T))
    major = v[:, int(np.argmax(w))]
    return math.atan2(float(major[1]), float(major[0]))


def _shrink(hull: np.ndarray, centre: tuple[float, float], by: float) -> list[tuple[float, float]]:
    c = np.asarray(centre)
    d = hull - c
    r = np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-9)
    pts = c + d * np.maximum(r - by, 0) / r
    return [(float(x), float(y)) for x, y in pts]
