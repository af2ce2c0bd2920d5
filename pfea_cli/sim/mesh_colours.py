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


def _recoloured(
    verts: dict[str, list[str]], faces: dict[str, list[str]], uv: dict[str, int]
) -> str:
    """The OBJ with every face's texture coordinate moved to its material's patch of the atlas."""
    lines = [f"{kind} {v}" for kind in ("v", "vn") for v in verts[kind]]
    n = len(uv)
    lines += [f"vt {(k + 0.5) / n:.6f} 0.5" for k in range(n)]
    lines.append("usemtl atlas")
    for name, rows in faces.items():
        t = uv[name] + 1
        for face in rows:
            corners = []
            for corner in face.split():
                idx = (corner.split("/") + ["", ""])[:3]
                corners.append(f"{idx[0]}/{t}/{idx[2]}" if idx[2] else f"{idx[0]}/{t}")
            lines.append("f " + " ".join(corners))
    return "\n".join(lines) + "\n"


def recolour(obj: Path, out_dir: Path) -> Path | None:
    """A copy of `obj` in `out_dir` whose one material is a texture atlas with a patch of each
    original material's colour (PyBullet's window draws a link in one material, so splitting
    the mesh into coloured parts would not do); None when the mesh has under two materials."""
    verts, faces, mtl = _parse(obj)
    if mtl is None or not mtl.is_file() or len(faces) < 2:
        return None
    colours = materials(mtl)
    stat = obj.stat()
    key = hashlib.sha256(f"{obj.resolve()}:{stat.st_size}:{stat.st_mtime_ns}".encode())
    stem = f"{obj.stem}_{key.hexdigest()[:10]}"
    path = out_dir / f"{stem}.obj"
    if path.exists():
        return path
    names = sorted(faces)
    atlas = np.zeros((PATCH, PATCH * len(names), 3), np.uint8)
    for k, name in enumerate(names):
        r, g, b, _ = colours.get(name, (0.8, 0.8, 0.8, 1.0))
        atlas[:, k * PATCH : (k + 1) * PATCH] = (round(b * 255), round(g * 255), round(r * 255))
    cv2.imwrite(str(out_dir / f"{stem}.png"), atlas)
    (out_dir / f"{stem}.mtl").write_text(f"newmtl atlas\nKd 1 1 1\nmap_Kd {stem}.png\n")
    text = f"mtllib {stem}.mtl\n" + _recoloured(verts, faces, {n: k for k, n in enumerate(names)})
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
