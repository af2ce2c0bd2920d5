"""The Arm protocol every robot implements, and the safety limits applied to every command.

Limits live in one place (`SafetyLimits.apply`), so the simulated UR5e and a real JAKA arm refuse
or clip exactly the same targets. Positions are metres in the robot base frame, angles radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from pfea_cli.config import ArmSettings


class ArmError(RuntimeError):
    """A command could not be carried out (unreachable, connection lost, protective stop ...)."""


class WorkspaceError(ArmError):
    """A target lies outside the configured workspace and clipping is off."""


@dataclass(frozen=True)
class Pose:
    """Tool pose: position in metres, gripper pointing straight down; its fingers close along the
    world direction at angle `yaw` radians from the x axis."""

    x: float
    y: float
    z: float
    yaw: float = 0.0

    @property
    def xyz(self) -> tuple[float, float, float]:
        return (self.x, self.y, self.z)

    def distance(self, other: Pose) -> float:
        return math.dist(self.xyz, other.xyz)


@dataclass(frozen=True)
class SafetyLimits:
    settings: ArmSettings

    def apply(self, target: Pose, speed: float | None) -> tuple[Pose, float]:
        """Return the (pose, speed) that may be sent; clip or raise per config.

        Speed is the tool's linear speed in m/s.
        """
        s = self.settings
        lo = (s.workspace_min[0], s.workspace_min[1], s.workspace_min[2])
        hi = (s.workspace_max[0], s.workspace_max[1], s.workspace_max[2])
        xyz = target.xyz
        inside = all(lo[i] - 1e-9 <= xyz[i] <= hi[i] + 1e-9 for i in range(3))
        if not inside:
            if not s.clip_to_workspace:
                raise WorkspaceError(
                    f"target ({xyz[0]:.3f}, {xyz[1]:.3f}, {xyz[2]:.3f}) m is outside the workspace "
                    f"{lo}..{hi}; move the object or widen [arm] workspace_min/max"
                )
            xyz = tuple(min(max(xyz[i], lo[i]), hi[i]) for i in range(3))  # type: ignore[assignment]
        v = s.max_speed if speed is None else min(max(speed, 1e-3), s.max_speed)
        yaw = math.atan2(math.sin(target.yaw), math.cos(target.yaw))
        return Pose(xyz[0], xyz[1], xyz[2], yaw), v


class Arm(Protocol):
    """What the skills may ask of an arm. Implementations apply SafetyLimits to every target."""

    def connect(self) -> None: ...

    def disconnect(self) -> None: ...

    def home(self) -> None:
        """Move to the configured home pose (out of the camera's view)."""

    def move_to(self, target: Pose, speed: float | None = None) -> Pose:
        """Move the tool to `target` (straight-ish, joint interpolated); return the pose sent
        after safety clipping. Raises ArmError when it cannot."""

    def open_gripper(self) -> None: ...

    def close_gripper(self) -> bool:
        """Close; return True when something is held between the fingers."""

    def holding(self) -> bool:
        """True when the gripper still holds something (grasp not lost)."""

    def tool_pose(self) -> Pose: ...

    def stop(self) -> None:
        """Halt the current motion now (may be called from another thread)."""
