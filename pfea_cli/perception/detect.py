"""The Detector protocol and the simulator's `sim-mask` engine.

`sim-mask` takes each object's identity from the renderer's segmentation mask (the simulator's
oracle for "what is this") but its geometry only from depth + the calibrated camera model, exactly
as a real RGB-D pipeline would: every action goes through pixel -> 3D deprojection.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Protocol, TypedDict

import cv2
import numpy as np

from pfea_cli.knowledge.catalog import Entry
from pfea_cli.messages import ObjectView, Observation
from pfea_cli.perception.camera import CameraModel


class Detector(Protocol):
    name: str

    def observe(self) -> Observation:
        """Look at the scene now and report every object found, in world coordinates.

        Open-vocabulary engines also have `expect(phrases)`: the skills call it with the step's
        object phrases before they look, so the model is queried for exactly those."""


class PointGeometry(TypedDict):
    """What describe_points finds: world frame, metres and radians."""

    position: tuple[float, float, float]
    aabb_min: tuple[float, float, float]
    aabb_max: tuple[float, float, float]
    yaw: float
    footprint: list[tuple[float, float]]


def describe_points(pts: np.ndarray) -> PointGeometry:
    """Geometry of one object's world points: centre, box, footprint hull, principal-axis yaw."""
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    top = pts[pts[:, 2] > hi[2] - 0.012]
    xy = (top if len(top) >= 5 else pts)[:, :2]
    centre_xy = (pts[:, 0].mean(), pts[:, 1].mean()) if len(top) < 5 else tuple(xy.mean(axis=0))
    yaw = 0.0
    if len(xy) >= 5:
        cov = np.cov((xy - xy.mean(axis=0)).T)
        w, v = np.linalg.eigh(cov)
        major = v[:, int(np.argmax(w))]
        yaw = math.atan2(major[1], major[0])
    hull = cv2.convexHull(pts[:, :2].astype(np.float32)).reshape(-1, 2)
    return {
        "position": (float(centre_xy[0]), float(centre_xy[1]), float((lo[2] + hi[2]) / 2)),
        "aabb_min": (float(lo[0]), float(lo[1]), float(lo[2])),
        "aabb_max": (float(hi[0]), float(hi[1]), float(hi[2])),
        "yaw": yaw,
        "footprint": [(float(x), float(y)) for x, y in hull],
    }


class SimMaskDetector:
    name = "sim-mask"

    def __init__(
        self,
        render: Callable[[], object],
        camera: CameraModel,
        identities: Callable[[], dict[int, Entry]],
        min_pixels: int = 30,
    ) -> None:
        self._render = render
        self.camera = camera
        self._identities = identities
        self.min_pixels = min_pixels

    def observe(self) -> Observation:
        frame = self._render()
        seg, depth = frame.seg, frame.depth  # type: ignore[attr-defined]
        views = []
        for body, entry in self._identities().items():
            vs, us = np.nonzero(seg == body)
            if len(us) < self.min_pixels:
                continue
            pts = self.camera.deproject(us, vs, depth[vs, us])
            geo = describe_points(pts)
            attrs = entry.attributes()
            if entry.container:
                attrs["footprint"] = geo["footprint"]
            else:  # what its outline is, for laying it in a box (skills/packing.py)
                attrs["outline"] = geo["footprint"]
            views.append(
                ObjectView(
                    name=entry.name,
                    label=entry.label,
                    category=entry.category,
                    color=entry.color,
                    position=geo["position"],
                    aabb_min=geo["aabb_min"],
                    aabb_max=geo["aabb_max"],
                    yaw=float(geo["yaw"]),
                    attributes={**attrs, "pixels": int(len(us))},
                )
            )
        return Observation(objects=tuple(views), rgb=frame.rgb, depth=depth)  # type: ignore[attr-defined]
