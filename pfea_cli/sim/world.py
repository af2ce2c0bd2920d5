"""The PyBullet tabletop: a table, the UR5e + 2F-85, an RGB-D camera and the scene's objects.

The world owns its client id (no global PyBullet client); several worlds can live in one process.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import pybullet as p

from pfea_cli.config import Config
from pfea_cli.knowledge.catalog import Entry
from pfea_cli.messages import ObjectView
from pfea_cli.perception.camera import CameraModel
from pfea_cli.sim import objects
from pfea_cli.sim.mirror import State, movable_joints, read_state
from pfea_cli.sim.sim_arm import SimArm
from pfea_cli.sim.viewer import GuiViewer

log = logging.getLogger(__name__)


class View(Protocol):
    """Something that shows the world: told of every object added or removed."""

    def add(self, entry: Entry, x: float, y: float, yaw: float, source_body: int) -> None: ...
    def remove(self, source_body: int) -> None: ...
    def close(self) -> None: ...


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
        # Physics always runs in DIRECT mode; --gui shows it in a mirror window (sim/viewer.py).
        self.cid = p.connect(p.DIRECT)
        self.gui = use_gui
        p.setGravity(0, 0, -9.81, physicsClientId=self.cid)
        p.setTimeStep(cfg.sim.time_step_s, physicsClientId=self.cid)
        p.setPhysicsEngineParameter(
            numSolverIterations=cfg.sim.solver_iterations, physicsClientId=self.cid
        )
        self.table = objects.build_table(self.cid)
        self.steps = 0
        self._frame: tuple[int, Frame] | None = None
        self.render_s = 0.0
        self.renders = 0
        self.watchers: list[Callable[[int], None]] = []
        """Called with the step count after every physics step (the viewer, a recorder)."""
        self.views: list[View] = []
        """What shows this world (a mirror, the window): objects added here are added there."""
        self.caption = ""
        """The line a viewer or video shows: what the agent is doing now."""
        self.arm = SimArm(self.cid, cfg.arm, cfg.sim, self.step)
        self.arm.reset_home()
        self._bolt_down()
        self.camera = CameraModel.from_settings(cfg.camera)
        self.bodies: dict[str, int] = {}
        self.entries: dict[str, Entry] = {}
        self.fixtures: dict[str, int] = {}
        """Furniture such as a desk mat: rendered, collides, but not an object of the scene."""
        self.fixture_entries: dict[str, Entry] = {}
        self._arm_joints = movable_joints(self.arm.body, self.cid)
        self.viewer: GuiViewer | None = None
        if use_gui:
            try:
                self.viewer = GuiViewer(self)
            except Exception:
                self.close()
                raise
            self.views.append(self.viewer)

    def _bolt_down(self) -> None:
        """The arm is bolted to the table: its base sunk in the table top is no contact to solve
        (it was a few permanent contacts in every physics step)."""
        for link in range(-1, p.getNumJoints(self.arm.body, physicsClientId=self.cid)):
            if p.getAABB(self.arm.body, link, physicsClientId=self.cid)[0][2] < 0.0:
                p.setCollisionFilterPair(self.arm.body, self.table, link, -1, 0,
                                         physicsClientId=self.cid)  # fmt: skip

    # --- lifecycle ---

    def close(self) -> None:
        for view in self.views:
            view.close()
        self.views, self.watchers, self.viewer = [], [], None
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
        for watch in self.watchers:
            watch(self.steps)

    def settle(self, steps: int | None = None) -> None:
        for _ in range(self.cfg.sim.settle_steps if steps is None else steps):
            self.step()

    def add(self, entry: Entry, x: float, y: float, yaw: float) -> int:
        body = objects.build(self.cid, entry, x, y, yaw)
        for view in self.views:
            view.add(entry, x, y, yaw, body)
        if entry.fixture:
            self.fixtures[entry.name] = body
            self.fixture_entries[entry.name] = entry
            return body
        self.bodies[entry.name] = body
        self.entries[entry.name] = entry
        return body

    def remove(self, name: str) -> None:
        body = self.bodies.pop(name)
        for view in self.views:
            view.remove(body)
        p.removeBody(body, physicsClientId=self.cid)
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

    def state(self) -> State:
        """Where the arm and every object (furniture too) are now, for the views."""
        bodies = [*self.fixtures.values(), *self.bodies.values()]
        return read_state(self.cid, self.arm.body, self._arm_joints, bodies)

    def placed(self) -> list[tuple[Entry, float, float, float, int]]:
        """(entry, x, y, yaw, body) of everything added, for a view that starts late."""
        out = []
        for name, body in {**self.fixtures, **self.bodies}.items():
            entry = self.entries.get(name) or self.fixture_entries[name]
            pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=self.cid)
            out.append((entry, pos[0], pos[1], p.getEulerFromQuaternion(orn)[2], body))
        return out

    def name_of_body(self) -> dict[int, str]:
        return {b: n for n, b in self.bodies.items()}
