"""Pinhole camera model: intrinsics, a camera-to-world extrinsic, pixel + depth -> world point.

Conventions: camera frame is OpenCV's (x right, y down, z forward along the optical axis);
depth is metric distance along z (what a RealSense reports), not range along the ray.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pfea_cli.config import CameraSettings


@dataclass(frozen=True)
class Intrinsics:
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @property
    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])


@dataclass(frozen=True)
class CameraModel:
    intrinsics: Intrinsics
    cam_to_world: np.ndarray
    """4x4 homogeneous transform from the OpenCV camera frame to the world frame."""
    near_m: float = 0.05
    far_m: float = 3.0

    @staticmethod
    def from_settings(s: CameraSettings) -> CameraModel:
        intr = Intrinsics(s.width, s.height, s.fx, s.fy, s.cx, s.cy)
        if s.extrinsics_file:
            T = load_extrinsics(s.extrinsics_file)
        else:
            T = look_at(np.array(s.eye), np.array(s.target), np.array(s.up))
        return CameraModel(intr, T, s.near_m, s.far_m)

    @property
    def world_to_cam(self) -> np.ndarray:
        return np.linalg.inv(self.cam_to_world)

    def deproject(self, u: np.ndarray, v: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """Pixels (u right, v down; may be arrays) with metric depth -> N x 3 world points."""
        i = self.intrinsics
        u = np.asarray(u, dtype=np.float64)
        v = np.asarray(v, dtype=np.float64)
        z = np.asarray(depth, dtype=np.float64)
        x = (u - i.cx) * z / i.fx
        y = (v - i.cy) * z / i.fy
        pts = np.stack([x, y, z, np.ones_like(z)], axis=-1).reshape(-1, 4)
        return (pts @ self.cam_to_world.T)[:, :3]

    def project(self, points: np.ndarray) -> np.ndarray:
        """N x 3 world points -> N x 3 (u, v, depth)."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        h = np.hstack([pts, np.ones((len(pts), 1))]) @ self.world_to_cam.T
        i = self.intrinsics
        z = h[:, 2]
        return np.stack([i.fx * h[:, 0] / z + i.cx, i.fy * h[:, 1] / z + i.cy, z], axis=1)

    # --- OpenGL matrices for PyBullet's renderer (column-major flattened lists) ---

    def gl_view_matrix(self) -> list[float]:
        # OpenGL camera looks down -z with y up: flip OpenCV's y and z axes.
        flip = np.diag([1.0, -1.0, -1.0, 1.0])
        view = flip @ self.world_to_cam
        return view.T.reshape(-1).tolist()

    def gl_projection_matrix(self) -> list[float]:
        i = self.intrinsics
        n, f = self.near_m, self.far_m
        w, h = i.width, i.height
        proj = np.array(
            [
                [2 * i.fx / w, 0, 1 - 2 * i.cx / w, 0],
                [0, 2 * i.fy / h, 2 * i.cy / h - 1, 0],
                [0, 0, -(f + n) / (f - n), -2 * f * n / (f - n)],
                [0, 0, -1, 0],
            ]
        )
        return proj.T.reshape(-1).tolist()

    def linearize_depth(self, zbuffer: np.ndarray) -> np.ndarray:
        """PyBullet's non-linear depth buffer in [0, 1] -> metric depth along the optical axis."""
        n, f = self.near_m, self.far_m
        zb = np.asarray(zbuffer, dtype=np.float64)
        return (f * n / (f - (f - n) * zb)).astype(np.float32)


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Camera-to-world (OpenCV axes) for a camera at `eye` looking at `target`."""
    z = target - eye
    z = z / np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-9:
        raise ValueError("camera 'up' is parallel to the viewing direction; change [camera] up")
    x = x / np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, y, z, eye
    return T


def load_extrinsics(path: str | Path) -> np.ndarray:
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(
            f"camera extrinsics file {p} not found; run `pfea calibrate` or clear "
            "[camera] extrinsics_file"
        )
    data = json.loads(p.read_text())
    T = np.array(data["cam_to_world"], dtype=np.float64)
    if T.shape != (4, 4):
        raise ValueError(f"{p}: cam_to_world must be a 4x4 matrix")
    return T


def save_extrinsics(path: str | Path, cam_to_world: np.ndarray, **extra: object) -> None:
    Path(path).write_text(
        json.dumps({"cam_to_world": np.asarray(cam_to_world).tolist(), **extra}, indent=2)
    )
