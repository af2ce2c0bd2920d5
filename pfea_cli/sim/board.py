"""A ChArUco board held by the simulated gripper, for `pfea calibrate --sim` (eye-to-hand).

The board is handeye.BoardSpec's printable image as the texture of a flat, collision-free plate
fixed to the tool: it sticks out along the tool's x axis past the fingers, so neither the
gripper nor the arm hides it from the fixed camera. `follow()` puts it where the tool is now
(kinematically; it has no mass and collides with nothing).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import cv2
import numpy as np
import pybullet as p

from pfea_cli.perception.handeye import BoardSpec
from pfea_cli.sim.world import World

PX_PER_M = 2500.0
BOARD_IN_TOOL = np.array(
    [
        [0.0, 1.0, 0.0, 0.06],
        [-1.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.01],
        [0.0, 0.0, 0.0, 1.0],
    ]
)
"""board_to_tool: board x along -tool y, board y along tool x (away from the fingers), board z
(into the board) along tool z (down); the origin column is set per board in __init__."""


class HeldBoard:
    def __init__(self, world: World, spec: BoardSpec) -> None:
        self.world = world
        self.spec = spec
        margin_px = round(spec.square_m * PX_PER_M / 2)
        img = spec.render(PX_PER_M, margin_px)
        cache = Path(os.environ.get("PFEA_CACHE", Path(tempfile.gettempdir()) / "pfea-cache"))
        cache.mkdir(parents=True, exist_ok=True)
        tex_path = cache / f"charuco_{spec.squares_x}x{spec.squares_y}_{os.getpid()}.png"
        cv2.imwrite(str(tex_path), img)
        w, h = spec.squares_x * spec.square_m, spec.squares_y * spec.square_m
        m = margin_px / PX_PER_M
        corners = [(-m, -m), (w + m, -m), (w + m, h + m), (-m, h + m)]
        verts = [[x, y, 0.0] for x, y in corners]
        uvs = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]]  # the renderer's v runs bottom-up
        # Both windings: the renderer culls back faces and the camera sees the board's -z side.
        idx = [0, 1, 2, 0, 2, 3, 0, 2, 1, 0, 3, 2]
        vis = p.createVisualShape(
            p.GEOM_MESH,
            vertices=verts,
            indices=idx,
            uvs=uvs,
            normals=[[0.0, 0.0, -1.0]] * 4,
            physicsClientId=world.cid,
        )
        self.body = p.createMultiBody(0, -1, vis, physicsClientId=world.cid)
        tex = p.loadTexture(str(tex_path), physicsClientId=world.cid)
        p.changeVisualShape(
            self.body, -1, textureUniqueId=tex, rgbaColor=[1, 1, 1, 1], physicsClientId=world.cid
        )
        tex_path.unlink(missing_ok=True)
        self.board_in_tool = BOARD_IN_TOOL.copy()
        self.board_in_tool[1, 3] = w / 2  # centred across the tool's y axis

    def follow(self) -> None:
        T = np.asarray(self.world.arm.tool_matrix()) @ self.board_in_tool
        quat = _quaternion(T[:3, :3])
        p.resetBasePositionAndOrientation(
            self.body, T[:3, 3].tolist(), quat, physicsClientId=self.world.cid
        )

    def capture(self) -> np.ndarray:
        """Move the board to the tool, then render the fixed camera's RGB image."""
        self.follow()
        self.world.step()  # a new step: the world's frame cache must not hand out the old view
        return self.world.render().rgb


def _quaternion(R: np.ndarray) -> list[float]:
    """Rotation matrix -> PyBullet quaternion (x, y, z, w)."""
    w = np.sqrt(max(0.0, 1.0 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = np.sqrt(max(0.0, 1.0 + R[0, 0] - R[1, 1] - R[2, 2])) / 2
    y = np.sqrt(max(0.0, 1.0 - R[0, 0] + R[1, 1] - R[2, 2])) / 2
    z = np.sqrt(max(0.0, 1.0 - R[0, 0] - R[1, 1] + R[2, 2])) / 2
    x = np.copysign(x, R[2, 1] - R[1, 2])
    y = np.copysign(y, R[0, 2] - R[2, 0])
    z = np.copysign(z, R[1, 0] - R[0, 1])
    return [float(x), float(y), float(z), float(w)]
