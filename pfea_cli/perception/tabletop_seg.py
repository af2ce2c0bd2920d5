"""`tabletop-seg`: class-agnostic objects from RGB-D alone (the offline default for a real camera).

Depth -> world points through the calibrated camera; the table is the dominant plane (RANSAC);
whatever stands above it is split into segments (image connectivity, cut at depth jumps), and
each segment is described the way people name tabletop things: colour (describe.py), size,
corners of its top face, container or not. No identity oracle: names are generated.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass

import cv2
import numpy as np

from pfea_cli.config import PerceptionSettings
from pfea_cli.messages import ObjectView, Observation
from pfea_cli.perception.camera import CameraModel
from pfea_cli.perception.describe import hue_classes
from pfea_cli.perception.looking import Recognizer, look
from pfea_cli.perception.naming import views_from
from pfea_cli.perception.recognize import candidates
from pfea_cli.perception.segments import Plane, Segment
from pfea_cli.perception.splitting import rest_in_containers, split_colours, split_contents
from pfea_cli.perception.taught import UserCatalog
from pfea_cli.perception.tracking import keep_containers, split_stacks

log = logging.getLogger(__name__)

FLOATING_M = 0.06
"""A segment whose lowest points are this high above the table is held by the arm, not on it."""
_CROSS = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
RECOGNISE = ("catalog+taught", "taught", "off")
MIN_P = 0.5
"""A reading this probable (0..1) names a segment, unless the next one is at least
[perception] ambiguity_ratio of it (then pfea asks which it is)."""
MIN_PART_M = 0.015
"""A segment (or colour region) smaller than this across is a sliver, not an object."""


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
        for part in split_contents(seg, s):
            segments.extend(
                p
                for p in split_colours(part, hues, s)
                if np.ptp(p.pts[:, :2], axis=0).max() >= MIN_PART_M
            )
    rest_in_containers(segments)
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
        self.parts: list[Segment] = []
        """The segments of the last observation, in the order of its views."""
        self._previous: tuple[ObjectView, ...] = ()
        if settings.recognise not in RECOGNISE:
            raise ValueError(
                f"[perception] recognise = {settings.recognise!r}; use one of "
                f"{', '.join(RECOGNISE)}"
            )
        self.user_catalog = UserCatalog.at(settings.user_catalog)
        self.seconds = 0.0
        """Time spent in segmentation + description, summed over observe() calls."""

    def recognizer(self) -> Recognizer | None:
        """Catalog and taught objects as of now (a `pfea teach` elsewhere is seen at once)."""
        s = self.settings
        if s.recognise == "off":
            return None
        cands = candidates(self.user_catalog.load(), s.recognise == "catalog+taught")
        return Recognizer(cands, MIN_P, s.ambiguity_ratio)

    def observe(self) -> Observation:
        frame = self._read()
        rgb, depth = frame.rgb, frame.depth  # type: ignore[attr-defined]
        return self.observe_frame(rgb, depth)

    def observe_frame(self, rgb: np.ndarray, depth: np.ndarray) -> Observation:
        t = time.perf_counter()
        seg = self.last = segment_frame(rgb, depth, self.camera, self.settings)
        parts = split_stacks(seg.segments, seg.plane, self._previous, self.settings.min_pixels)
        recognizer = self.recognizer()
        seen = look(parts, seg.plane, rgb, recognizer)
        seen = keep_containers(seen, self._previous, recognizer)
        self.parts = [s.seg for s in seen]
        views = views_from(seen, self._previous, recognizer)
        self._previous = tuple(views)
        self.seconds += time.perf_counter() - t
        log.debug("tabletop-seg: %s", ", ".join(v.name for v in views))
        return Observation(objects=tuple(views), rgb=rgb, depth=depth)
