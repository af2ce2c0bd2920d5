"""The pinhole model itself: projection, look-at, depth linearisation, extrinsics files."""

from __future__ import annotations

import numpy as np
import pytest

from pfea_cli.config import CameraSettings
from pfea_cli.perception.camera import CameraModel, load_extrinsics, look_at, save_extrinsics


def camera() -> CameraModel:
    return CameraModel.from_settings(CameraSettings())


# ---------------------------------------------------------------- the model


def test_project_then_deproject_is_the_identity() -> None:
    cam = camera()
    rng = np.random.default_rng(0)
    pts = np.column_stack(
        [rng.uniform(0.2, 0.8, 50), rng.uniform(-0.4, 0.4, 50), rng.uniform(0.0, 0.3, 50)]
    )
    uvd = cam.project(pts)
    assert np.all(uvd[:, 2] > 0)
    back = cam.deproject(uvd[:, 0], uvd[:, 1], uvd[:, 2])
    np.testing.assert_allclose(back, pts, atol=1e-9)


def test_the_optical_axis_goes_through_the_target() -> None:
    s = CameraSettings()
    u, v, d = camera().project(np.array([s.target]))[0]
    assert (u, v) == pytest.approx((s.cx, s.cy), abs=1e-9)
    assert d == pytest.approx(float(np.linalg.norm(np.subtract(s.target, s.eye))))


def test_look_at_rejects_an_up_along_the_view() -> None:
    with pytest.raises(ValueError, match="up"):
        look_at(np.array([0.0, 0, 1]), np.array([0.0, 0, 0]), np.array([0.0, 0, 1]))


def test_linearize_depth_spans_near_to_far() -> None:
    cam = camera()
    assert cam.linearize_depth(np.array([0.0, 1.0])) == pytest.approx([cam.near_m, cam.far_m])


def test_extrinsics_file_replaces_eye_target_up(tmp_path) -> None:
    T = look_at(np.array([0.9, 0.1, 1.0]), np.array([0.5, 0.0, 0.0]), np.array([-1.0, 0, 0]))
    path = tmp_path / "cam.json"
    save_extrinsics(path, T, rms_px=0.3)
    np.testing.assert_allclose(load_extrinsics(path), T)
    cam = CameraModel.from_settings(CameraSettings(extrinsics_file=str(path)))
    np.testing.assert_allclose(cam.cam_to_world, T)
    with pytest.raises(FileNotFoundError, match="extrinsics_file"):
        load_extrinsics(tmp_path / "missing.json")
