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
from pfea_cli.perception.measure import (
    TOP_BAND_M,
    Shape,
    count_corners,
    outline,
    rect_yaw,
    top_shape,
)
from pfea_cli.perception.segments import Plane, Segment

CONTAINER_MIN_M = 0.09
"""A footprint this long or longer may be a container (bowl, plate, box)."""
CONTAINER_SHORT_M = 0.07
"""...and its short side at least this (a wrench lying flat is no plate)."""
PLATE_MAX_M = 0.025
"""A large segment no taller than this is a plate."""
WALL_M = 0.008
"""Containers' walls: the usable footprint is the outline shrunk by this."""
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
class Pose:
    """Where a segment is, read either as a container (its outline's rectangle) or as an
    object (its top face)."""

    position: tuple[float, float, float]
    yaw: float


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
    shape: Shape | None = None
    """The top face's shape (for measure.measure)."""
    as_container: Pose | None = None
    """Its pose read as a container (recognition may call it one)."""
    as_object: Pose | None = None
    footprint: list[tuple[float, float]] = field(default_factory=list)
    """The usable inside of its outline, were it a container."""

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
    _, hull_all = outline(xy_all)
    yaw_all, (long_m, short_m) = rect_yaw(hull_all)
    lo_xy, hi_xy = xy_all.min(axis=0), xy_all.max(axis=0)
    top = float(np.percentile(seg.pts[:, 2], 99))
    shape = top_shape(xy_all[top_sel], xy_all)
    as_container, as_object = _poses(seg, plane, hull_all, yaw_all, shape, top, top_sel)
    rect_c = as_container.position[:2]
    attrs: dict[str, Any] = {"pixels": seg.size, "height_m": round(top_h - seg.floor_m, 3)}
    hollow = float(np.median(seg.heights)) < 0.5 * top_h
    wide = long_m >= CONTAINER_MIN_M and short_m >= CONTAINER_SHORT_M
    if wide and (top_h <= PLATE_MAX_M or hollow):
        color = color_name(colour_px)
        corners = count_corners(hull_all)
        category = "plate" if top_h <= PLATE_MAX_M else "box" if corners == 4 else "bowl"
        attrs.update(container=True, shape={"plate": "plate", "box": "tray"}.get(category, "bowl"))
        pose = as_container
        label, name_base = f"{color} {category}", f"{color}_{category}"
    else:
        # The top face says what a thing is: on a stack it is the upper block's colour.
        top_px = colour_px[top_sel]
        color = color_name(top_px if len(top_px) >= 20 else colour_px)
        pose = as_object
        attrs["container"] = False
        if shape.corners and long_m < CONTAINER_MIN_M:
            category = "block"
            label, name_base = _block_names(color, shape.corners, attrs)
        else:
            category = "object"
            attrs.update(shape="round" if not shape.flat_top else "irregular", corners=0)
            label, name_base = f"{color} object", f"{color}_object"
    footprint = _shrink(hull_all, rect_c, WALL_M)
    if attrs["container"]:
        attrs["footprint"] = footprint
    else:  # its outline, for laying it in a box (skills/packing.py)
        attrs["outline"] = [(float(x), float(y)) for x, y in hull_all]
    attrs["name_base"] = name_base
    attrs["seen_color"] = color
    attrs["size_m"] = round(long_m, 3)
    attrs["extent_m"] = (round(long_m, 3), round(short_m, 3))
    bottom = plane.z_at(pose.position[0], pose.position[1]) + seg.floor_m
    return Description(
        color=color,
        category=category,
        label=label,
        name_base=name_base,
        position=(pose.position[0], pose.position[1], (bottom + top) / 2),
        aabb_min=(float(lo_xy[0]), float(lo_xy[1]), bottom),
        aabb_max=(float(hi_xy[0]), float(hi_xy[1]), top),
        yaw=pose.yaw,
        attributes=attrs,
        shape=shape,
        as_container=as_container,
        as_object=as_object,
        footprint=footprint,
    )


def _poses(
    seg: Segment,
    plane: Plane,
    hull: np.ndarray,
    yaw_all: float,
    shape: Shape,
    top: float,
    top_sel: np.ndarray,
) -> tuple[Pose, Pose]:
    """Where it is read as a container (its outline's rectangle) and as an object (its top)."""
    xy = seg.pts[:, :2]
    z = (plane.z_at(*xy.mean(axis=0)) + seg.floor_m + top) / 2
    rect = cv2.minAreaRect(hull.astype(np.float32))
    as_container = Pose((float(rect[0][0]), float(rect[0][1]), z), yaw_all)
    obj_yaw = shape.yaw if shape.corners else _pca_yaw(xy[top_sel])
    return as_container, Pose((*shape.centre, z), obj_yaw)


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
