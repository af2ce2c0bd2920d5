"""Build PyBullet bodies for catalog entries, entirely in code (no downloaded assets)."""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
import pybullet as p

from pfea_cli.knowledge.catalog import Entry

# Containers are fixtures (mass 0 = static): nothing in the tasks moves them, and a static body's
# resting contacts with the table cost nothing per step (dynamic ones made stepping ~5x slower).
MASS_KG = {"bowl": 0.0, "tray": 0.0, "plate": 0.0}
DEFAULT_MASS_KG = 0.08
TABLE_RGB = (0.78, 0.72, 0.62)
TABLE_HALF_M = (0.7, 0.9, 0.05)
TABLE_CENTRE = (0.4, 0.0, -0.05)
"""The table's top is the plane z = 0; the robot stands on it at the origin."""


def build_table(cid: int) -> int:
    """The table (static), in the physics world and in the viewers that mirror it."""
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=TABLE_HALF_M, physicsClientId=cid)
    vis = p.createVisualShape(
        p.GEOM_BOX, halfExtents=TABLE_HALF_M, rgbaColor=(*TABLE_RGB, 1), physicsClientId=cid
    )
    table = p.createMultiBody(0, col, vis, basePosition=TABLE_CENTRE, physicsClientId=cid)
    p.changeDynamics(table, -1, lateralFriction=0.8, physicsClientId=cid)
    return table


def _rgba(entry: Entry) -> list[float]:
    return [*entry.rgb, 1.0]


def _prism_mesh(sides: int, radius: float, height: float) -> tuple[list, list, list]:
    """Vertices, triangle indices and normals of a regular prism centred at the origin."""
    ang = [2 * math.pi * k / sides + math.pi / 2 for k in range(sides)]
    ring = [(radius * math.cos(a), radius * math.sin(a)) for a in ang]
    h = height / 2
    verts: list[list[float]] = []
    norms: list[list[float]] = []
    idx: list[int] = []
    for z, nz in ((h, 1.0), (-h, -1.0)):  # caps, fan-triangulated
        base = len(verts)
        verts.append([0, 0, z])
        norms.append([0, 0, nz])
        for x, y in ring:
            verts.append([x, y, z])
            norms.append([0, 0, nz])
        for k in range(sides):
            a, b = base + 1 + k, base + 1 + (k + 1) % sides
            idx += [base, a, b] if nz > 0 else [base, b, a]
    for k in range(sides):  # side quads with flat normals
        (x0, y0), (x1, y1) = ring[k], ring[(k + 1) % sides]
        n = np.array([(y1 - y0), -(x1 - x0), 0.0])
        n = (n / np.linalg.norm(n)).tolist()
        base = len(verts)
        verts += [[x0, y0, h], [x1, y1, h], [x1, y1, -h], [x0, y0, -h]]
        norms += [n] * 4
        idx += [base, base + 2, base + 1, base, base + 3, base + 2]
    return verts, idx, norms


def _ellipsoid_mesh(a: float, b: float, c: float, n: int = 12) -> tuple[list, list, list]:
    verts, norms, idx = [], [], []
    for i in range(n + 1):
        th = math.pi * i / n
        for j in range(n):
            ph = 2 * math.pi * j / n
            x, y, z = math.sin(th) * math.cos(ph), math.sin(th) * math.sin(ph), math.cos(th)
            verts.append([a * x, b * y, c * z])
            nv = np.array([x / a, y / b, z / c])
            norms.append((nv / (np.linalg.norm(nv) + 1e-12)).tolist())
    for i in range(n):
        for j in range(n):
            a0, a1 = i * n + j, i * n + (j + 1) % n
            b0, b1 = (i + 1) * n + j, (i + 1) * n + (j + 1) % n
            idx += [a0, b0, a1, a1, b0, b1]
    return verts, idx, norms


def _cube_mesh(half: list[float]) -> tuple[list, list, list, list]:
    """A box whose faces each show the whole texture (PyBullet's GEOM_BOX maps a corner)."""
    hx, hy, hz = half
    faces = [  # (normal, four corners counter-clockwise seen from outside)
        ((0, 0, 1), [(-hx, -hy, hz), (hx, -hy, hz), (hx, hy, hz), (-hx, hy, hz)]),
        ((0, 0, -1), [(-hx, hy, -hz), (hx, hy, -hz), (hx, -hy, -hz), (-hx, -hy, -hz)]),
        ((1, 0, 0), [(hx, -hy, -hz), (hx, hy, -hz), (hx, hy, hz), (hx, -hy, hz)]),
        ((-1, 0, 0), [(-hx, hy, -hz), (-hx, -hy, -hz), (-hx, -hy, hz), (-hx, hy, hz)]),
        ((0, 1, 0), [(hx, hy, -hz), (-hx, hy, -hz), (-hx, hy, hz), (hx, hy, hz)]),
        ((0, -1, 0), [(-hx, -hy, -hz), (hx, -hy, -hz), (hx, -hy, hz), (-hx, -hy, hz)]),
    ]
    verts: list[list[float]] = []
    norms: list[list[float]] = []
    uvs: list[list[float]] = []
    idx: list[int] = []
    for n, corners in faces:
        base = len(verts)
        verts += [list(c) for c in corners]
        norms += [list(n)] * 4
        uvs += [[0, 1], [1, 1], [1, 0], [0, 0]]
        idx += [base, base + 1, base + 2, base, base + 2, base + 3]
    return verts, idx, norms, uvs


def _letter_texture(cid: int, letter: str) -> int:
    cache = Path(os.environ.get("PFEA_CACHE", Path(tempfile.gettempdir()) / "pfea-cache"))
    cache.mkdir(parents=True, exist_ok=True)
    path = cache / f"letter_{letter}.png"
    if not path.exists():
        img = np.full((128, 128, 3), (115, 175, 210), np.uint8)  # tan, BGR
        cv2.putText(
            img, letter, (22, 108), cv2.FONT_HERSHEY_SIMPLEX, 3.6, (20, 20, 20), 12, cv2.LINE_AA
        )
        tmp = path.with_suffix(f".{os.getpid()}.png")
        cv2.imwrite(str(tmp), img)
        tmp.replace(path)
    return p.loadTexture(str(path), physicsClientId=cid)


def _ring_parts(radius: float, height: float, wall: float, segments: int, z0: float) -> list[tuple]:
    """Boxes (position, half extents, yaw) forming a circular wall."""
    seg_len = 2 * radius * math.tan(math.pi / segments) + wall
    parts = []
    for k in range(segments):
        a = 2 * math.pi * k / segments
        pos = (
            (radius + wall / 2) * math.cos(a),
            (radius + wall / 2) * math.sin(a),
            z0 + height / 2,
        )
        parts.append((pos, (wall / 2, seg_len / 2, height / 2), a))
    return parts


def _compound(cid: int, parts: list[tuple], rgba: list[float], mass: float, pos, orn) -> int:
    """A body of boxes (position, half extents, yaw) and cylinders (position, (radius, h), yaw)."""
    types, halves, radii, lengths, frames, orns = [], [], [], [], [], []
    for part in parts:
        position, dims, yaw = part
        frames.append(list(position))
        orns.append(p.getQuaternionFromEuler((0, 0, yaw)))
        if len(dims) == 2:
            types.append(p.GEOM_CYLINDER)
            radii.append(dims[0])
            lengths.append(dims[1])
            halves.append([0, 0, 0])
        else:
            types.append(p.GEOM_BOX)
            halves.append(list(dims))
            radii.append(0)
            lengths.append(0)
    col = p.createCollisionShapeArray(
        shapeTypes=types,
        halfExtents=halves,
        radii=radii,
        lengths=lengths,
        collisionFramePositions=frames,
        collisionFrameOrientations=orns,
        physicsClientId=cid,
    )
    vis = p.createVisualShapeArray(
        shapeTypes=types,
        halfExtents=halves,
        radii=radii,
        lengths=lengths,
        visualFramePositions=frames,
        visualFrameOrientations=orns,
        rgbaColors=[rgba] * len(types),
        physicsClientId=cid,
    )
    return p.createMultiBody(
        mass, col, vis, basePosition=pos, baseOrientation=orn, physicsClientId=cid
    )


def _mesh(
    cid: int, verts: list, idx: list, norms: list, rgba: list[float], uvs=None
) -> tuple[int, int]:
    col = p.createCollisionShape(p.GEOM_MESH, vertices=verts, physicsClientId=cid)
    extra = {"uvs": uvs} if uvs is not None else {"rgbaColor": rgba}
    vis = p.createVisualShape(
        p.GEOM_MESH, vertices=verts, indices=idx, normals=norms, physicsClientId=cid, **extra
    )
    return col, vis


def _box(cid: int, d: dict, rgba: list[float], entry: Entry) -> tuple[int, int]:
    half = [v / 2 for v in d["size"]]
    if entry.letter:  # textured: a mesh with UVs (GEOM_BOX would show a corner of the texture)
        verts, idx, norms, uvs = _cube_mesh(half)
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=cid)
        return col, _mesh(cid, verts, idx, norms, rgba, uvs)[1]
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=cid)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba, physicsClientId=cid)
    return col, vis


def _prism(cid: int, d: dict, rgba: list[float], entry: Entry) -> tuple[int, int]:
    return _mesh(cid, *_prism_mesh(d["sides"], d["radius"], d["height"]), rgba)


def _ellipsoid(cid: int, d: dict, rgba: list[float], entry: Entry) -> tuple[int, int]:
    return _mesh(cid, *_ellipsoid_mesh(*d["size"]), rgba)


Primitive = Callable[[int, dict, list[float], Entry], tuple[int, int]]
"""Builds one shape's collision and visual shape: (cid, dims, rgba, entry) -> their ids."""


def _round(geom: int, lie: bool) -> Primitive:
    def make(cid: int, d: dict, rgba: list[float], entry: Entry) -> tuple[int, int]:
        r = d["radius"]
        length = d["length"] if geom == p.GEOM_CAPSULE else d.get("height", 0.0)
        frame = p.getQuaternionFromEuler((0, math.pi / 2, 0)) if lie else (0, 0, 0, 1)
        col = p.createCollisionShape(
            geom, radius=r, height=length, collisionFrameOrientation=frame, physicsClientId=cid
        )
        vis = p.createVisualShape(
            geom,
            radius=r,
            length=length,
            visualFrameOrientation=frame,
            rgbaColor=rgba,
            physicsClientId=cid,
        )
        return col, vis

    return make


_PRIMITIVES: dict[str, Primitive] = {
    "box": _box,
    "prism": _prism,
    "ellipsoid": _ellipsoid,
    "cylinder": _round(p.GEOM_CYLINDER, lie=False),
    "sphere": _round(p.GEOM_SPHERE, lie=False),
    "capsule": _round(p.GEOM_CAPSULE, lie=True),  # lies along x
}
"""Shapes that are one collision + one visual shape: name -> (cid, dims, rgba, entry) -> ids."""


def base_height(entry: Entry) -> float:
    """Height of the body's origin above the table when it rests upright."""
    d = entry.dims
    s = entry.shape
    if s == "box":
        return d["size"][2] / 2
    if s in ("prism", "cylinder"):
        return d["height"] / 2
    if s == "sphere":
        return d["radius"]
    if s == "ellipsoid":
        return d["size"][2]
    if s == "capsule":
        return d["radius"]
    if s == "compound":
        return max(h for *_, h in d["parts"]) / 2
    return 0.0  # containers: origin on their floor's underside


def build(cid: int, entry: Entry, x: float, y: float, yaw: float) -> int:
    """Create `entry` resting on the table at (x, y) turned by `yaw`; return the body id."""
    d, s, rgba = entry.dims, entry.shape, _rgba(entry)
    pos = (x, y, base_height(entry) + 1e-3)
    orn = p.getQuaternionFromEuler((0, 0, yaw))
    mass = MASS_KG.get(s, DEFAULT_MASS_KG)
    if entry.fixture:
        # Sunk into the table so its top is 0.5 mm above z = 0: objects on it rest at the table
        # height the skills and the layout assume, and it never moves.
        mass = 0.0
        pos = (x, y, 5e-4 - base_height(entry))
    if s in _PRIMITIVES:
        col, vis = _PRIMITIVES[s](cid, d, rgba, entry)
        body = p.createMultiBody(
            mass, col, vis, basePosition=pos, baseOrientation=orn, physicsClientId=cid
        )
        if entry.letter:
            tex = _letter_texture(cid, entry.letter)
            p.changeVisualShape(
                body, -1, textureUniqueId=tex, rgbaColor=[1, 1, 1, 1], physicsClientId=cid
            )
    elif s == "compound":
        boxes = [((dx, dy, dz), (w / 2, ln / 2, h / 2), 0.0) for dx, dy, dz, w, ln, h in d["parts"]]
        body = _compound(cid, boxes, rgba, mass, pos, orn)
    elif s == "tray":
        sx, sy, h = d["size"]
        wall = d.get("wall", 0.01)
        boxes = [
            ((0, 0, 0.005), (sx / 2, sy / 2, 0.005), 0.0),
            ((sx / 2 - wall / 2, 0, h / 2), (wall / 2, sy / 2, h / 2), 0.0),
            ((-sx / 2 + wall / 2, 0, h / 2), (wall / 2, sy / 2, h / 2), 0.0),
            ((0, sy / 2 - wall / 2, h / 2), (sx / 2, wall / 2, h / 2), 0.0),
            ((0, -sy / 2 + wall / 2, h / 2), (sx / 2, wall / 2, h / 2), 0.0),
        ]
        body = _compound(cid, boxes, rgba, mass, (x, y, 1e-3), orn)
    elif s in ("bowl", "plate"):
        r, h = d["radius"], d["height"]
        wall = 0.006 if s == "bowl" else 0.004
        floor = 0.006 if s == "bowl" else h * 0.5
        parts = [((0, 0, floor / 2), (r, floor), 0.0)]
        # PyBullet allows at most 16 shapes per compound (more segfaults): 1 floor + 14 walls.
        parts += _ring_parts(r - wall, h, wall, 14, 0.0)
        body = _compound(cid, parts, rgba, mass, (x, y, 1e-3), orn)
    else:  # pragma: no cover - catalog validation rejects unknown shapes
        raise ValueError(s)
    p.changeDynamics(
        body,
        -1,
        lateralFriction=1.0,
        spinningFriction=0.003,
        rollingFriction=0.0005,
        restitution=0.0,
        linearDamping=0.1,
        angularDamping=0.1,
        physicsClientId=cid,
    )
    return body
