"""The real-arm composition root: JakaArm + a camera's frames + a detector + skills.

`pfea run --arm jaka` builds this instead of the simulated rig. Frames come from a frames
directory (live_frames: what `pfea jaka-emulator --scene N --frames DIR` publishes, or any
process writing a camera's frames there) or, without one, straight from a RealSense D435i.
The camera's pose comes only from a hand-eye calibration file: a real arm refuses to move
without one ([arm] require_calibration), since every grasp goes pixel -> 3D through it.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pfea_cli.config import Config
from pfea_cli.knowledge import catalog
from pfea_cli.messages import Observation
from pfea_cli.perception.camera import CameraModel, Intrinsics
from pfea_cli.perception.detect import Detector, SimMaskDetector
from pfea_cli.perception.live_frames import LatestFrames, LiveFrame
from pfea_cli.perception.realsense import CameraError
from pfea_cli.robots.arm import ArmError
from pfea_cli.robots.jaka import JakaArm
from pfea_cli.skills.vlamove import Skills

log = logging.getLogger(__name__)

CALIBRATE_HINT = (
    "make one with `pfea calibrate` (or `pfea calibrate --sim` to try the flow), then set "
    "[camera] extrinsics_file or pass --calibration FILE"
)


class RigError(ValueError):
    """The real rig cannot be built: one line naming the fix."""


class FramesMaskDetector:
    """`sim-mask` over published frames: identity from the frames' segmentation (simulator
    frames only), geometry from their depth through the calibrated camera."""

    name = "sim-mask"

    def __init__(self, source: LatestFrames, camera: CameraModel, min_pixels: int) -> None:
        self.source = source
        self._inner = SimMaskDetector(self._read, camera, self._identities, min_pixels)

    def _read(self) -> LiveFrame:
        frame = self.source.read()
        if frame.seg is None or frame.identities is None:
            raise CameraError(
                f"the frames in {self.source.directory} carry no segmentation (only the simulator "
                'publishes one); set [perception] engine = "tabletop-seg" or "owlv2"'
            )
        return frame

    def _identities(self) -> dict[int, catalog.Entry]:
        ids = self.source.last.identities if self.source.last else None
        return {b: catalog.get(n) for b, n in (ids or {}).items()}

    def observe(self) -> Observation:
        return self._inner.observe()


@dataclass
class RealRig:
    arm: JakaArm
    detector: Detector
    skills: Skills
    camera: CameraModel
    _close: Callable[[], None] = lambda: None

    def goal_problems(self, goal: Any) -> None:
        """No ground truth on a real arm: the evaluator's verdict is all there is."""
        return None

    def close(self) -> None:
        try:
            self.arm.disconnect()
        finally:
            self._close()

    def __enter__(self) -> RealRig:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def calibrated_pose(cfg: Config) -> Any:
    """The camera-to-world matrix from [camera] extrinsics_file; refuses without one."""
    path = cfg.camera.extrinsics_file
    if not path:
        if cfg.arm.require_calibration:
            raise RigError(
                f"the real arm needs a hand-eye calibration file first: {CALIBRATE_HINT}"
            )
        raise RigError("no camera pose: set [camera] extrinsics_file (see `pfea calibrate`)")
    p = Path(path)
    if not p.is_file():
        raise RigError(f"calibration file {p} not found: {CALIBRATE_HINT}")
    try:
        data = json.loads(p.read_text())
    except ValueError as exc:
        raise RigError(f"{p} is not a calibration file ({exc}): {CALIBRATE_HINT}") from None
    if data.get("mode") == "eye_in_hand" or "cam_to_world" not in data:
        raise RigError(
            f"{p} holds no fixed-camera (eye-to-hand) cam_to_world; pfea run needs one: "
            f"{CALIBRATE_HINT}"
        )
    from pfea_cli.perception.camera import load_extrinsics

    return load_extrinsics(p)


def make_detector(cfg: Config, read: Callable[[], Any], camera: CameraModel, source: Any) -> Any:
    engine = cfg.perception.engine
    if engine == "sim-mask":
        if not isinstance(source, LatestFrames):
            raise RigError(
                "sim-mask needs the simulator's segmentation; with a real camera set "
                '[perception] engine = "tabletop-seg" or "owlv2"'
            )
        return FramesMaskDetector(source, camera, cfg.perception.min_pixels)
    try:
        from pfea_cli.perception import engines
    except ImportError:
        raise RigError(f"perception engine '{engine}' is not available here") from None
    try:
        return engines.build(engine, cfg, read, camera)
    except engines.EngineError as exc:
        raise RigError(str(exc)) from None


def make_real_rig(
    cfg: Config, frames_dir: str | None, say: Callable[[str], None] | None = None
) -> RealRig:
    """JakaArm at [jaka] host:command_port, connected; frames from `frames_dir` or a RealSense."""
    cam_to_world = calibrated_pose(cfg)
    close: Callable[[], None] = lambda: None  # noqa: E731
    source: Any
    try:
        if frames_dir:
            source = LatestFrames(frames_dir)
            intr: Intrinsics = source.intrinsics
            read: Callable[[], Any] = source.read
        else:
            from pfea_cli.perception.realsense import RealSenseCamera

            source = RealSenseCamera.from_settings(cfg.camera)
            source.start()
            close = source.stop
            intr, read = source.intrinsics, source.read
    except CameraError as exc:
        raise RigError(str(exc)) from None
    camera = CameraModel(intr, cam_to_world, cfg.camera.near_m, cfg.camera.far_m)
    try:
        detector = make_detector(cfg, read, camera, source)
        arm = JakaArm(cfg.arm, cfg.jaka)
        arm.connect()
    except (ArmError, RigError) as exc:
        close()
        raise RigError(f"{exc}" if isinstance(exc, RigError) else f"JAKA arm: {exc}") from None
    skills = Skills(arm, detector, say=say, approach_m=cfg.arm.approach_height_m)
    log.info("real rig: JAKA at %s:%d, camera %s", cfg.jaka.host, cfg.jaka.command_port, intr)
    return RealRig(arm, detector, skills, camera, close)
