"""Where a long thing goes in a box: laid along the box's longer side, at a free spot that keeps
both its ends off the walls (a wrench set down across a box ends on the rim, leaning out)."""

from __future__ import annotations

import math

import numpy as np

from pfea_cli.knowledge.geometry import footprint, inside
from pfea_cli.messages import ObjectView, Observation

LONG_RATIO = 1.3
"""An object this many times longer than wide is laid lengthwise."""
MIN_WIDTH_M = 0.05
"""Width assumed at least, where it is only estimated (a wrench's jaws, a hammer's head)."""


def _axes(
    view: ObjectView, angle: float, outline: list[tuple[float, float]] | None = None
) -> tuple[float, float]:
    """Half-extents of the view's footprint (or `outline`) from its centre along `angle` and
    across it (the farther side)."""
    pts = outline or footprint(view)
    x0, y0 = view.position[0], view.position[1]
    u = (math.cos(angle), math.sin(angle))
    v = (-u[1], u[0])
    along = [abs((px - x0) * u[0] + (py - y0) * u[1]) for px, py in pts]
    across = [abs((px - x0) * v[0] + (py - y0) * v[1]) for px, py in pts]
    return max(along), max(across)


def _rect(container: ObjectView) -> tuple[float, float, float] | None:
    """(angle, half-length, half-width) of the smallest rectangle around a container's
    footprint; None for a round one (a bowl, a plate: a disc fills 79 % of any such square)."""
    poly = np.asarray(footprint(container), float)
    if len(poly) < 3:
        return None
    best = min((_axes(container, a) + (a,) for a in np.radians(np.arange(0.0, 90.0, 3.0))),
               key=lambda r: r[0] * r[1])  # fmt: skip
    hu, hv, angle = best
    x, y = poly[:, 0], poly[:, 1]
    area = 0.5 * abs(float(np.dot(x, np.roll(y, 1)) - np.dot(y, np.roll(x, 1))))
    return None if area < 0.9 * 4 * hu * hv else (float(angle), hu, hv)


def _held_axes(held: ObjectView) -> tuple[float, float]:
    """Half-length and half-width of a held object along its yaw: its outline when perception
    gave one, else its known size and the axis-aligned box it fills when turned by its yaw."""
    if held.attributes.get("footprint"):
        return _axes(held, held.yaw)
    outline = held.attributes.get("outline")
    if outline:  # the perceived outline, from the grasp point: a hammer's head is to one side
        length, width = _axes(held, held.yaw, outline)
        return length, max(width, MIN_WIDTH_M / 2)
    dx = held.aabb_max[0] - held.aabb_min[0]
    dy = held.aabb_max[1] - held.aabb_min[1]
    length = float(held.attributes.get("size_m") or max(dx, dy))
    c, s = abs(math.cos(held.yaw)), abs(math.sin(held.yaw))
    widths = [(d - length * a) / b for d, a, b in ((dx, c, s), (dy, s, c)) if b > 0.3]
    width = min([w for w in widths if w > 0.0] or [min(dx, dy)])
    return length / 2, max(min(width, length), MIN_WIDTH_M) / 2


def _wrap_half(a: float) -> float:
    """`a` in [-pi/2, pi/2): a direction, not a heading (a tool turned by pi holds the same)."""
    return (a + math.pi / 2) % math.pi - math.pi / 2


def lengthwise(
    container: ObjectView, held: ObjectView, tool_yaw: float, obs: Observation, wall_m: float
) -> tuple[float, float, float] | None:
    """(x, y, tool yaw) that lay a long held object along the container's longer side with its
    ends clear of the walls, away from what is in it already; None when the container is round
    or the object is not long (the usual free spot will do)."""
    rect = _rect(container)
    if rect is None:
        return None
    half_len, half_wid = _held_axes(held)  # the view's yaw is its long axis
    if half_len < LONG_RATIO * half_wid:
        return None
    angle, hu, hv = rect
    ways = [(angle, hu, hv), (angle + math.pi / 2, hv, hu)]
    # the way round it fits best: the object's length along one side, its width along the other
    side, room_u, room_v = max(
        ((a, u - wall_m - half_len, v - wall_m - half_wid) for a, u, v in ways),
        key=lambda w: min(w[1], w[2]),
    )
    room_u, room_v = max(0.0, room_u), max(0.0, room_v)
    # the grasp closes across the long axis: the object lies along tool_yaw - pi/2
    yaw = tool_yaw + _wrap_half(side - (tool_yaw - math.pi / 2))
    u = np.array([math.cos(side), math.sin(side)])
    v = np.array([-u[1], u[0]])
    centre = np.asarray(container.position[:2], float)
    grid = [tuple(centre + s * u + t * v) for s in np.linspace(-room_u, room_u, 7)
            for t in np.linspace(-room_v, room_v, 7)]  # fmt: skip
    x, y = roomiest(grid, container, held, obs)
    return x, y, yaw


def roomiest(
    points: list[tuple[float, float]], container: ObjectView, held: ObjectView, obs: Observation
) -> tuple[float, float]:
    """Of candidate spots in a container, the one farthest from what is in it already (up to
    20 cm), then nearest its centre; the centre when there is no candidate."""
    poly = footprint(container)
    mine = (container.name, held.name)
    others = [o.position[:2] for o in obs.objects
              if o.name not in mine and inside(o.position[:2], poly)]  # fmt: skip
    cx, cy = container.position[0], container.position[1]
    best, best_score = (cx, cy), -1.0
    for pt in points:
        clear = min((math.dist(pt, o) for o in others), default=1.0)
        score = min(clear, 0.2) - 0.05 * math.hypot(pt[0] - cx, pt[1] - cy)
        if score > best_score:
            best, best_score = (float(pt[0]), float(pt[1])), score
    return best
