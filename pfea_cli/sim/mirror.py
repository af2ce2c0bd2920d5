"""A second PyBullet client that shows what the physics client holds, for people to look at.

The physics always steps in its own DIRECT client: an in-process GUI client answers commands
only between the frames it draws, which made a pick-and-place 60x slower than DIRECT. A mirror
holds the table, the arm (in its materials' colours, sim/mesh_colours.py) and a copy of each
object; it never steps: pose() puts everything where a State read from the physics says (one
command for the arm, one per object). The GUI window (sim/viewer.py, in its own process) and
the videos' oblique view (sim/recorder.py) are mirrors.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import pybullet as p

from pfea_cli.knowledge.catalog import Entry
from pfea_cli.sim import objects
from pfea_cli.sim.urdf_combine import combined_urdf

log = logging.getLogger(__name__)

Pose7 = tuple[tuple[float, float, float], tuple[float, float, float, float]]


@dataclass(frozen=True)
class State:
    """Where everything is: the arm's movable joints (URDF order) and each object's base pose,
    keyed by its body id in the physics client."""

    joints: tuple[float, ...]
    poses: dict[int, Pose7]


def movable_joints(body: int, cid: int) -> list[int]:
    return [
        j
        for j in range(p.getNumJoints(body, physicsClientId=cid))
        if p.getJointInfo(body, j, physicsClientId=cid)[2] != p.JOINT_FIXED
    ]


def read_state(cid: int, arm: int, joints: list[int], bodies: list[int]) -> State:
    """The physics client's state now."""
    states = p.getJointStates(arm, joints, physicsClientId=cid)
    poses = {b: p.getBasePositionAndOrientation(b, physicsClientId=cid) for b in bodies}
    return State(tuple(s[0] for s in states), poses)


class Mirror:
    def __init__(self, mode: int = p.DIRECT, options: str = "") -> None:
        # Options make PyBullet print its argv on stdout: pass them only to a window.
        self.cid = p.connect(mode, options=options) if options else p.connect(mode)
        if self.cid < 0:
            raise RuntimeError("PyBullet could not open a window; run without --gui")
        self.mode = mode
        self._depth = 0
        self._bodies: dict[int, int] = {}
        """Physics body id -> its copy here."""
        with self.loading():
            objects.build_table(self.cid)
            self.arm = p.loadURDF(
                str(combined_urdf(coloured=True)), useFixedBase=True, physicsClientId=self.cid
            )
        self._joints = movable_joints(self.arm, self.cid)

    def add(self, entry: Entry, x: float, y: float, yaw: float, source_body: int) -> None:
        with self.loading():
            self._bodies[source_body] = objects.build(self.cid, entry, x, y, yaw)

    def remove(self, source_body: int) -> None:
        body = self._bodies.pop(source_body, None)
        if body is not None:
            p.removeBody(body, physicsClientId=self.cid)

    def pose(self, state: State) -> None:
        """Put the arm and every object where `state` has them."""
        if len(state.joints) == len(self._joints):
            p.resetJointStatesMultiDof(
                self.arm, self._joints, [[q] for q in state.joints], physicsClientId=self.cid
            )
        for source, (pos, orn) in state.poses.items():
            body = self._bodies.get(source)
            if body is not None:
                p.resetBasePositionAndOrientation(body, pos, orn, physicsClientId=self.cid)

    def close(self) -> None:
        if self.cid >= 0:
            p.disconnect(self.cid)
            self.cid = -1

    @contextmanager
    def loading(self) -> Iterator[None]:
        """A window draws nothing while bodies load (the scene loads in ~5 s instead of 30);
        nested blocks switch drawing back on once, at the end of the outermost."""
        self._depth += 1
        if self.mode == p.GUI and self._depth == 1:
            p.configureDebugVisualizer(p.COV_ENABLE_RENDERING, 0, physicsClientId=self.cid)
        try:
            yield
        finally:
            self._depth -= 1
            if self.mode == p.GUI and self._depth == 0:
                p.configureDebugVisualizer(p.COV_ENABLE_RENDERING, 1, physicsClientId=self.cid)
