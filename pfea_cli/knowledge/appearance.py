"""How a catalog object looks to a camera above the table: what recognition scores against.

Derived from the catalog's dimensions (catalog.toml) plus its [recognition] table: the extents of
the object resting upright (long and short side of its footprint, height), the corners of its
outline seen from above, how much of its bounding rectangle the outline fills, whether its top is
flat, whether it is hollow (a bowl, a box), and how much real examples of it vary in size.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pfea_cli.knowledge.catalog import Entry, recognition_table

ROUND = 0
"""`corners` of an outline with none (a circle, an ellipse)."""
IRREGULAR = -1
"""`corners` of an outline that is no polygon people would count (a hammer, pliers)."""


@dataclass(frozen=True)
class Appearance:
    long_m: float
    """Longer side of the footprint's minimum-area rectangle, metres."""
    short_m: float
    height_m: float
    """Top above the table when it rests upright, metres."""
    corners: int
    """Corners of the outline seen from above: 3..8, ROUND or IRREGULAR."""
    fill: float
    """Outline area / its minimum-area rectangle's area (square 1, circle 0.79, triangle 0.5)."""
    flat_top: bool
    hollow: bool
    """A bowl or a box: open at the top, its floor well below its rim."""
    tolerance: float
    """Relative spread of real examples' sizes (0.1: +-10 %)."""
    glyph: bool = False
    """Carries a printed letter on its faces (letter blocks)."""


def _polygon_rect(sides: int, radius: float) -> tuple[float, float, float]:
    """Long side, short side and fill of the minimum-area rectangle of a regular polygon."""
    pts = [
        (radius * math.cos(2 * math.pi * k / sides), radius * math.sin(2 * math.pi * k / sides))
        for k in range(sides)
    ]
    area = 0.5 * sides * radius * radius * math.sin(2 * math.pi / sides)
    best = (math.inf, 0.0, 0.0)
    for k in range(sides):  # the minimum rectangle has a side along one of the edges
        (x0, y0), (x1, y1) = pts[k], pts[(k + 1) % sides]
        a = math.atan2(y1 - y0, x1 - x0)
        c, s = math.cos(a), math.sin(a)
        us = [x * c + y * s for x, y in pts]
        vs = [-x * s + y * c for x, y in pts]
        w, h = max(us) - min(us), max(vs) - min(vs)
        if w * h < best[0]:
            best = (w * h, max(w, h), min(w, h))
    return best[1], best[2], area / best[0]


def _compound(parts: list[list[float]]) -> tuple[float, float, float, float]:
    """Extents x, y, height and fill of a union of boxes [dx, dy, dz, w, l, h] (1 mm raster)."""
    x0 = min(dx - w / 2 for dx, _, _, w, _, _ in parts)
    x1 = max(dx + w / 2 for dx, _, _, w, _, _ in parts)
    y0 = min(dy - ln / 2 for _, dy, _, _, ln, _ in parts)
    y1 = max(dy + ln / 2 for _, dy, _, _, ln, _ in parts)
    cells = 0
    nx, ny = round((x1 - x0) / 0.001), round((y1 - y0) / 0.001)
    for i in range(nx):
        x = x0 + (i + 0.5) * 0.001
        for j in range(ny):
            y = y0 + (j + 0.5) * 0.001
            if any(abs(x - dx) <= w / 2 and abs(y - dy) <= ln / 2 for dx, dy, _, w, ln, _ in parts):
                cells += 1
    height = max(h for *_, h in parts)
    return x1 - x0, y1 - y0, height, cells / max(nx * ny, 1)


def _shape(e: Entry) -> tuple[float, float, float, int, float, bool]:
    """(x extent, y extent, height, corners, fill, flat top) from the catalog's dimensions."""
    d, s = e.dims, e.shape
    if s in ("box", "tray"):
        return d["size"][0], d["size"][1], d["size"][2], 4, 1.0, True
    if s == "prism":
        long_m, short_m, fill = _polygon_rect(d["sides"], d["radius"])
        return long_m, short_m, d["height"], d["sides"], fill, True
    if s in ("cylinder", "bowl", "plate"):
        r = d["radius"]
        return 2 * r, 2 * r, d["height"], ROUND, math.pi / 4, True
    if s == "sphere":
        r = d["radius"]
        return 2 * r, 2 * r, 2 * r, ROUND, math.pi / 4, False
    if s == "ellipsoid":
        a, b, c = d["size"]
        return 2 * a, 2 * b, 2 * c, ROUND, math.pi / 4, False
    if s == "capsule":
        r, length = d["radius"], d["length"]
        fill = (math.pi * r * r + 2 * r * length) / (2 * r * (length + 2 * r))
        return length + 2 * r, 2 * r, 2 * r, ROUND, fill, False
    x, y, h, fill = _compound(d["parts"])
    return x, y, h, IRREGULAR, fill, True


_CACHE: dict[tuple[str, str], Appearance] = {}


def appearance(e: Entry) -> Appearance:
    key = (e.name, e.label)
    if key not in _CACHE:
        _CACHE[key] = _appearance(e)
    return _CACHE[key]


def _appearance(e: Entry) -> Appearance:
    x, y, h, corners, fill, flat = _shape(e)
    table = recognition_table()
    tolerance = e.tolerance or float(
        table.get("tolerance", {}).get(e.category, table.get("default_tolerance", 0.15))
    )
    return Appearance(
        long_m=max(x, y),
        short_m=min(x, y),
        height_m=h,
        corners=corners,
        fill=fill,
        flat_top=flat,
        hollow=e.shape in ("bowl", "tray"),
        tolerance=tolerance,
        glyph=e.letter is not None,
    )
