"""Footprint and containment geometry over ObjectViews: what "in", "on" and "inside" mean.

Shared by the goal predicates (knowledge/goals.py), the skills (where to put something in a
container) and the brains. Pure functions of the views; no simulator.
"""

from __future__ import annotations

import math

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
        # Inside the walls, not lying across the rim (a wrench on a box's edge is not in it).
        return obj.aabb_min[2] < container.top_z - RIM_M
    return obj.aabb_min[2] <= container.top_z + IN_Z_ABOVE_M


def is_on(obj: ObjectView, base: ObjectView) -> bool:
    if base.is_container:
        return is_in(obj, base)
    if not inside(obj.position[:2], footprint(base), margin=-0.01):
        return False
    return abs(obj.aabb_min[2] - base.top_z) <= ON_Z_TOL_M
