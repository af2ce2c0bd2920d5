"""The arm in its own colours: one visual per material of each OBJ mesh.

PyBullet paints a whole mesh in one colour, whatever its `.mtl` says: the UR5e's links, whose
OBJ files carry black bands, grey joints, silver tubes and blue caps, come out black. Each
multi-material OBJ is split here into one OBJ per material (vertices renumbered), and the URDF
gets one <visual> per part coloured with the material's diffuse colour (a texture's mean colour
where the material is a texture). Only the viewers use this (sim/mirror.py): the physics world
keeps the URDF the perception engines were tuned on.
"""

from __future__ import annotations

import hashlib
import os
import re
from pathlib import Path

import cv2
import numpy as np

Rgba = tuple[float, float, float, float]
PATCH = 8
GRID_M = 0.005
"""Vertex clustering cell: the arm's visual meshes (125,000 triangles) keep 19,000 and lose
only detail under 5 mm, which no view of a 1 m scene shows; they render twice as fast."""
VERSION = f"{GRID_M * 1000:g}mm"
"""Names the recoloured files (a change of GRID_M makes new ones)."""
"""Pixels per colour patch of the atlas (big enough that filtering never blends two)."""


def materials(mtl: Path) -> dict[str, Rgba]:
    """Diffuse colour (`Kd`, alpha `d`; a `map_Kd` texture's mean colour) of each material."""
    out: dict[str, list[float]] = {}
    name = ""
    for line in mtl.read_text(errors="replace").splitlines():
        key, _, rest = line.strip().partition(" ")
        if key == "newmtl":
            name = rest.strip()
            out[name] = [0.8, 0.8, 0.8, 1.0]
        elif name and key == "Kd":
            out[name][:3] = [float(v) for v in rest.split()[:3]]
        elif name and key == "d":
            out[name][3] = float(rest.split()[0])
        elif name and key == "map_Kd":
            img = cv2.imread(str(mtl.parent / rest.strip()))
            if img is not None:
                b, g, r = img.reshape(-1, 3).mean(axis=0) / 255.0
                out[name][:3] = [float(r), float(g), float(b)]
    return {k: (v[0], v[1], v[2], v[3]) for k, v in out.items()}


def _parse(obj: Path) -> tuple[dict[str, list[str]], dict[str, list[str]], Path | None]:
    """The OBJ's vertex lines by kind ('v', 'vt', 'vn'), its face lines by material, its mtl."""
    verts: dict[str, list[str]] = {"v": [], "vt": [], "vn": []}
    faces: dict[str, list[str]] = {}
    current, mtl = "", None
    for line in obj.read_text(errors="replace").splitlines():
        key, _, rest = line.partition(" ")
        if key in verts:
            verts[key].append(rest)
        elif key == "f":
            faces.setdefault(current, []).append(rest)
        elif key == "usemtl":
            current = rest.strip()
        elif key == "mtllib":
            mtl = obj.parent / rest.strip()
    return verts, faces, mtl


def _triangles(
    verts: dict[str, list[str]], faces: dict[str, list[str]], uv: dict[str, int]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertices (N x 3), triangles (M x 3 vertex indices, polygons fanned) and each triangle's
    material patch."""
    v = np.array([[float(x) for x in row.split()[:3]] for row in verts["v"]], dtype=np.float64)
    tris: list[tuple[int, int, int]] = []
    mats: list[int] = []
    for name, rows in faces.items():
        for face in rows:
            idx = [int(c.split("/")[0]) for c in face.split()]
            idx = [i - 1 if i > 0 else len(v) + i for i in idx]
            for a, b in zip(idx[1:-1], idx[2:]):
                tris.append((idx[0], a, b))
                mats.append(uv[name])
    return v, np.array(tris, dtype=np.int64).reshape(-1, 3), np.array(mats, dtype=np.int64)


def _decimated(
    v: np.ndarray, tris: np.ndarray, mats: np.ndarray, grid_m: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Vertex clustering: vertices within one `grid_m` cell merge into their mean; triangles
    that collapse or repeat go. Returns (vertices, triangles, materials, vertex normals)."""
    keys = np.floor(v / grid_m).astype(np.int64)
    _, cluster, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    cluster = cluster.reshape(-1)
    centres = np.zeros((len(counts), 3))
    np.add.at(centres, cluster, v)
    centres /= counts[:, None]
    t = cluster[tris]
    keep = (t[:, 0] != t[:, 1]) & (t[:, 1] != t[:, 2]) & (t[:, 0] != t[:, 2])
    t, mats = t[keep], mats[keep]
    _, first = np.unique(np.sort(t, axis=1), axis=0, return_index=True)
    t, mats = t[np.sort(first)], mats[np.sort(first)]
    face_n = np.cross(centres[t[:, 1]] - centres[t[:, 0]], centres[t[:, 2]] - centres[t[:, 0]])
    normals = np.zeros_like(centres)
    for k in range(3):
        np.add.at(normals, t[:, k], face_n)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True) + 1e-12
    return centres, t, mats, normals


def _obj_text(verts: np.ndarray, tris: np.ndarray, mats: np.ndarray, normals: np.ndarray,
              n_patches: int, mtl: str) -> str:  # fmt: skip
    """An OBJ whose texture coordinates point each triangle at its material's atlas patch."""
    lines = [f"mtllib {mtl}"]
    lines += [f"v {x:.5f} {y:.5f} {z:.5f}" for x, y, z in verts]
    lines += [f"vn {x:.4f} {y:.4f} {z:.4f}" for x, y, z in normals]
    lines += [f"vt {(k + 0.5) / n_patches:.6f} 0.5" for k in range(n_patches)]
    lines.append("usemtl atlas")
    lines += [
        "f " + " ".join(f"{i + 1}/{m + 1}/{i + 1}" for i in tri) for tri, m in zip(tris, mats)
    ]
    return "\n".join(lines) + "\n"


def recolour(obj: Path, out_dir: Path) -> Path | None:
    """A lighter copy of `obj` in `out_dir` (vertex clustering, GRID_M) whose one material is
    a texture atlas with a patch of each original material's colour (PyBullet's window draws a
    link in one material: coloured parts would not do); None for under two materials."""
    verts, faces, mtl = _parse(obj)
    if mtl is None or not mtl.is_file() or len(faces) < 2:
        return None
    colours = materials(mtl)
    stat = obj.stat()
    key = hashlib.sha256(f"{obj.resolve()}:{stat.st_size}:{stat.st_mtime_ns}".encode())
    stem = f"{obj.stem}_{key.hexdigest()[:10]}_{VERSION}"
    path = out_dir / f"{stem}.obj"
    if path.exists():
        return path
    out_dir.mkdir(parents=True, exist_ok=True)
    names = sorted(faces)
    atlas = np.zeros((PATCH, PATCH * len(names), 3), np.uint8)
    for k, name in enumerate(names):
        r, g, b, _ = colours.get(name, (0.8, 0.8, 0.8, 1.0))
        atlas[:, k * PATCH : (k + 1) * PATCH] = (round(b * 255), round(g * 255), round(r * 255))
    cv2.imwrite(str(out_dir / f"{stem}.png"), atlas)
    (out_dir / f"{stem}.mtl").write_text(f"newmtl atlas\nKd 1 1 1\nmap_Kd {stem}.png\n")
    v, tris, mats = _triangles(verts, faces, {n: k for k, n in enumerate(names)})
    text = _obj_text(*_decimated(v, tris, mats, GRID_M), len(names), f"{stem}.mtl")
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    tmp.write_text(text)
    tmp.replace(path)
    return path


_VISUAL = re.compile(
    r"<visual[^>]*>(?:(?!</visual>).)*?filename=\"([^\"]+\.obj)\".*?</visual>", re.S
)


def coloured_visuals(urdf: str, out_dir: Path) -> str:
    """`urdf` with each multi-material OBJ visual drawn in its materials' colours."""
    out_dir.mkdir(parents=True, exist_ok=True)

    def swap(m: re.Match[str]) -> str:
        block, mesh = m.group(0), Path(m.group(1))
        new = recolour(mesh, out_dir) if mesh.is_file() else None
        if new is None:
            return block
        block = re.sub(r"<material.*?</material>|<material[^>]*/>", "", block, flags=re.S)
        block = block.replace(f'filename="{mesh}"', f'filename="{new}"')
        white = f'<material name="pfea_{mesh.stem}"><color rgba="1 1 1 1"/></material>'
        return block.replace("</visual>", white + "</visual>")

    return _VISUAL.sub(swap, urdf)
