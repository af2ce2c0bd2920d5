"""Footprint and containment geometry over ObjectViews: what "in", "on", "inside", "near" and
"left of" mean, and the user's View of the table.

Shared by the goal predicates (knowledge/goals.py), the skills (where to put something in a
container) and the brains. Pure functions of the views; no simulator.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from pfea_cli.messages import ObjectView

ON_Z_TOL_M = 0.02
"""An object rests on another when its bottom is within this of the other's top."""
IN_Z_ABOVE_M = 0.05
"""An object is on a plate when its bottom is at most this above the plate's top."""
WALLED = ("box", "bowl")
"""Containers with walls: what is in them has its bottom below the rim."""
RIM_M = 0.005
"""How far below a walled container's rim an object's bottom must be to count as in it."""


def footprint(view: ObjectView) -> list[tuple[float, float]]:
    """The object's xy outline: attributes['footprint'] when known, else its bounding box."""
    fp = view.attributes.get("footprint")
    if fp:
        return [tuple(pt) for pt in fp]
    (x0, y0, _), (x1, y1, _) = view.aabb_min, view.aabb_max
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


def inside(pt: tuple[float, float], poly: list[tuple[float, float]], margin: float = 0.0) -> bool:
    """Point in convex-or-not polygon (ray casting), optionally shrunk/grown by `margin`."""
    x, y = pt
    inside = False
    n = len(poly)
    for i in range(n):
        (x0, y0), (x1, y1) = poly[i], poly[(i + 1) % n]
        if (y0 > y) != (y1 > y) and x < (x1 - x0) * (y - y0) / (y1 - y0 + 1e-12) + x0:
            inside = not inside
    if margin == 0.0:
        return inside
    dist = min(seg_dist(pt, poly[i], poly[(i + 1) % n]) for i in range(n))
    return (inside and dist >= margin) if margin > 0 else (inside or dist <= -margin)


def seg_dist(pt: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    """Distance from `pt` to the segment a-b."""
    ax, ay = a
    bx, by = b
    dx, dy = bx - ax, by - ay
    t = max(0.0, min(1.0, ((pt[0] - ax) * dx + (pt[1] - ay) * dy) / (dx * dx + dy * dy + 1e-12)))
    return math.hypot(pt[0] - (ax + t * dx), pt[1] - (ay + t * dy))


def is_in(obj: ObjectView, container: ObjectView) -> bool:
    if obj.name == container.name:
        return False
    if not inside(obj.position[:2], footprint(container)):
        return False
    if container.category in WALLED:
        # Inside the walls, not lying across the rim (a wrench on a box's edge is not in it)
        # nor leaning out over it (a screwdriver propped on the wall, half outside).
        return (
            obj.aabb_min[2] < container.top_z - RIM_M
            and _share_within(obj, container) >= WITHIN_SHARE
        )
    return obj.aabb_min[2] <= container.top_z + IN_Z_ABOVE_M


WITHIN_SHARE = 0.75
"""How much of an object's xy extent must lie within a walled container's for it to be in."""


def _share_within(obj: ObjectView, container: ObjectView) -> float:
    """The share of the object's xy bounding box inside the container's (both axis-aligned, so
    a tool lying diagonally in a turned box still counts whole)."""
    (ox0, oy0, _), (ox1, oy1, _) = obj.aabb_min, obj.aabb_max
    (cx0, cy0, _), (cx1, cy1, _) = container.aabb_min, container.aabb_max
    w = max(0.0, min(ox1, cx1) - max(ox0, cx0))
    h = max(0.0, min(oy1, cy1) - max(oy0, cy0))
    return min(1.0, w * h / (max(ox1 - ox0, 1e-4) * max(oy1 - oy0, 1e-4)))


def is_on(obj: ObjectView, base: ObjectView) -> bool:
    if base.is_container:
        return is_in(obj, base)
    if not inside(obj.position[:2], footprint(base), margin=-0.01):
        return False
    return abs(obj.aabb_min[2] - base.top_z) <= ON_Z_TOL_M


# ---------------------------------------------------------------- the table and the user's view

TABLE_Z = 0.0
"""The table top in the world frame (the robot stands on it at the origin), metres."""
ON_TABLE_TOL_M = 0.02
"""An object rests on the table when its bottom is within this above TABLE_Z ..."""
SUNK_M = 0.04
"""... or this below it (the table is solid: a bottom below its top has sunk into it)."""

Vec2 = tuple[float, float]
SIDES = ("left", "right", "front", "behind")
"""Where one thing can be of another, as the user sees the table (from the camera)."""


@dataclass(frozen=True)
class View:
    """Directions on the table as the user sees it, who looks from the camera: unit xy vectors
    in the world. `front` points towards the viewer, `right` to the viewer's right."""

    right: Vec2
    front: Vec2

    def direction(self, side: str) -> Vec2:
        """The unit xy vector for 'left', 'right', 'front' or 'behind'."""
        if side not in SIDES:
            raise ValueError(f"unknown side '{side}'; use one of {', '.join(SIDES)}")
        x, y = self.right if side in ("left", "right") else self.front
        return (-x, -y) if side in ("left", "behind") else (x, y)


DEFAULT_VIEW = View(right=(0.0, 1.0), front=(1.0, 0.0))
"""The default camera ([camera] eye (0.95, 0, 0.95) looking at (0.5, 0, 0), up (-1, 0, 0)):
image u grows with world y (right = +y) and image v with world x (the viewer stands at +x)."""


def view_from_cam_to_world(cam_to_world: Sequence[Sequence[float]]) -> View:
    """The View of a camera, from its 4x4 camera-to-world matrix (OpenCV axes: x right, y down,
    z forward). Front is where the image's bottom and the camera itself are: the camera's down
    axis minus its forward axis, flattened onto the table; right is front turned a quarter left
    (the table seen from above, z up), so the two stay perpendicular for any tilt and roll."""
    m = [[float(v) for v in row] for row in cam_to_world]
    if len(m) < 3 or any(len(row) < 3 for row in m[:3]):
        raise ValueError("cam_to_world must be a 4x4 (or 3x3 rotation) matrix")
    down = (m[0][1], m[1][1])
    forward = (m[0][2], m[1][2])
    fx, fy = down[0] - forward[0], down[1] - forward[1]
    n = math.hypot(fx, fy)
    if n < 1e-6:
        raise ValueError("the camera looks straight along the table's normal with no image axis "
                         "on the table; cannot tell front from back")  # fmt: skip
    fx, fy = fx / n, fy / n
    return View(right=(-fy, fx), front=(fx, fy))


# ---------------------------------------------------------------- beside, near, sizes


def centre(view: ObjectView) -> Vec2:
    return (view.position[0], view.position[1])


def _dot(a: Vec2, b: Vec2) -> float:
    return a[0] * b[0] + a[1] * b[1]


def half_extent(view: ObjectView, direction: Vec2) -> float:
    """How far the footprint reaches from the centre along a unit direction, metres."""
    cx, cy = centre(view)
    return max(_dot((px - cx, py - cy), direction) for px, py in footprint(view))


def _segments_cross(a: Vec2, b: Vec2, c: Vec2, d: Vec2) -> bool:
    def orient(p: Vec2, q: Vec2, r: Vec2) -> float:
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    return orient(a, b, c) * orient(a, b, d) < 0 and orient(c, d, a) * orient(c, d, b) < 0


def polygon_gap(a: Sequence[Vec2], b: Sequence[Vec2]) -> float:
    """The xy distance between two outlines; 0 when they touch or overlap."""
    if any(inside(p, list(b)) for p in a) or any(inside(p, list(a)) for p in b):
        return 0.0
    edges_a = [(a[i], a[(i + 1) % len(a)]) for i in range(len(a))]
    edges_b = [(b[i], b[(i + 1) % len(b)]) for i in range(len(b))]
    if any(_segments_cross(p, q, r, s) for p, q in edges_a for r, s in edges_b):
        return 0.0
    return min(
        min(seg_dist(p, r, s) for p in a for r, s in edges_b),
        min(seg_dist(p, r, s) for p in b for r, s in edges_a),
    )


def footprint_gap(obj: ObjectView, ref: ObjectView) -> float:
    return polygon_gap(footprint(obj), footprint(ref))


def on_table(obj: ObjectView, others: Sequence[ObjectView]) -> bool:
    """Resting on the table itself: its bottom at the table top and not in or on anything (a
    flat fixture such as a desk mat is part of the table)."""
    if not -SUNK_M <= obj.aabb_min[2] - TABLE_Z <= ON_TABLE_TOL_M:
        return False  # (below the top: sunk into it a little, as a simulated pear can be)
    return not any(
        is_on(obj, o) for o in others if o.name != obj.name and not o.attributes.get("fixture")
    )


def volume(view: ObjectView) -> float:
    """What 'largest' compares: the catalog's nominal volume when the object is known, else
    footprint area times height from the bounding box (a strawberry's box is its size plus
    the simulator's margins, as big as an apple's)."""
    known = view.attributes.get("volume_m3")
    if known:
        return float(known)
    (x0, y0, z0), (x1, y1, z1) = view.aabb_min, view.aabb_max
    return max(x1 - x0, 0.0) * max(y1 - y0, 0.0) * max(z1 - z0, 0.0)


NEAR_GAP_M = 0.10
"""`near`: at most this between the two footprints."""
SIDE_CLEAR_M = 0.03
"""`left_of` etc.: the centre lies at least this beyond the reference's footprint on that side."""
SIDE_CONE_DEG = 45.0
"""... and within this angle of the side's direction, seen from the reference's centre ..."""
SIDE_MAX_M = 0.35
"""... and at most this far from the reference's centre."""


def side_problem(obj: ObjectView, ref: ObjectView, side: str, view: View) -> str:
    """Why `obj`'s centre is not on `side` of `ref` as the user sees it ('' when it is)."""
    u = view.direction(side)
    ox, oy = centre(obj)
    rx, ry = centre(ref)
    d = (ox - rx, oy - ry)
    along = _dot(d, u)
    across = abs(_dot(d, (-u[1], u[0])))
    dist = math.hypot(*d)
    if dist > SIDE_MAX_M:
        return f"{dist:.2f} m away (at most {SIDE_MAX_M:.2f})"
    if along < half_extent(ref, u) + SIDE_CLEAR_M:
        return "not far enough to that side"
    if across > along * math.tan(math.radians(SIDE_CONE_DEG)):
        return "too far off to the side"
    return ""
