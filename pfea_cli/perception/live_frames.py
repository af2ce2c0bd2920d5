"""A directory holding the camera's *latest* RGB-D frame, published atomically.

The writer (the JAKA emulator over the simulator, or any camera process) writes one recorded-frames
set (realsense.save_frames: rgb_0000.png, depth_0000.png in mm, intrinsics.json) into a fresh
sub-directory, renames it into place, then replaces ``latest.json`` (``{"frame": "frame_000012",
"seq": 12}``) with os.replace: a reader never sees half a frame. A few older frames are kept so a
reader that has just read ``latest.json`` still finds its frame.

Simulator-only extra: ``seg_0000.png`` (16-bit, body id + 1, 0 = background) and
``identities.json`` (body id -> catalog name) let the `sim-mask` detector run on the frames. A real
camera publishes no segmentation; use a frames engine ([perception] engine tabletop-seg, owlv2).
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from pfea_cli.perception.camera import Intrinsics
from pfea_cli.perception.realsense import CameraError, Frames, RecordedFrames, save_frames

log = logging.getLogger(__name__)

LATEST = "latest.json"
KEEP = 4
"""Frame directories kept (the newest and a few before it)."""


@dataclass(frozen=True)
class LiveFrame:
    rgb: np.ndarray
    depth: np.ndarray
    """H x W float32 metres, 0 = no reading."""
    intrinsics: Intrinsics
    seq: int
    seg: np.ndarray | None = None
    """H x W int32 body id per pixel (-1 background); simulator frames only."""
    identities: dict[int, str] | None = None
    """Body id -> catalog name; simulator frames only."""


def publish(
    directory: str | Path,
    seq: int,
    rgb: np.ndarray,
    depth: np.ndarray,
    intrinsics: Intrinsics,
    seg: np.ndarray | None = None,
    identities: dict[int, str] | None = None,
) -> Path:
    """Write frame `seq` and make it the latest; return its directory."""
    root = Path(directory)
    root.mkdir(parents=True, exist_ok=True)
    name = f"frame_{seq:06d}"
    tmp = root / f".{name}.{os.getpid()}.tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    save_frames(tmp, [Frames(rgb, depth, intrinsics)])
    if seg is not None:
        ids = np.clip(np.asarray(seg, dtype=np.int64) + 1, 0, np.iinfo(np.uint16).max)
        if not cv2.imwrite(str(tmp / "seg_0000.png"), ids.astype(np.uint16)):
            raise CameraError(f"cannot write the segmentation to {tmp}")
    if identities is not None:
        (tmp / "identities.json").write_text(json.dumps({str(k): v for k, v in identities.items()}))
    final = root / name
    shutil.rmtree(final, ignore_errors=True)
    tmp.rename(final)
    latest_tmp = root / f".{LATEST}.{os.getpid()}.tmp"
    latest_tmp.write_text(json.dumps({"frame": name, "seq": seq}))
    os.replace(latest_tmp, root / LATEST)
    for old in sorted(root.glob("frame_*"))[:-KEEP]:
        shutil.rmtree(old, ignore_errors=True)
    return final


class LatestFrames:
    """Reads the newest published frame of `directory` (the frame source of a real rig)."""

    def __init__(self, directory: str | Path, wait_s: float = 10.0) -> None:
        self.directory = Path(directory)
        self.wait_s = wait_s
        self.last: LiveFrame | None = None

    def _pointer(self) -> dict:
        path = self.directory / LATEST
        deadline = time.monotonic() + self.wait_s
        while not path.is_file():
            if time.monotonic() > deadline:
                raise CameraError(
                    f"no frames in {self.directory} ({LATEST} missing); start the camera "
                    "publisher first (e.g. `pfea jaka-emulator --scene 11 --frames DIR`)"
                )
            time.sleep(0.05)
        return json.loads(path.read_text())

    def read(self) -> LiveFrame:
        for _ in range(5):  # the writer may prune the frame between the pointer and the read
            ptr = self._pointer()
            sub = self.directory / str(ptr["frame"])
            try:
                frames = RecordedFrames(sub).load(0)
            except CameraError:
                time.sleep(0.02)
                continue
            seg = None
            seg_path = sub / "seg_0000.png"
            if seg_path.is_file():
                raw = cv2.imread(str(seg_path), cv2.IMREAD_UNCHANGED)
                seg = None if raw is None else raw.astype(np.int32) - 1
            ids = None
            id_path = sub / "identities.json"
            if id_path.is_file():
                ids = {int(k): str(v) for k, v in json.loads(id_path.read_text()).items()}
            self.last = LiveFrame(
                frames.rgb, frames.depth, frames.intrinsics, int(ptr["seq"]), seg, ids
            )
            return self.last
        raise CameraError(f"cannot read the latest frame in {self.directory}; is it being written?")

    @property
    def intrinsics(self) -> Intrinsics:
        return (self.last or self.read()).intrinsics
