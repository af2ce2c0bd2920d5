"""RGB-D frames from an Intel RealSense D435i, or from a directory of recorded frames.

Both sources hand out `Frames`: RGB uint8 H x W x 3, depth float32 metres (0 where the sensor has
no reading) aligned to the colour image, and the colour camera's intrinsics. pyrealsense2 is
imported only when a RealSense camera is started.

Recorded-frames directory (what `save_frames` writes, what `RecordedFrames` reads):
``rgb_0000.png`` (8-bit colour), ``depth_0000.png`` (16-bit, millimetres, 0 = no reading) ...,
and ``intrinsics.json`` with ``width, height, fx, fy, cx, cy`` (pixels).
"""

from __future__ import annotations

import importlib
import importlib.util
import json
import logging
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any, Protocol

import cv2
import numpy as np

from pfea_cli.config import CameraSettings
from pfea_cli.perception.camera import Intrinsics

log = logging.getLogger(__name__)

FPS = 30
"""D435i colour and depth stream rate at 640 x 480."""
DEPTH_PNG_UNIT_M = 0.001
WAIT_MS = 5000


class CameraError(RuntimeError):
    """The camera (or a recording) cannot deliver frames."""


@dataclass(frozen=True)
class Frames:
    rgb: np.ndarray
    """H x W x 3 uint8, RGB order."""
    depth: np.ndarray
    """H x W float32, metres along the optical axis, aligned to `rgb`; 0 = no reading."""
    intrinsics: Intrinsics
    timestamp_s: float = 0.0
    """Capture time (device clock for a camera, frame index / FPS for a recording), seconds."""


class FrameSource(Protocol):
    def start(self) -> None: ...

    def read(self) -> Frames: ...

    def stop(self) -> None: ...


def _pyrealsense() -> ModuleType:
    if importlib.util.find_spec("pyrealsense2") is None:
        raise CameraError(
            "the RealSense camera needs pyrealsense2: pip install pyrealsense2 "
            "(or replay recorded frames with a frames directory)"
        )
    return importlib.import_module("pyrealsense2")


class RealSenseCamera:
    """A D435i: colour (rgb8) and depth (z16) at the same size, depth aligned to colour."""

    def __init__(self, width: int = 640, height: int = 480, serial: str = "") -> None:
        self.width = width
        self.height = height
        self.serial = serial
        self._rs: Any = None
        self._pipeline: Any = None
        self._align: Any = None
        self._depth_scale = DEPTH_PNG_UNIT_M
        self._intrinsics: Intrinsics | None = None

    @staticmethod
    def from_settings(s: CameraSettings, serial: str = "") -> RealSenseCamera:
        return RealSenseCamera(s.width, s.height, serial)

    @property
    def intrinsics(self) -> Intrinsics:
        if self._intrinsics is None:
            raise CameraError("the RealSense camera is not started; call start() first")
        return self._intrinsics

    def start(self) -> None:
        rs = self._rs = _pyrealsense()
        config = rs.config()
        if self.serial:
            config.enable_device(self.serial)
        config.enable_stream(rs.stream.color, self.width, self.height, rs.format.rgb8, FPS)
        config.enable_stream(rs.stream.depth, self.width, self.height, rs.format.z16, FPS)
        pipeline = rs.pipeline()
        try:
            profile = pipeline.start(config)
        except RuntimeError as exc:
            raise CameraError(
                f"cannot start the RealSense camera ({exc}); check the USB 3 cable and that no "
                "other program holds the camera"
            ) from None
        self._pipeline = pipeline
        self._depth_scale = float(profile.get_device().first_depth_sensor().get_depth_scale())
        self._align = rs.align(rs.stream.color)
        color = profile.get_stream(rs.stream.color).as_video_stream_profile().get_intrinsics()
        self._intrinsics = Intrinsics(
            int(color.width),
            int(color.height),
            float(color.fx),
            float(color.fy),
            float(color.ppx),
            float(color.ppy),
        )
        log.info("RealSense started: %s, depth scale %g m", self._intrinsics, self._depth_scale)

    def read(self) -> Frames:
        if self._pipeline is None:
            raise CameraError("the RealSense camera is not started; call start() first")
        try:
            frames = self._pipeline.wait_for_frames(WAIT_MS)
        except RuntimeError as exc:
            raise CameraError(
                f"no frames from the RealSense camera within {WAIT_MS} ms ({exc})"
            ) from None
        aligned = self._align.process(frames)
        color, depth = aligned.get_color_frame(), aligned.get_depth_frame()
        if not color or not depth:
            raise CameraError("the RealSense camera delivered an incomplete frame set; retry")
        rgb = np.asanyarray(color.get_data()).copy()
        z = np.asanyarray(depth.get_data()).astype(np.float32) * np.float32(self._depth_scale)
        return Frames(rgb, z, self.intrinsics, float(color.get_timestamp()) / 1000.0)

    def stop(self) -> None:
        pipeline, self._pipeline = self._pipeline, None
        if pipeline is not None:
            pipeline.stop()

    def __enter__(self) -> RealSenseCamera:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def _intrinsics_path(directory: Path) -> Path:
    return directory / "intrinsics.json"


def _read_intrinsics(directory: Path) -> Intrinsics:
    path = _intrinsics_path(directory)
    if not path.is_file():
        raise CameraError(f"{path} not found; a frames directory needs intrinsics.json")
    try:
        d = json.loads(path.read_text())
        return Intrinsics(
            int(d["width"]),
            int(d["height"]),
            float(d["fx"]),
            float(d["fy"]),
            float(d["cx"]),
            float(d["cy"]),
        )
    except (ValueError, KeyError, TypeError) as exc:
        raise CameraError(f"{path}: needs width, height, fx, fy, cx, cy ({exc})") from None


class RecordedFrames:
    """Replays rgb_XXXX.png + depth_XXXX.png in index order; `loop` restarts at the end."""

    def __init__(self, directory: str | Path, loop: bool = False) -> None:
        self.directory = Path(directory)
        self.loop = loop
        if not self.directory.is_dir():
            raise CameraError(f"frames directory {self.directory} not found")
        self.intrinsics = _read_intrinsics(self.directory)
        self.indices = sorted(p.stem.removeprefix("rgb_") for p in self.directory.glob("rgb_*.png"))
        if not self.indices:
            raise CameraError(f"no rgb_XXXX.png frames in {self.directory}")
        self._next = 0

    def __len__(self) -> int:
        return len(self.indices)

    def start(self) -> None:
        self._next = 0

    def stop(self) -> None:
        pass

    def read(self) -> Frames:
        if self._next >= len(self.indices):
            if not self.loop:
                raise CameraError(f"end of the recording in {self.directory}")
            self._next = 0
        n = self._next
        self._next += 1
        return self.load(n)

    def load(self, n: int) -> Frames:
        """Frame `n` (0-based position in the recording)."""
        tag = self.indices[n]
        rgb_path = self.directory / f"rgb_{tag}.png"
        depth_path = self.directory / f"depth_{tag}.png"
        bgr = cv2.imread(str(rgb_path), cv2.IMREAD_COLOR)
        raw = cv2.imread(str(depth_path), cv2.IMREAD_UNCHANGED)
        if bgr is None or raw is None:
            raise CameraError(
                f"cannot read {rgb_path.name} / {depth_path.name} in {self.directory}"
            )
        if raw.dtype != np.uint16 or raw.ndim != 2:
            raise CameraError(f"{depth_path} must be a 16-bit single-channel PNG (millimetres)")
        i = self.intrinsics
        if bgr.shape[:2] != (i.height, i.width) or raw.shape != (i.height, i.width):
            raise CameraError(
                f"frame {tag} is {bgr.shape[1]}x{bgr.shape[0]} but intrinsics.json says "
                f"{i.width}x{i.height}"
            )
        rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
        depth = raw.astype(np.float32) * np.float32(DEPTH_PNG_UNIT_M)
        return Frames(rgb, depth, i, n / FPS)

    def __iter__(self) -> Iterator[Frames]:
        for n in range(len(self.indices)):
            yield self.load(n)


def save_frames(directory: str | Path, frames: Iterable[Frames], start: int = 0) -> int:
    """Write frames as rgb_XXXX.png / depth_XXXX.png (mm) + intrinsics.json; return the count."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    count = 0
    for k, f in enumerate(frames, start=start):
        if count == 0:
            i = f.intrinsics
            _intrinsics_path(out).write_text(
                json.dumps(
                    {
                        "width": i.width,
                        "height": i.height,
                        "fx": i.fx,
                        "fy": i.fy,
                        "cx": i.cx,
                        "cy": i.cy,
                    },
                    indent=2,
                )
            )
        depth = np.nan_to_num(np.asarray(f.depth, dtype=np.float64), nan=0.0, posinf=0.0)
        mm = np.clip(np.rint(depth / DEPTH_PNG_UNIT_M), 0, np.iinfo(np.uint16).max).astype(
            np.uint16
        )
        rgb = np.asarray(f.rgb, dtype=np.uint8)
        ok = cv2.imwrite(str(out / f"rgb_{k:04d}.png"), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
        ok &= cv2.imwrite(str(out / f"depth_{k:04d}.png"), mm)
        if not ok:
            raise CameraError(f"cannot write frames to {out}; check the directory is writable")
        count += 1
    log.info("saved %d frames to %s", count, out)
    return count
