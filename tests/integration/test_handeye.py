"""Hand-eye calibration on synthetic ChArUco images: known extrinsics within 5 mm / 1 degree."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pytest

from pfea_cli.perception import camera
from pfea_cli.perception.camera import Intrinsics
from pfea_cli.perception.handeye import (
    BoardSpec,
    CalibrationError,
    detect_board,
    load_extrinsics,
    render_view,
    save_extrinsics,
    solve_hand_eye,
)

INTR = Intrinsics(640, 480, 615.0, 615.0, 320.0, 240.0)
SPEC = BoardSpec(squares_x=5, squares_y=7, square_m=0.03, marker_m=0.022)
CENTRE = np.array([SPEC.squares_x * SPEC.square_m / 2, SPEC.squares_y * SPEC.square_m / 2, 0.0])


def transform(rpy_deg: tuple[float, float, float], xyz: tuple[float, float, float]) -> np.ndarray:
    rx, ry, rz = (math.radians(a) for a in rpy_deg)
    Rx = cv2.Rodrigues(np.array([rx, 0.0, 0.0]))[0]
    Ry = cv2.Rodrigues(np.array([0.0, ry, 0.0]))[0]
    Rz = cv2.Rodrigues(np.array([0.0, 0.0, rz]))[0]
    T = np.eye(4)
    T[:3, :3] = Rz @ Ry @ Rx
    T[:3, 3] = xyz
    return T


def board_views(n: int, seed: int) -> list[np.ndarray]:
    """Board-to-camera poses: board centred in front of the camera, tilted up to ~25 degrees."""
    rng = np.random.default_rng(seed)
    views = []
    for _ in range(n):
        R = transform(tuple(rng.uniform(-25, 25, 2)) + (rng.uniform(-40, 40),), (0, 0, 0))
        t = np.array([rng.uniform(-0.04, 0.04), rng.uniform(-0.03, 0.03), rng.uniform(0.32, 0.45)])
        T = R.copy()
        T[:3, 3] = t - R[:3, :3] @ CENTRE  # the board's centre lands at t
        views.append(T)
    return views


def angle_deg(R: np.ndarray) -> float:
    return math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(R) - 1) / 2))))


def assert_close(T: np.ndarray, truth: np.ndarray, mm: float = 5.0, deg: float = 1.0) -> None:
    assert np.linalg.norm(T[:3, 3] - truth[:3, 3]) * 1000 < mm
    assert angle_deg(T[:3, :3].T @ truth[:3, :3]) < deg


def detect_all(views: list[np.ndarray]) -> list[np.ndarray]:
    found = []
    for T in views:
        det = detect_board(render_view(SPEC, INTR, T), SPEC, INTR)
        assert det is not None and det.corners >= 12
        assert det.reprojection_px < 1.0
        found.append(det.board_to_cam)
    return found


def test_detection_recovers_the_board_pose() -> None:
    T = board_views(1, seed=3)[0]
    det = detect_board(cv2.cvtColor(render_view(SPEC, INTR, T), cv2.COLOR_GRAY2RGB), SPEC, INTR)
    assert det is not None and det.corners == (SPEC.squares_x - 1) * (SPEC.squares_y - 1)
    assert_close(det.board_to_cam, T, mm=2.0, deg=0.5)
    assert detect_board(np.full((480, 640), 128, np.uint8), SPEC, INTR) is None


def test_eye_in_hand() -> None:
    cam_to_gripper = transform((2.0, -3.0, 90.0), (0.05, -0.02, 0.04))
    board_to_base = transform((0.0, 0.0, 15.0), (0.45, 0.05, 0.0))
    views = board_views(10, seed=1)
    # Camera pose follows from the view; the gripper pose from the camera pose.
    gripper_to_base = [
        board_to_base @ np.linalg.inv(v) @ np.linalg.inv(cam_to_gripper) for v in views
    ]
    result = solve_hand_eye(gripper_to_base, detect_all(views), "eye_in_hand")
    assert result.key == "cam_to_gripper"
    assert_close(result.transform, cam_to_gripper)
    assert_close(result.fixed_board, board_to_base)
    assert result.translation_error_mm < 5.0 and result.rotation_error_deg < 1.0


def test_eye_to_hand_and_saved_file_is_camera_extrinsics(tmp_path: Path) -> None:
    cam_to_world = camera.look_at(
        np.array([0.9, 0.1, 0.8]), np.array([0.45, 0.0, 0.1]), np.array([-1.0, 0, 0])
    )
    board_to_gripper = transform((180.0, 0.0, 0.0), (0.0, 0.0, 0.03))
    views = board_views(10, seed=2)
    gripper_to_base = [cam_to_world @ v @ np.linalg.inv(board_to_gripper) for v in views]
    result = solve_hand_eye(gripper_to_base, detect_all(views), "eye_to_hand")
    assert_close(result.transform, cam_to_world)
    assert_close(result.fixed_board, board_to_gripper)

    path = tmp_path / "extrinsics.json"
    save_extrinsics(path, result)
    np.testing.assert_allclose(camera.load_extrinsics(path), result.transform)
    back = load_extrinsics(path)
    assert back.mode == "eye_to_hand" and back.poses == 10
    np.testing.assert_allclose(back.transform, result.transform)


def test_noise_shows_up_in_the_consistency_error() -> None:
    cam_to_gripper = transform((0.0, 0.0, 0.0), (0.0, 0.05, 0.05))
    views = board_views(8, seed=4)
    gripper_to_base = [np.linalg.inv(v) @ np.linalg.inv(cam_to_gripper) for v in views]
    rng = np.random.default_rng(0)
    noisy = []
    for g in gripper_to_base:
        g = g.copy()
        g[:3, 3] += rng.normal(0, 0.004, 3)  # 4 mm of robot pose noise
        noisy.append(g)
    result = solve_hand_eye(noisy, views, "eye_in_hand")
    assert result.translation_error_mm > 1.0


def test_yaw_only_poses_are_refused() -> None:
    poses = [transform((180.0, 0.0, yaw), (0.4, 0.0, 0.3)) for yaw in (0, 20, 40, 60)]
    with pytest.raises(CalibrationError, match="one axis only"):
        solve_hand_eye(poses, [np.eye(4)] * 4)
    with pytest.raises(CalibrationError, match="at least 3"):
        solve_hand_eye(poses[:2], [np.eye(4)] * 2)
    with pytest.raises(CalibrationError, match="unknown mode"):
        solve_hand_eye(poses, [np.eye(4)] * 4, mode="sideways")


def test_bad_calibration_files(tmp_path: Path) -> None:
    with pytest.raises(CalibrationError, match="pfea calibrate"):
        load_extrinsics(tmp_path / "none.json")
    (tmp_path / "bad.json").write_text('{"mode": "eye_in_hand"}')
    with pytest.raises(CalibrationError, match="not a pfea calibration file"):
        load_extrinsics(tmp_path / "bad.json")


def test_eye_in_hand_through_the_jaka_driver_and_emulator() -> None:
    """The real-arm path: tilted poses via JakaArm, gripper poses read back from the controller."""
    from pfea_cli.config import ArmSettings, JakaSettings
    from pfea_cli.emulator.jaka_emulator import JakaEmulator
    from pfea_cli.robots.arm import Pose
    from pfea_cli.robots.jaka import JakaArm

    cam_to_gripper = transform((0.0, 0.0, -90.0), (0.0, 0.06, 0.03))
    # Board face up on the table (its z axis, into the board, points down).
    board_to_base = transform((180.0, 0.0, 0.0), (0.35, -0.1, 0.0))
    centre = (board_to_base @ np.append(CENTRE, 1.0))[:2]
    rng = np.random.default_rng(5)
    with JakaEmulator(command_port=0, state_port=-1, speed_scale=20.0) as emu:
        jaka = JakaSettings(host="127.0.0.1", command_port=emu.command_port, poll_interval_s=0.005)
        with JakaArm(ArmSettings(), jaka) as arm:
            grippers, seen = [], []
            for _ in range(8):
                tilt = rng.uniform(-15, 15, 2)
                xy = centre + rng.uniform(-0.03, 0.03, 2)
                arm.move_tilted(Pose(xy[0], xy[1], 0.4, rng.uniform(-0.5, 0.5)), *tilt)
                g = np.array(arm.tool_matrix())
                view = np.linalg.inv(g @ cam_to_gripper) @ board_to_base
                det = detect_board(render_view(SPEC, INTR, view), SPEC, INTR)
                if det is not None:
                    grippers.append(g)
                    seen.append(det.board_to_cam)
    assert len(seen) >= 6
    result = solve_hand_eye(grippers, seen, "eye_in_hand")
    assert_close(result.transform, cam_to_gripper)
