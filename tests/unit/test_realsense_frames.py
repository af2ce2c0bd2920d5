"""Recorded-frames camera (save -> replay round trip) and the RealSense source's plumbing."""

from __future__ import annotations

import json
import sys
import types
from pathlib import Path

import cv2
import numpy as np
import pytest

from pfea_cli.perception.camera import Intrinsics
from pfea_cli.perception.realsense import (
    CameraError,
    Frames,
    RealSenseCamera,
    RecordedFrames,
    save_frames,
)

INTR = Intrinsics(64, 48, 61.5, 61.0, 32.5, 23.5)


def frame(seed: int) -> Frames:
    rng = np.random.default_rng(seed)
    rgb = rng.integers(0, 256, (48, 64, 3), dtype=np.uint8)
    depth = rng.uniform(0.2, 3.0, (48, 64)).astype(np.float32)
    depth[0, :5] = 0.0  # no reading
    return Frames(rgb, depth, INTR)


def test_save_then_replay_round_trip(tmp_path: Path) -> None:
    originals = [frame(1), frame(2), frame(3)]
    assert save_frames(tmp_path, originals) == 3
    assert sorted(p.name for p in tmp_path.iterdir())[:2] == ["depth_0000.png", "depth_0001.png"]
    raw = cv2.imread(str(tmp_path / "depth_0001.png"), cv2.IMREAD_UNCHANGED)
    assert raw.dtype == np.uint16  # millimetres
    assert json.loads((tmp_path / "intrinsics.json").read_text())["fx"] == 61.5

    rec = RecordedFrames(tmp_path)
    assert len(rec) == 3 and rec.intrinsics == INTR
    for original in originals:
        got = rec.read()
        assert got.rgb.dtype == np.uint8 and got.rgb.shape == (48, 64, 3)
        np.testing.assert_array_equal(got.rgb, original.rgb)  # RGB order survives PNG (BGR)
        assert got.depth.dtype == np.float32
        np.testing.assert_allclose(got.depth, original.depth, atol=0.0005 + 1e-6)
        assert np.all(got.depth[0, :5] == 0.0)
    with pytest.raises(CameraError, match="end of the recording"):
        rec.read()


def test_loop_and_iteration(tmp_path: Path) -> None:
    save_frames(tmp_path, [frame(1), frame(2)])
    rec = RecordedFrames(tmp_path, loop=True)
    seen = [rec.read().rgb[0, 0, 0] for _ in range(4)]
    assert seen[0] == seen[2] and seen[1] == seen[3]
    assert len(list(RecordedFrames(tmp_path))) == 2


def test_bad_directories_are_one_line_errors(tmp_path: Path) -> None:
    with pytest.raises(CameraError, match="not found"):
        RecordedFrames(tmp_path / "missing")
    with pytest.raises(CameraError, match="intrinsics.json"):
        RecordedFrames(tmp_path)
    save_frames(tmp_path, [frame(1)])
    cv2.imwrite(str(tmp_path / "depth_0000.png"), np.zeros((48, 64), np.uint8))
    with pytest.raises(CameraError, match="16-bit"):
        RecordedFrames(tmp_path).read()
    (tmp_path / "intrinsics.json").write_text('{"width": 64}')
    with pytest.raises(CameraError, match="needs width, height"):
        RecordedFrames(tmp_path)


def test_missing_pyrealsense_names_the_install(monkeypatch: pytest.MonkeyPatch) -> None:
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda n, *a: None if n == "pyrealsense2" else real(n, *a)
    )
    with pytest.raises(CameraError, match="pip install pyrealsense2"):
        RealSenseCamera().start()


def _fake_pyrealsense(depth_mm: np.ndarray, rgb: np.ndarray) -> types.ModuleType:
    """Enough of pyrealsense2's API to run the source's plumbing without a device."""
    rs = types.ModuleType("pyrealsense2")
    ns = types.SimpleNamespace
    rs.stream = ns(color="color", depth="depth")
    rs.format = ns(rgb8="rgb8", z16="z16")
    enabled: list = []

    class Config:
        def enable_stream(self, *args):
            enabled.append(args)

        def enable_device(self, serial):
            enabled.append(("device", serial))

    def frame_of(data):
        return ns(get_data=lambda: data, get_timestamp=lambda: 1500.0, __bool__=lambda: True)

    class Pipeline:
        def start(self, config):
            intr = ns(
                width=rgb.shape[1], height=rgb.shape[0], fx=605.2, fy=604.8, ppx=318.9, ppy=241.3
            )
            video = ns(get_intrinsics=lambda: intr)
            sensor = ns(get_depth_scale=lambda: 0.001)
            return ns(
                get_device=lambda: ns(first_depth_sensor=lambda: sensor),
                get_stream=lambda s: ns(as_video_stream_profile=lambda: video),
            )

        def wait_for_frames(self, timeout_ms):
            return "frameset"

        def stop(self):
            enabled.append(("stopped",))

    class Align:
        def __init__(self, to):
            assert to == "color"

        def process(self, frames):
            return ns(
                get_color_frame=lambda: frame_of(rgb), get_depth_frame=lambda: frame_of(depth_mm)
            )

    rs.config, rs.pipeline, rs.align = Config, Pipeline, Align
    rs.enabled = enabled
    return rs


def test_realsense_plumbing_with_a_stand_in_module(monkeypatch: pytest.MonkeyPatch) -> None:
    rgb = np.full((480, 640, 3), 7, np.uint8)
    depth_mm = np.full((480, 640), 750, np.uint16)
    rs = _fake_pyrealsense(depth_mm, rgb)
    monkeypatch.setitem(sys.modules, "pyrealsense2", rs)
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda n, *a: object() if n == "pyrealsense2" else real(n, *a)
    )
    with RealSenseCamera(serial="123") as cam:
        f = cam.read()
    assert ("color", 640, 480, "rgb8", 30) in rs.enabled and ("device", "123") in rs.enabled
    assert ("stopped",) in rs.enabled
    assert f.intrinsics == Intrinsics(640, 480, 605.2, 604.8, 318.9, 241.3)
    assert f.rgb.shape == (480, 640, 3) and f.rgb.dtype == np.uint8
    assert f.depth.dtype == np.float32 and float(f.depth[0, 0]) == pytest.approx(0.75)
    assert f.timestamp_s == pytest.approx(1.5)
