"""The PyBullet tabletop: a table, the UR5e + 2F-85, an RGB-D camera and the scene's objects.

The world owns its client id (no global PyBullet client); several worlds can live in one process.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

import numpy as np
import pybullet as p

from pfea_cli.config import Config
from pfea_cli.knowledge.catalog import Entry
from pfea_cli.messages import ObjectView
from pfea_cli.perception.camera import CameraModel
from pfea_cli.sim import objects
from pfea_cli.sim.sim_arm import SimArm

log = logging.getLogger(__name__)

TABLE_RGB = (0.78, 0.72, 0.62)


@dataclass(frozen=True)
class Frame:
    rgb: np.ndarray
    """H x W x 3 uint8."""
    depth: np.ndarray
    """H x W float32 metric depth along the optical axis."""
    seg: np.ndarray
    """H x W int32 body id per pixel (-1 background)."""


def _footprint(
    e: Entry, pos: tuple[float, ...], yaw: float
) -> dict[str, list[tuple[float, float]]]:
    """A container's true xy outline (inner edge of its walls), from the catalog and its pose."""
    if not e.container:
        return {}
    c, s = math.cos(yaw), math.sin(yaw)
    if e.shape == "tray":
        hx, hy = e.dims["size"][0] / 2 - 0.01, e.dims["size"][1] / 2 - 0.01
        local = [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]
    else:
        r = e.dims["radius"] - 0.005
        local = [
            (r * math.cos(a), r * math.sin(a))
            for a in np.linspace(0, 2 * math.pi, 24, endpoint=False)
        ]
    return {"footprint": [(pos[0] + c * x - s * y, pos[1] + s * x + c * y) for x, y in local]}


class World:
    def __init__(self, cfg: Config, gui: bool | None = None) -> None:
        self.cfg = cfg
        use_gui = cfg.sim.gui if gui is None else gui
        self.cid = p.connect(p.GUI if use_gui else p.DIRECT)
        if self.cid < 0:
            raise RuntimeError("PyBullet could not open a window; run without --gui")
        self.gui = use_gui
        p.setGravity(0, 0, -9.81, physicsClientId=self.cid)
        p.setTimeStep(cfg.sim.time_step_s, physicsClientId=self.cid)
        p.setPhysicsEngineParameter(
            numSolverIterations=cfg.sim.solver_iterations, physicsClientId=self.cid
        )
        # The table: its top is the plane z = 0, the robot stands on it at the origin.
        half = (0.7, 0.9, 0.05)
        top_col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=self.cid)
        top_vis = p.createVisualShape(
            p.GEOM_BOX, halfExtents=half, rgbaColor=(*TABLE_RGB, 1), physicsClientId=self.cid
        )
        self.table = p.createMultiBody(
            0, top_col, top_vis, basePosition=(0.4, 0, -0.05), physicsClientId=self.cid
        )
        p.changeDynamics(self.table, -1, lateralFriction=0.8, physicsClientId=self.cid)
        self.steps = 0
        self._frame: tuple[int, Frame] | None = None
        self.render_s = 0.0
        self.renders = 0
        self.arm = SimArm(self.cid, cfg.arm, cfg.sim, self.step)
        self.arm.reset_home()
        self.camera = CameraModel.from_settings(cfg.camera)
        self.bodies: dict[str, int] = {}
        self.entries: dict[str, Entry] = {}
        self.fixtures: dict[str, int] = {}
        """Furniture such as a desk mat: rendered, collides, but not an object of the scene."""
        self.fixture_entries: dict[str, Entry] = {}

    # --- lifecycle ---

    def close(self) -> None:
        if self.cid >= 0:
            self.arm.disconnect()
            p.disconnect(self.cid)
            self.cid = -1

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- physics ---

    def step(self) -> None:
        p.stepSimulation(physicsClientId=self.cid)
        self.steps += 1
        if self.gui:
            time.sleep(self.cfg.sim.time_step_s)

    def settle(self, steps: int | None = None) -> None:
        for _ in range(self.cfg.sim.settle_steps if steps is None else steps):
            self.step()

    def add(self, entry: Entry, x: float, y: float, yaw: float) -> int:
        body = objects.build(self.cid, entry, x, y, yaw)
        if entry.fixture:
            self.fixtures[entry.name] = body
            self.fixture_entries[entry.name] = entry
            return body
        self.bodies[entry.name] = body
        self.entries[entry.name] = entry
        return body

    def remove(self, name: str) -> None:
        p.removeBody(self.bodies.pop(name), physicsClientId=self.cid)
        self.entries.pop(name)

    def push(self, name: str, dx: float, dy: float, dz: float = 0.0) -> None:
        """Move an object by a displacement (tests inject failures with this)."""
        body = self.bodies[name]
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=self.cid)
        p.resetBasePositionAndOrientation(
            body, (pos[0] + dx, pos[1] + dy, pos[2] + dz), orn, physicsClientId=self.cid
        )
        self.settle()

    # --- sensing ---

    def render(self) -> Frame:
        """An RGB-D + segmentation frame; the last one again when nothing has moved since."""
        if self._frame is not None and self._frame[0] == self.steps:
            return self._frame[1]
        t = time.perf_counter()
        intr = self.camera.intrinsics
        _, _, rgba, zbuf, seg = p.getCameraImage(
            intr.width,
            intr.height,
            viewMatrix=self.camera.gl_view_matrix(),
            projectionMatrix=self.camera.gl_projection_matrix(),
            renderer=p.ER_TINY_RENDERER,
            physicsClientId=self.cid,
        )
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(intr.height, intr.width, 4)[:, :, :3]
        depth = self.camera.linearize_depth(np.asarray(zbuf).reshape(intr.height, intr.width))
        segm = np.asarray(seg, dtype=np.int32).reshape(intr.height, intr.width)
        self.render_s += time.perf_counter() - t
        self.renders += 1
        frame = Frame(rgb=rgb, depth=depth, seg=segm)
        self._frame = (self.steps, frame)
        return frame

    def true_views(self, fixtures: bool = False) -> tuple[ObjectView, ...]:
        """Every object's true pose and bounding box (the goal checker's ground truth); with
        `fixtures`, the furniture too (attributes['fixture']: a goal may say 'on the mat')."""
        views = []
        items = [(n, b, self.entries[n]) for n, b in self.bodies.items()]
        if fixtures:
            items += [(n, b, self.fixture_entries[n]) for n, b in self.fixtures.items()]
        for name, body, e in items:
            pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=self.cid)
            lo, hi = p.getAABB(body, physicsClientId=self.cid)
            yaw = p.getEulerFromQuaternion(orn)[2]
            centre = ((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2)
            views.append(
                ObjectView(
                    name=name,
                    label=e.label,
                    category=e.category,
                    color=e.color,
                    position=centre,
                    aabb_min=tuple(lo),
                    aabb_max=tuple(hi),
                    yaw=yaw,
                    attributes={**e.attributes(), "origin": tuple(pos), **_footprint(e, pos, yaw)},
                )
            )
        return tuple(views)

    def name_of_body(self) -> dict[int, str]:
        return {b: n for n, b in self.bodies.items()}
