"""Where to try a grasp: across the footprint's narrow axis at its centre first; when that
closes on nothing (a finger met a box wall, a plate rim, a neighbour), the other grasps that
keep the object between the fingers, those whose fingers land farthest from everything else
first: along the long axis, a little to either side, or turned 90 degrees when it fits."""

from __future__ import annotations

import math

from pfea_cli.knowledge import geometry
from pfea_cli.messages import ObjectView, Observation

GRASP_TRIES = 3
"""Grasps tried on one object before a pick reports a slip."""
FINGER_REACH_M = 0.045
"""From the gripper's centre to each open finger (the 2F-85 opens 85 mm)."""
_FITS_ACROSS_M = 0.07
"""A footprint this long or shorter also fits between the open fingers turned 90 degrees."""
_SIDESTEP_M = 0.02
"""How far a grasp may move across the object and still have it between the open fingers."""

Grasp = tuple[float, float, float]
"""(x, y, gripper yaw)."""


def grasp_yaw(view: ObjectView) -> float:
    """Close the fingers across the footprint's narrow axis."""
    return view.yaw + math.pi / 2


def candidates(view: ObjectView, obs: Observation) -> list[Grasp]:
    """Grasps to try, best first: the centre one, then the others by finger clearance."""
    x, y = view.position[0], view.position[1]
    yaw = grasp_yaw(view)
    along = (math.cos(view.yaw), math.sin(view.yaw))
    across = (-along[1], along[0])
    half = geometry.half_extent(view, along)
    others: list[Grasp] = []
    if half >= 0.04:  # a long thing: nearer one end
        for share in (0.35, 0.65):
            step = share * half
            others += [(x + s * step * along[0], y + s * step * along[1], yaw) for s in (1, -1)]
    others += [(x + s * _SIDESTEP_M * across[0], y + s * _SIDESTEP_M * across[1], yaw)
               for s in (1, -1)]  # fmt: skip
    if 2 * half <= _FITS_ACROSS_M:
        others.append((x, y, yaw + math.pi / 2))
    others.sort(key=lambda g: -finger_clearance(g, view, obs))
    return [(x, y, yaw), *others]


def finger_clearance(grasp: Grasp, view: ObjectView, obs: Observation) -> float:
    """How far the two open fingers land from everything but the object, metres."""
    x, y, yaw = grasp
    fingers = [(x + s * FINGER_REACH_M * math.cos(yaw), y + s * FINGER_REACH_M * math.sin(yaw))
               for s in (1, -1)]  # fmt: skip
    outlines = [geometry.footprint(o) for o in obs.objects if o.name != view.name]
    if not outlines:
        return math.inf
    return min(geometry.polygon_gap([f], poly) for f in fingers for poly in outlines)
