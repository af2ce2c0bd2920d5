"""`pfea calibrate`: move the arm through tilted poses, detect the ChArUco board, solve hand-eye.

One flow for the simulator and a real arm: `collect` needs only an arm with `move_tilted`,
`tool_matrix` and `home` (SimArm, JakaArm) and a `capture()` giving an RGB image; the sim test
runs exactly this code with the board rendered in PyBullet (sim/board.py), a real run with a
JakaArm and a RealSense holding a printed board.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from pfea_cli.perception.camera import Intrinsics
from pfea_cli.perception.handeye import BoardSpec, HandEyeResult, detect_board, solve_hand_eye
from pfea_cli.robots.arm import ArmError, Pose

log = logging.getLogger(__name__)

TILT_DEG = 20.0
"""How far the poses lean the tool off vertical (JakaArm and SimArm allow 30)."""


class CalibratingArm(Protocol):
    def move_tilted(
        self, target: Pose, tilt_x_deg: float, tilt_y_deg: float, speed: float | None = None
    ) -> Pose: ...

    def tool_matrix(self) -> list[list[float]]: ...

    def home(self) -> None: ...


@dataclass(frozen=True)
class CalibrationRun:
    result: HandEyeResult
    tried: int
    detected: int


def poses(
    n: int = 16,
    centre: tuple[float, float, float] = (0.45, 0.0, 0.3),
    tilt_deg: float = TILT_DEG,
) -> list[tuple[Pose, float, float]]:
    """`n` tool poses around `centre` (metres), leaning `tilt_deg` in turning directions and
    varying yaw: rotations about several axes, as the hand-eye solver needs."""
    out = []
    for k in range(n):
        a = 2 * math.pi * k / n
        target = Pose(
            centre[0] + 0.04 * math.sin(2 * a),
            centre[1] + 0.08 * math.cos(a),
            centre[2] + (0.04 if k % 2 else -0.02),
            0.35 * math.sin(a),
        )
        out.append((target, tilt_deg * math.cos(a), tilt_deg * math.sin(a)))
    return out


def collect(
    arm: CalibratingArm,
    capture: Callable[[], np.ndarray],
    intrinsics: Intrinsics,
    spec: BoardSpec,
    targets: list[tuple[Pose, float, float]],
    mode: str = "eye_to_hand",
) -> CalibrationRun:
    """Visit each pose, detect the board, solve; unreachable poses and missed boards are
    skipped (the solver says when too few remain)."""
    g2b: list[np.ndarray] = []
    b2c: list[np.ndarray] = []
    for target, tx, ty in targets:
        try:
            arm.move_tilted(target, tx, ty)
        except ArmError as exc:
            log.warning("calibration pose %s skipped: %s", target, exc)
            continue
        det = detect_board(capture(), spec, intrinsics)
        if det is None:
            log.info("no board at pose %s", target)
            continue
        g2b.append(np.asarray(arm.tool_matrix(), dtype=np.float64))
        b2c.append(det.board_to_cam)
    arm.home()
    return CalibrationRun(solve_hand_eye(g2b, b2c, mode), len(targets), len(g2b))


def pose_error(estimate: np.ndarray, truth: np.ndarray) -> tuple[float, float]:
    """(translation mm, rotation degrees) between two 4x4 transforms."""
    d = np.linalg.inv(truth) @ estimate
    angle = math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(d[:3, :3]) - 1.0) / 2.0))))
    return float(np.linalg.norm(estimate[:3, 3] - truth[:3, 3]) * 1000.0), angle
