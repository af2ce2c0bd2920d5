"""Video files from RGB frames: MP4, WebM and AVI through OpenCV, GIF through Pillow.

OpenCV's wheel (opencv-python-headless) carries FFmpeg without an H.264 encoder, so `.mp4` is
MPEG-4 Part 2 ('mp4v': VLC, mpv, ffmpeg and most desktop players play it; browsers mostly do
not), `.webm` is VP8 (plays in browsers), `.avi` Motion JPEG. `.gif` is written by Pillow
(installed with matplotlib), 256 colours per frame, kept in memory until close().
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import cv2
import numpy as np

FOURCC = {".mp4": "mp4v", ".webm": "VP80", ".avi": "MJPG"}
FORMATS = (*FOURCC, ".gif")


class VideoError(ValueError):
    """A video cannot be written: one line naming the fix."""


class VideoWriter:
    def __init__(self, path: str | Path, fps: float, size: tuple[int, int]) -> None:
        """`size`: (width, height) of every frame, pixels."""
        self.path = Path(path)
        self.fps = fps
        self.size = size
        self.frames = 0
        ext = self.path.suffix.lower()
        if ext not in FORMATS:
            raise VideoError(
                f"cannot write '{ext or path}' videos; name a {', '.join(FORMATS)} file"
            )
        self._gif: list[Any] | None = [] if ext == ".gif" else None
        self._cv: cv2.VideoWriter | None = None
        if ext in FOURCC:
            self._cv = cv2.VideoWriter(
                str(self.path), cv2.VideoWriter.fourcc(*FOURCC[ext]), fps, size
            )
            if not self._cv.isOpened():
                raise VideoError(f"OpenCV cannot write {ext} here; try --record out.gif")

    def write(self, rgb: np.ndarray) -> None:
        if rgb.shape[1::-1] != self.size:
            raise ValueError(f"frame is {rgb.shape[1]}x{rgb.shape[0]}, the video {self.size}")
        if self._cv is not None:
            self._cv.write(cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
        elif self._gif is not None:
            from PIL import Image

            self._gif.append(
                Image.fromarray(rgb).quantize(colors=256, method=Image.Quantize.FASTOCTREE)
            )
        self.frames += 1

    def close(self) -> None:
        if self._cv is not None:
            self._cv.release()
            self._cv = None
        elif self._gif:
            first, rest = self._gif[0], self._gif[1:]
            duration = max(20, int(round(1000 / self.fps)))
            first.save(self.path, save_all=True, append_images=rest, duration=duration, loop=0)
            self._gif = []
