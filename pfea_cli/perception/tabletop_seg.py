"""`tabletop-seg`: class-agnostic objects from RGB-D alone (the offline default for a real camera).

Depth -> world points through the calibrated camera; the table is the dominant plane (RANSAC);
whatever stands above it is split into segments (image connectivity, cut at depth jumps), and
each segment is described the way people name tabletop things: colour (describe.py), size,
corners of its top face, container or not. No identity oracle: names are generated.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from pfea_cli.config import PerceptionSettings
from pfea_cli.messages import ObjectView, Observation
from pfea_cli.perception.camera import CameraModel
from pfea_cli.perception.describe import describe_segment, hue_classes
from pfea_cli.perception.segments import Plane, Segment

log = logging.getLogger(__name__)

FLOATING_M = 0.06
"""A segment whose lowest points are this high above the table is held by the arm, not on it."""
_CROSS = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
TRACK_M = 0.01
"""A view of the same colour centred within this of one of the last observation's boxes (xy),
with its top as high (within this), is the same object."""
HIDDEN_FRACTION = 0.7
"""A block that stayed put but shows less than this fraction of its pixels is partly hidden:
it keeps the shape it was seen with."""
SPLIT_FRACTION = 0.05
MIN_PART_M = 0.015
"""A segment (or colour region) smaller than this across is a sliver, not an object."""
"""A colour covering at least this fraction of a segment may be an object of its own."""
GROW_PX = 6
"""Pixels an object found inside a container grows over the container's non-floor pixels."""
CONTENT_STEP_M = 0.012
"""Inside a container, what rises this far above its floor is an object in it (or a wall)."""


class PlaneError(RuntimeError):
    pass


def fit_plane(pts: np.ndarray, tolerance_m: float, iterations: int = 150, seed: int = 0) -> Plane:
    """The dominant plane of `pts` (N x 3): RANSAC on a sample, then least squares on inliers."""
    if len(pts) < 50:
        raise PlaneError("too few depth readings to find the table; check the camera's depth")
    rng = np.random.default_rng(seed)
    sample = pts[rng.choice(len(pts), size=min(len(pts), 4000), replace=False)]
    best, best_count = None, -1
    tri = sample[rng.integers(0, len(sample), size=(iterations, 3))]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    norms = np.linalg.norm(normals, axis=1)
    for k in np.nonzero(norms > 1e-9)[0]:
        n = normals[k] / norms[k]
        count = int((np.abs((sample - tri[k, 0]) @ n) < tolerance_m).sum())
        if count > best_count:
            best, best_count = (n, -float(tri[k, 0] @ n)), count
    if best is None:
        raise PlaneError("no table plane found in the depth image")
    n, d = best
    inliers = sample[np.abs(sample @ n + d) < tolerance_m]
    centre = inliers.mean(axis=0)
    _, _, vt = np.linalg.svd(inliers - centre, full_matrices=False)
    n = vt[2]
    if n[2] < 0:  # world z is up (robot base frame): the normal must point up
        n = -n
    return Plane(n, -float(centre @ n))


def _fill_holes(depth: np.ndarray, camera: CameraModel) -> np.ndarray:
    """Fill small dropouts (0 / NaN: no reading, common on real sensors) from a 5x5 median."""
    bad = ~np.isfinite(depth) | (depth <= camera.near_m)
    if not bad.any():
        return depth
    d = np.where(bad, 0.0, depth).astype(np.float32)
    med = cv2.medianBlur(d, 5)
    return np.where(bad & (med > camera.near_m), med, d)


def _far_side_of_jumps(depth: np.ndarray, jump_m: float) -> np.ndarray:
    """Pixels on the far side of a depth discontinuity with a 4-neighbour (NaN: no reading).

    Removing only the far side cuts touching surfaces apart while the nearer object keeps its
    silhouette intact.
    """
    far = np.zeros(depth.shape, dtype=bool)
    for axis in (0, 1):
        d = np.diff(depth, axis=axis)
        with np.errstate(invalid="ignore"):
            jump = np.abs(d) > jump_m
        # d > 0: the second pixel is farther; d < 0: the first is.
        if axis == 0:
            far[1:, :] |= jump & (d > 0)
            far[:-1, :] |= jump & (d < 0)
        else:
            far[:, 1:] |= jump & (d > 0)
            far[:, :-1] |= jump & (d < 0)
    return far


@dataclass
class Segmentation:
    plane: Plane
    segments: list[Segment]
    above: np.ndarray
    """H x W bool: valid pixels standing above the table (and below the arm)."""
    labels: np.ndarray
    """H x W int32: 1 + index into segments, 0 elsewhere."""


def segment_frame(
    rgb: np.ndarray, depth: np.ndarray, camera: CameraModel, s: PerceptionSettings
) -> Segmentation:
    h, w = depth.shape
    depth = _fill_holes(np.asarray(depth, dtype=np.float32), camera).astype(np.float64)
    valid = np.isfinite(depth) & (depth > camera.near_m) & (depth < camera.far_m * 0.999)
    world = _rays(camera) * np.where(valid, depth, 0.0)[..., None] + camera.cam_to_world[:3, 3]
    vv, uu = np.nonzero(valid)
    plane = fit_plane(world[vv, uu], s.plane_tolerance_m)
    height = np.where(valid, world @ plane.normal + plane.offset, np.nan)
    with np.errstate(invalid="ignore"):
        above = valid & (height > s.min_height_m) & (height < s.max_height_m)
    cut = above & ~_far_side_of_jumps(np.where(valid, depth, np.nan), s.depth_jump_m)
    cut = cv2.morphologyEx(cut.astype(np.uint8), cv2.MORPH_OPEN, _CROSS) & above.astype(np.uint8)
    n, comp = cv2.connectedComponents(cut, connectivity=4)
    hues = hue_classes(rgb)
    segments: list[Segment] = []
    flat = comp.ravel()
    order = np.argsort(flat, kind="stable")
    bounds = np.searchsorted(flat[order], np.arange(n + 1))
    for k in range(1, n):
        idx = order[bounds[k] : bounds[k + 1]]
        if len(idx) < s.min_pixels:
            continue
        vs, us = np.divmod(idx, w)
        seg = Segment(vs, us, world[vs, us], height[vs, us])
        if _is_robot(seg, s):
            continue
        for part in _split_contents(seg, s):
            segments.extend(
                p
                for p in _split_colours(part, hues, s)
                if np.ptp(p.pts[:, :2], axis=0).max() >= MIN_PART_M
            )
    labels = np.zeros((h, w), dtype=np.int32)
    for i, seg in enumerate(segments):
        labels[seg.vs, seg.us] = i + 1
    return Segmentation(plane, segments, above, labels)


def _rays(camera: CameraModel) -> np.ndarray:
    """H x W x 3: the world-frame displacement per metre of depth of every pixel (cached)."""
    key = (camera.intrinsics, camera.cam_to_world.tobytes())
    if key not in _RAY_CACHE:
        i = camera.intrinsics
        u, v = np.meshgrid(np.arange(i.width, dtype=float), np.arange(i.height, dtype=float))
        cam = np.stack([(u - i.cx) / i.fx, (v - i.cy) / i.fy, np.ones_like(u)], axis=-1)
        _RAY_CACHE.clear()
        _RAY_CACHE[key] = cam @ camera.cam_to_world[:3, :3].T
    return _RAY_CACHE[key]


_RAY_CACHE: dict[object, np.ndarray] = {}


def _is_robot(seg: Segment, s: PerceptionSettings) -> bool:
    if np.percentile(seg.heights, 5) > FLOATING_M:
        log.debug("dropped a floating segment (%d px): held by the arm", seg.size)
        return True
    r = np.hypot(seg.pts[:, 0], seg.pts[:, 1])
    if (r < s.robot_radius_m).mean() > 0.02:
        log.debug("dropped a segment (%d px) at the robot base", seg.size)
        return True
    return False


def _split_contents(seg: Segment, s: PerceptionSettings) -> list[Segment]:
    """A hollow container and what lies in it are one image region: split them by height.

    Inside, anything rising clearly above the floor that does not reach the container's outline
    (walls do) is an object in it.
    """
    extent = np.ptp(seg.pts[:, :2], axis=0).max()
    if extent < 0.09 or seg.size < 400:
        return [seg]
    floor = float(np.percentile(seg.heights, 15))
    top = float(np.percentile(seg.heights, 99))
    hollow = float(np.median(seg.heights)) < 0.5 * top
    if not hollow or top - floor < 1.5 * CONTENT_STEP_M:
        return [seg]
    v0, u0 = seg.vs.min(), seg.us.min()
    shape = (seg.vs.max() - v0 + 3, seg.us.max() - u0 + 3)
    mask = np.zeros(shape, np.uint8)
    mask[seg.vs - v0 + 1, seg.us - u0 + 1] = 1
    raised = np.zeros(shape, np.uint8)
    hi = seg.heights > floor + CONTENT_STEP_M
    raised[seg.vs[hi] - v0 + 1, seg.us[hi] - u0 + 1] = 1
    n, comp = cv2.connectedComponents(raised, connectivity=4)
    # The outer outline only: the seams cut around an object inside are holes, not outline.
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    outline = cv2.drawContours(np.zeros_like(mask), contours, -1, 1, thickness=2)
    # Below the cut an object's sides go on down to the floor: grow each blob a few pixels
    # over what is not floor.
    above_floor = np.zeros(shape, np.uint8)
    lifted = seg.heights > floor + s.min_height_m
    above_floor[seg.vs[lifted] - v0 + 1, seg.us[lifted] - u0 + 1] = 1
    out: list[Segment] = []
    keep = np.ones(seg.size, dtype=bool)
    for k in range(1, n):
        blob = (comp == k).astype(np.uint8)
        if (blob & outline).any():
            continue  # a wall: it reaches the container's outline
        for _ in range(GROW_PX):
            blob = cv2.dilate(blob, _CROSS) & above_floor & (raised == 0) | blob
        sel = (blob[seg.vs - v0 + 1, seg.us - u0 + 1] > 0) & keep
        if sel.sum() < s.min_pixels:
            continue
        keep &= ~sel
        out.append(Segment(seg.vs[sel], seg.us[sel], seg.pts[sel], seg.heights[sel], floor_m=floor))
    if not out:
        return [seg]
    container = Segment(seg.vs[keep], seg.us[keep], seg.pts[keep], seg.heights[keep])
    return [container, *out]


def _split_colours(seg: Segment, hues: np.ndarray, s: PerceptionSettings) -> list[Segment]:
    """Stacked or touching things of different colours meet without a depth jump: split a
    segment into its large single-colour regions. (A multi-coloured object splits too.)"""
    if seg.size < 2 * s.min_pixels:
        return [seg]
    cls = hues[seg.vs, seg.us]
    counts = np.bincount(cls, minlength=8)
    big = [c for c in range(8) if counts[c] >= max(SPLIT_FRACTION * seg.size, 2 * s.min_pixels)]
    if len(big) < 2 or seg.heights.max() > 0.2 or np.ptp(seg.pts[:, :2], axis=0).max() > 0.09:
        return [seg]
    v0, u0 = seg.vs.min(), seg.us.min()
    shape = (seg.vs.max() - v0 + 1, seg.us.max() - u0 + 1)
    out = []
    for c in big:
        sel = cls == c
        mask = np.zeros(shape, np.uint8)
        mask[seg.vs[sel] - v0, seg.us[sel] - u0] = 1
        n, comp = cv2.connectedComponents(mask, connectivity=4)
        local = comp[seg.vs - v0, seg.us - u0]
        sizes = np.bincount(local[sel], minlength=n)
        # One piece per colour: a block half-hidden behind the one on it shows as two patches.
        part = sel & (sizes[local] >= s.min_pixels)
        if part.sum() < s.min_pixels or np.ptp(seg.pts[part, :2], axis=0).max() < MIN_PART_M:
            continue  # a sliver (anti-aliased edges, a shadowed seam): not a thing
        h = seg.heights[part]
        # What does not reach down to the table rests on what is under it.
        low = float(np.percentile(h, 2))
        floor = low if low > seg.floor_m + CONTENT_STEP_M else seg.floor_m
        out.append(Segment(seg.vs[part], seg.us[part], seg.pts[part], h, floor_m=floor))
    return out or [seg]


def views_from(
    seg: Segmentation, rgb: np.ndarray, previous: tuple[ObjectView, ...] = ()
) -> list[ObjectView]:
    """Describe every segment (in segment order) and give each a unique, groundable name.

    Names follow from the descriptions of everything in view, so they stay put from one frame to
    the next; a block now partly hidden under another keeps the description it had."""
    views = [describe_segment(sg, rgb, seg.plane).view("") for sg in seg.segments]
    views = [_inherit(v, previous) for v in views]
    return _unique_names(views)


def _inherit(view: ObjectView, previous: tuple[ObjectView, ...]) -> ObjectView:
    x, y = view.position[:2]
    same = [
        p
        for p in previous
        if p.color == view.color
        and p.aabb_min[0] - TRACK_M <= x <= p.aabb_max[0] + TRACK_M
        and p.aabb_min[1] - TRACK_M <= y <= p.aabb_max[1] + TRACK_M
        and abs(p.aabb_max[2] - view.aabb_max[2]) < TRACK_M
    ]
    if not same:
        return dataclasses.replace(view, name=_base_name(view))
    p = min(same, key=lambda o: math.dist(o.position[:2], view.position[:2]))
    seen = p.attributes.get("pixels_seen", p.attributes.get("pixels", 0))
    hidden = view.attributes["pixels"] < HIDDEN_FRACTION * seen
    if p.category == "block" and (view.category == "object" or hidden):
        # A block under another shows only its sides now: it is still the block it was, where
        # it was (the centroid of what is left in view is off-centre).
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
    return dataclasses.replace(view, name=_base_name(view))


def _base_name(view: ObjectView) -> str:
    return str(view.attributes.get("name_base") or view.label.replace(" ", "_"))


def _unique_names(views: list[ObjectView]) -> list[ObjectView]:
    """Shared names get the colour in front, then a number: no one of several answers to the
    bare phrase ('square block') by accident."""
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
    return views


class TabletopSegmenter:
    """Detector over any RGB-D source: `read()` returns something with `.rgb` and `.depth`."""

    name = "tabletop-seg"

    def __init__(
        self, read: Callable[[], object], camera: CameraModel, settings: PerceptionSettings
    ) -> None:
        self._read = read
        self.camera = camera
        self.settings = settings
        self.last: Segmentation | None = None
        self._previous: tuple[ObjectView, ...] = ()
        self.seconds = 0.0
        """Time spent in segmentation + description, summed over observe() calls."""

    def observe(self) -> Observation:
        frame = self._read()
        rgb, depth = frame.rgb, frame.depth  # type: ignore[attr-defined]
        return self.observe_frame(rgb, depth)

    def observe_frame(self, rgb: np.ndarray, depth: np.ndarray) -> Observation:
        t = time.perf_counter()
        self.last = segment_frame(rgb, depth, self.camera, self.settings)
        views = views_from(self.last, rgb, self._previous)
        self._previous = tuple(views)
        self.seconds += time.perf_counter() - t
        log.debug("tabletop-seg: %s", ", ".join(v.name for v in views))
        return Observation(objects=tuple(views), rgb=rgb, depth=depth)
