"""Hand-eye calibration with a ChArUco board (OpenCV): detect the board, solve, save extrinsics.

Two set-ups, one solver (`cv2.calibrateHandEye`, Tsai by default):

- eye-in-hand (camera on the arm, as in the paper): the board lies still on the table; the
  result is ``cam_to_gripper`` (4x4, camera frame -> gripper/tool frame).
- eye-to-hand (camera fixed): the board is held by the gripper; feeding the *inverted* gripper
  poses to the same solver gives ``cam_to_world`` (4x4, camera frame -> robot base = world).

Frames: transforms are 4x4 homogeneous, metres; ``A_to_B`` maps points in frame A to frame B.
The camera frame is OpenCV's (x right, y down, z forward); the board frame has its origin at
the board's top-left outer corner, x along the squares' rows, y down the columns, z into the
board. Gripper poses are ``gripper_to_base``.

Consistency error: with the solved X, the transform that should be constant (board in the base
for eye-in-hand, board in the gripper for eye-to-hand) is computed for every pose; the RMS of
its translation (mm) and rotation (degrees) spread is reported.
"""

from __future__ import annotations

import json
import logging
import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from pfea_cli.perception.camera import Intrinsics

log = logging.getLogger(__name__)

MODES = ("eye_in_hand", "eye_to_hand")
MIN_CORNERS = 6
MIN_POSES = 3
MIN_AXIS_SPREAD_DEG = 10.0


class CalibrationError(ValueError):
    """The poses or images cannot give a calibration (too few, degenerate, no board)."""


@dataclass(frozen=True)
class BoardSpec:
    """A ChArUco board: `squares_x` x `squares_y` squares with ArUco markers in the white ones."""

    squares_x: int = 5
    squares_y: int = 7
    square_m: float = 0.04
    """Side of one chessboard square, metres (measure the printed board)."""
    marker_m: float = 0.03
    """Side of one ArUco marker, metres."""
    dictionary: str = "DICT_5X5_100"

    def board(self) -> cv2.aruco.CharucoBoard:
        ids = getattr(cv2.aruco, self.dictionary, None)
        if ids is None:
            raise CalibrationError(
                f"unknown ArUco dictionary {self.dictionary!r}, e.g. DICT_5X5_100"
            )
        d = cv2.aruco.getPredefinedDictionary(ids)
        return cv2.aruco.CharucoBoard(
            (self.squares_x, self.squares_y), self.square_m, self.marker_m, d
        )

    def render(self, px_per_m: float, margin_px: int) -> np.ndarray:
        """The printable board image (uint8 grey), `px_per_m` pixels per metre plus a margin."""
        size = (
            round(self.squares_x * self.square_m * px_per_m) + 2 * margin_px,
            round(self.squares_y * self.square_m * px_per_m) + 2 * margin_px,
        )
        return self.board().generateImage(size, marginSize=margin_px)


@dataclass(frozen=True)
class BoardDetection:
    board_to_cam: np.ndarray
    """4x4: board frame -> camera frame."""
    corners: int
    """ChArUco corners used."""
    reprojection_px: float
    """RMS reprojection error of those corners, pixels."""


@dataclass(frozen=True)
class HandEyeResult:
    mode: str
    transform: np.ndarray
    """4x4: cam_to_gripper (eye_in_hand) or cam_to_world (eye_to_hand)."""
    translation_error_mm: float
    rotation_error_deg: float
    poses: int
    fixed_board: np.ndarray
    """4x4 of the transform that should stay constant: board_to_base or board_to_gripper."""

    @property
    def key(self) -> str:
        return "cam_to_gripper" if self.mode == "eye_in_hand" else "cam_to_world"


def _to_gray(image: np.ndarray) -> np.ndarray:
    img = np.asarray(image)
    if img.ndim == 3:
        img = cv2.cvtColor(img, cv2.COLOR_RGB2GRAY)
    return img.astype(np.uint8)


def matrix(rvec: np.ndarray, tvec: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = cv2.Rodrigues(np.asarray(rvec, dtype=np.float64).reshape(3))[0]
    T[:3, 3] = np.asarray(tvec, dtype=np.float64).reshape(3)
    return T


def detect_board(
    image: np.ndarray, spec: BoardSpec, intrinsics: Intrinsics, dist: np.ndarray | None = None
) -> BoardDetection | None:
    """Find the board in an RGB or grey image; None when too few corners are visible."""
    board = spec.board()
    corners, ids, _, _ = cv2.aruco.CharucoDetector(board).detectBoard(_to_gray(image))
    if ids is None or len(ids) < MIN_CORNERS or board.checkCharucoCornersCollinear(ids):
        return None
    # cv2's stub types detectedCorners as a sequence of arrays; a ChArUco board takes one (N, 1, 2)
    # array of corners, which is what OpenCV documents for it.
    obj, img = board.matchImagePoints(corners, ids)  # type: ignore[call-overload]
    K = intrinsics.matrix
    d = np.zeros(5) if dist is None else np.asarray(dist, dtype=np.float64)
    ok, rvec, tvec = cv2.solvePnP(obj, img, K, d, flags=cv2.SOLVEPNP_IPPE)
    if not ok:
        return None
    rvec, tvec = cv2.solvePnPRefineLM(obj, img, K, d, rvec, tvec)
    proj, _ = cv2.projectPoints(obj, rvec, tvec, K, d)
    err = float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - img.reshape(-1, 2)) ** 2, axis=1))))
    return BoardDetection(matrix(rvec, tvec), int(len(ids)), err)


def render_view(
    spec: BoardSpec, intrinsics: Intrinsics, board_to_cam: np.ndarray, px_per_m: float = 2500.0
) -> np.ndarray:
    """A synthetic grey camera image of the board at `board_to_cam` (pinhole homography)."""
    margin = round(spec.square_m * px_per_m / 2)
    flat = spec.render(px_per_m, margin)
    # Board metres -> printed-image pixels (generateImage puts pixel centres at +0.5).
    S = np.array([[px_per_m, 0, margin - 0.5], [0, px_per_m, margin - 0.5], [0, 0, 1.0]])
    T = np.asarray(board_to_cam, dtype=np.float64)
    H = intrinsics.matrix @ np.column_stack([T[:3, 0], T[:3, 1], T[:3, 3]]) @ np.linalg.inv(S)
    return cv2.warpPerspective(
        flat,
        H,
        (intrinsics.width, intrinsics.height),
        flags=cv2.INTER_LINEAR,
        borderMode=cv2.BORDER_CONSTANT,
        borderValue=110,
    )


def _rotation_angle_deg(R: np.ndarray) -> float:
    return math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(R) - 1.0) / 2.0))))


def _check_diversity(gripper_to_base: list[np.ndarray]) -> None:
    """calibrateHandEye needs relative rotations about at least two non-parallel axes."""
    axes = []
    for a, b in zip(gripper_to_base, gripper_to_base[1:], strict=False):
        rel = np.linalg.inv(a[:3, :3]) @ b[:3, :3]
        rvec = cv2.Rodrigues(rel)[0].reshape(3)
        if np.linalg.norm(rvec) > math.radians(2.0):
            axes.append(rvec / np.linalg.norm(rvec))
    spread = max(
        (math.degrees(math.acos(min(1.0, abs(float(a @ b))))) for a in axes for b in axes),
        default=0.0,
    )
    if spread < MIN_AXIS_SPREAD_DEG:
        raise CalibrationError(
            "the gripper poses rotate about one axis only (e.g. yaw alone), which leaves the "
            "calibration undetermined; tilt the tool by 15-30 degrees about two different axes"
        )


def _mean_transform(ts: list[np.ndarray]) -> np.ndarray:
    u, _, vt = np.linalg.svd(sum(t[:3, :3] for t in ts))
    R = u @ vt
    if np.linalg.det(R) < 0:
        u[:, -1] *= -1
        R = u @ vt
    out = np.eye(4)
    out[:3, :3] = R
    out[:3, 3] = np.mean([t[:3, 3] for t in ts], axis=0)
    return out


def solve_hand_eye(
    gripper_to_base: list[np.ndarray],
    board_to_cam: list[np.ndarray],
    mode: str = "eye_in_hand",
    method: int = cv2.CALIB_HAND_EYE_TSAI,
) -> HandEyeResult:
    """Solve AX = XB for the camera; see the module docstring for frames and modes."""
    if mode not in MODES:
        raise CalibrationError(f"unknown mode {mode!r}; known: {', '.join(MODES)}")
    if len(gripper_to_base) != len(board_to_cam):
        raise CalibrationError("need one board detection per gripper pose")
    if len(gripper_to_base) < MIN_POSES:
        raise CalibrationError(
            f"need at least {MIN_POSES} poses with the board detected, got {len(gripper_to_base)}"
        )
    g2b = [np.asarray(t, dtype=np.float64) for t in gripper_to_base]
    b2c = [np.asarray(t, dtype=np.float64) for t in board_to_cam]
    _check_diversity(g2b)
    # Eye-to-hand is the same equation with the arm's poses inverted (base -> gripper).
    arm = g2b if mode == "eye_in_hand" else [np.linalg.inv(t) for t in g2b]
    R, t = cv2.calibrateHandEye(
        [a[:3, :3] for a in arm],
        [a[:3, 3] for a in arm],
        [b[:3, :3] for b in b2c],
        [b[:3, 3] for b in b2c],
        method=method,
    )
    X = np.eye(4)
    X[:3, :3], X[:3, 3] = R, t.reshape(3)
    fixed = [a @ X @ b for a, b in zip(arm, b2c, strict=True)]
    mean = _mean_transform(fixed)
    t_err = [np.linalg.norm(f[:3, 3] - mean[:3, 3]) * 1000.0 for f in fixed]
    r_err = [_rotation_angle_deg(mean[:3, :3].T @ f[:3, :3]) for f in fixed]
    result = HandEyeResult(
        mode,
        X,
        float(np.sqrt(np.mean(np.square(t_err)))),
        float(np.sqrt(np.mean(np.square(r_err)))),
        len(g2b),
        mean,
    )
    log.info(
        "hand-eye %s from %d poses: %.2f mm, %.3f deg",
        mode,
        result.poses,
        result.translation_error_mm,
        result.rotation_error_deg,
    )
    return result


def save_extrinsics(path: str | Path, result: HandEyeResult) -> None:
    """JSON with the 4x4 under `cam_to_world` or `cam_to_gripper` plus the errors.

    An eye-to-hand file is what `[camera] extrinsics_file` reads (camera.load_extrinsics)."""
    data = {
        "mode": result.mode,
        result.key: result.transform.tolist(),
        "translation_error_mm": result.translation_error_mm,
        "rotation_error_deg": result.rotation_error_deg,
        "poses": result.poses,
    }
    Path(path).write_text(json.dumps(data, indent=2))


def load_extrinsics(path: str | Path) -> HandEyeResult:
    p = Path(path)
    if not p.is_file():
        raise CalibrationError(f"calibration file {p} not found; run `pfea calibrate` to make one")
    try:
        data = json.loads(p.read_text())
        mode = data["mode"]
        key = "cam_to_gripper" if mode == "eye_in_hand" else "cam_to_world"
        T = np.array(data[key], dtype=np.float64)
        if mode not in MODES or T.shape != (4, 4):
            raise ValueError(f"mode {mode!r}, matrix shape {T.shape}")
        return HandEyeResult(
            mode,
            T,
            float(data["translation_error_mm"]),
            float(data["rotation_error_deg"]),
            int(data["poses"]),
            np.eye(4),
        )
    except (ValueError, KeyError, TypeError) as exc:
        raise CalibrationError(
            f"{p} is not a pfea calibration file ({exc}); re-run `pfea calibrate`"
        ) from None
