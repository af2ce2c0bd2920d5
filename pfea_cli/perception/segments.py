"""What tabletop segmentation finds: the table plane and the segments standing on it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Plane:
    normal: np.ndarray
    """Unit normal pointing up (towards the camera side)."""
    offset: float
    """height(p) = normal . p + offset, metres."""

    def height(self, pts: np.ndarray) -> np.ndarray:
        return pts @ self.normal + self.offset

    def z_at(self, x: float, y: float) -> float:
        n = self.normal
        return float(-(n[0] * x + n[1] * y + self.offset) / n[2]) if abs(n[2]) > 1e-6 else 0.0


@dataclass
class Segment:
    """Pixels of one thing standing on the table, with its world points and heights."""

    vs: np.ndarray
    us: np.ndarray
    pts: np.ndarray
    heights: np.ndarray
    """Metres above the table plane, per point."""
    floor_m: float = 0.0
    """Height its bottom rests at (a container's floor for what lies in it)."""
    group: int = -1
    """Segments cut apart by colour from one region share a group (>= 0): recognition may
    join them again when together they are one known thing."""

    @property
    def size(self) -> int:
        return len(self.vs)
