"""Cutting tabletop-seg's image regions into things: a container from what lies in it, touching
things of different colours from each other (but not a letter from the block it is printed on).
"""

from __future__ import annotations

import itertools

import cv2
import numpy as np

from pfea_cli.config import PerceptionSettings
from pfea_cli.perception.segments import Segment

_CROSS = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))

_GROUPS = itertools.count()
SPLIT_FRACTION = 0.05
"""A colour covering at least this fraction of a segment may be an object of its own."""
SPLIT_MAX_M = 0.2
"""A segment of several colours larger than this across is one big multi-coloured thing."""
PRINTED_SURROUND = 0.8
"""A colour region this much surrounded by its segment's other pixels is printed on it."""
WALL_ZONE_M = 0.015
"""In a container, points this close to its outline (seen from above) are its walls."""
WALL_CELL_M = 0.002
RIM_PERCENTILE = 75
OVER_RIM_M = 0.024
"""Near the outline, what rises this far above the walls' upper quartile lies over the rim."""
LOW_RIM_M = 0.02
"""A container whose outline is mostly lower than this is a plate..."""
PLATE_TOP_M = 0.025
"""...and what rises higher than this over its rim lies on it."""
CONTENT_STEP_M = 0.012
"""Inside a container, what rises this far above its floor is an object in it (or a wall)."""
CONTAINER_MIN_M = 0.09
"""Only regions this long may be containers."""
MIN_PART_M = 0.015
"""A colour region smaller than this across is a sliver, not an object."""


def split_contents(seg: Segment, s: PerceptionSettings) -> list[Segment]:
    """A hollow container and what lies in it are one image region: split them by height.

    Inside, anything rising clearly above the floor away from the container's outline (where
    its walls stand) is an object in it.
    """
    extent = np.ptp(seg.pts[:, :2], axis=0).max()
    if extent < CONTAINER_MIN_M or seg.size < 400:
        return [seg]
    floor = float(np.percentile(seg.heights, 15))
    top = float(np.percentile(seg.heights, 99))
    hollow = float(np.median(seg.heights)) < 0.5 * top
    if not hollow or top - floor < 1.5 * CONTENT_STEP_M:
        return [seg]
    v0, u0 = seg.vs.min(), seg.us.min()
    shape = (seg.vs.max() - v0 + 3, seg.us.max() - u0 + 3)
    # Walls stand on the outline (seen from above): what rises near it is wall, what rises
    # inside is in the container, touching a wall or not, piled up or not. A thing is what is
    # lifted off the floor and connected to a part that rises clearly (a screwdriver's thin
    # shaft belongs to its handle).
    inner = _wall_distance(seg) >= WALL_ZONE_M
    wall = ~inner & (seg.heights > floor + s.min_height_m)
    if wall.any():
        # What rises well above the walls near the outline lies over the rim (a wrench); a
        # plate's rim is low: what rises above it lies across it (a banana).
        walls = seg.heights[wall]
        low = float(np.median(walls)) < LOW_RIM_M
        over = PLATE_TOP_M if low else float(np.percentile(walls, RIM_PERCENTILE)) + OVER_RIM_M
        inner |= seg.heights > over
    lifted = (seg.heights > floor + s.min_height_m) & inner
    raised = (seg.heights > floor + CONTENT_STEP_M) & inner
    img = np.zeros(shape, np.uint8)
    img[seg.vs[lifted] - v0 + 1, seg.us[lifted] - u0 + 1] = 1
    n, comp = cv2.connectedComponents(img, connectivity=4)
    local = comp[seg.vs - v0 + 1, seg.us - u0 + 1]
    seeds = np.bincount(local[raised], minlength=n)
    out: list[Segment] = []
    keep = np.ones(seg.size, dtype=bool)
    for k in range(1, n):
        sel = lifted & (local == k)
        if seeds[k] < s.min_pixels or sel.sum() < s.min_pixels:
            continue
        keep &= ~sel
        out.append(Segment(seg.vs[sel], seg.us[sel], seg.pts[sel], seg.heights[sel], floor_m=floor))
    if not out:
        return [seg]
    container = Segment(seg.vs[keep], seg.us[keep], seg.pts[keep], seg.heights[keep])
    return [container, *out]


def _wall_distance(seg: Segment) -> np.ndarray:
    """Per point: how far inside the segment's top-view outline (convex hull) it lies, metres."""
    xy = seg.pts[:, :2]
    lo = xy.min(axis=0) - 2 * WALL_CELL_M
    cells = np.floor((xy - lo) / WALL_CELL_M).astype(int)
    w, h = cells.max(axis=0) + 3
    hull = cv2.convexHull(cells.astype(np.int32))
    img = cv2.fillConvexPoly(np.zeros((h, w), np.uint8), hull, 1)
    dist = cv2.distanceTransform(img, cv2.DIST_L2, 3)
    return dist[cells[:, 1], cells[:, 0]] * WALL_CELL_M


def split_colours(seg: Segment, hues: np.ndarray, s: PerceptionSettings) -> list[Segment]:
    """Stacked or touching things of different colours meet without a depth jump: split a
    segment into its large single-colour regions. (A multi-coloured object splits too.)"""
    if seg.size < 2 * s.min_pixels:
        return [seg]
    cls = hues[seg.vs, seg.us]
    counts = np.bincount(cls, minlength=8)
    big = [c for c in range(8) if counts[c] >= max(SPLIT_FRACTION * seg.size, 2 * s.min_pixels)]
    extent = float(np.ptp(seg.pts[:, :2], axis=0).max())
    if len(big) < 2 or seg.heights.max() > 0.2 or extent > SPLIT_MAX_M:
        return [seg]
    v0, u0 = seg.vs.min(), seg.us.min()
    shape = (seg.vs.max() - v0 + 1, seg.us.max() - u0 + 1)
    big = [c for c in big if not _printed(seg, cls == c, shape)]
    if len(big) < 2:
        return [seg]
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
        out.append(Segment(seg.vs[part], seg.us[part], seg.pts[part], h, floor_m=seg.floor_m))
    for p in out:
        # What stands on another part (not beside it) rests on it: its floor is its lowest point.
        low = float(np.percentile(p.heights, 2))
        if low > seg.floor_m + CONTENT_STEP_M and any(
            q is not p and _over(p, q) and float(np.percentile(q.heights, 98)) < low + 0.01
            for q in out
        ):
            p.floor_m = low
    if len(out) < 2:
        return out or [seg]
    group = next(_GROUPS)
    for p in out:
        p.group = group
    return out


def _over(upper: Segment, lower: Segment) -> bool:
    """Half of `upper`'s footprint box lies over `lower`'s."""
    a_lo, a_hi = upper.pts[:, :2].min(axis=0), upper.pts[:, :2].max(axis=0)
    b_lo, b_hi = lower.pts[:, :2].min(axis=0), lower.pts[:, :2].max(axis=0)
    w = np.clip(np.minimum(a_hi, b_hi) - np.maximum(a_lo, b_lo), 0, None)
    return float(w[0] * w[1]) >= 0.5 * float(np.prod(a_hi - a_lo))


def _printed(seg: Segment, sel: np.ndarray, shape: tuple[int, int]) -> bool:
    """A colour region the segment's own pixels surround on all sides is printed on it (a
    letter on a block), not a thing of its own: one resting on another borders the table
    behind it."""
    v0, u0 = seg.vs.min(), seg.us.min()
    mine = np.zeros((shape[0] + 2, shape[1] + 2), np.uint8)
    mine[seg.vs - v0 + 1, seg.us - u0 + 1] = 1
    region = np.zeros_like(mine)
    region[seg.vs[sel] - v0 + 1, seg.us[sel] - u0 + 1] = 1
    ring = cv2.dilate(region, np.ones((5, 5), np.uint8)) & (region == 0)
    around = int(ring.sum())
    return around > 0 and (ring & mine).sum() >= PRINTED_SURROUND * around


def rest_in_containers(segments: list[Segment]) -> None:
    """A thing inside a container's outline (seen from above) stands on its floor, not on the
    table: its floor height is the container's (depth may have cut it off the container)."""
    bins = [(c, _hull(c), float(np.percentile(c.heights, 15))) for c in segments if is_hollow(c)]
    for seg in segments:
        cx, cy = (float(v) for v in seg.pts[:, :2].mean(axis=0))
        for c, hull, floor in bins:
            if c is seg or seg.floor_m >= floor:
                continue
            inside = cv2.pointPolygonTest(hull, (cx, cy), False) > 0
            if inside and float(np.percentile(seg.heights, 2)) >= floor - 0.003:
                seg.floor_m = floor


def is_hollow(seg: Segment) -> bool:
    """Open at the top with its floor well below its rim: a bowl, a box (not a plate)."""
    if seg.size < 400 or np.ptp(seg.pts[:, :2], axis=0).max() < CONTAINER_MIN_M:
        return False
    return float(np.median(seg.heights)) < 0.5 * float(np.percentile(seg.heights, 99))


def _hull(seg: Segment) -> np.ndarray:
    return cv2.convexHull(seg.pts[:, :2].astype(np.float32))
