"""A video of an episode (`pfea run --record`, `pfea bench --record`).

While the episode runs, the recorder only notes where everything is (the world's State) and the
caption every `[record] fps`-th of a simulated second — microseconds per frame, so recording
every bench episode and keeping only the failures costs almost nothing. save() then poses a
mirror (sim/mirror.py: the same bodies, the arm in its own colours) at each noted state and
renders it: the video plays in real time. Views: 'scene' is the camera perception sees,
'oblique' a view from the user's side of the table (as the `--gui` window, a little to the
right and closer), 'both' side by side.
The caption (the step the agent is on) is burnt into the top of every frame; the last frame,
with the outcome, is held `[record] hold_s`.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np
import pybullet as p

from pfea_cli.config_sim import RecordSettings
from pfea_cli.perception.overlay import caption_band
from pfea_cli.sim.mirror import Mirror, State
from pfea_cli.sim.video import FORMATS, VideoError, VideoWriter
from pfea_cli.sim.world import World

log = logging.getLogger(__name__)

VIEWS = ("scene", "oblique", "both")
OBLIQUE = {"distance": 0.9, "yaw": 120.0, "pitch": -40.0, "target": (0.5, 0.0, 0.05)}
"""The oblique view: from the user's side of the table and a little to the right, looking at
the middle of the placement area (metres, degrees as PyBullet's debug camera takes them)."""
OBLIQUE_FOV_DEG = 60.0


class RecordError(ValueError):
    """A recording cannot start: one line naming the fix."""


class Recorder:
    def __init__(self, world: World, path: str | Path, settings: RecordSettings) -> None:
        """Start noting frames for a video to be saved at `path` (checked now: its format and
        folder), from the world's current step on."""
        self.path = Path(path)
        check(self.path, settings)
        self.world = world
        self.settings = settings
        self.every = max(1, round(1.0 / (settings.fps * world.cfg.sim.time_step_s)))
        """Physics steps between frames."""
        self.noted: list[tuple[State, str]] = []
        self.frames = 0
        """Frames written by save()."""
        self.render_s = 0.0
        self._stopped = False
        self._note()
        world.watchers.append(self.tick)

    def tick(self, steps: int) -> None:
        if steps % self.every == 0:
            self._note()

    def stop(self) -> None:
        """Note the final state and stop noting (what save() does first; alone: discard)."""
        if self._stopped:
            return
        self._stopped = True
        if self.tick in self.world.watchers:
            self.world.watchers.remove(self.tick)
        hold = max(1, round(self.settings.hold_s * self.settings.fps))
        self.noted += [(self.world.state(), self.world.caption)] * hold

    def save(self) -> Path:
        """Render every noted frame into the video file; returns its path."""
        self.stop()
        s = self.settings
        n_views = 2 if s.view == "both" else 1
        t = time.perf_counter()
        writer = VideoWriter(self.path, s.fps, (s.width * n_views, s.height))
        mirror = Mirror(p.DIRECT)
        try:
            for entry, x, y, yaw, body in self.world.placed():
                mirror.add(entry, x, y, yaw, body)
            last: tuple[State, str] | None = None
            frame = np.zeros((s.height, s.width * n_views, 3), np.uint8)
            for state, caption in self.noted:
                if (state, caption) != last:  # the held end repeats one frame
                    mirror.pose(state)
                    frame = caption_band(np.hstack(self._views(mirror)), caption)
                    last = (state, caption)
                writer.write(frame)
        finally:
            writer.close()
            mirror.close()
        self.frames = writer.frames
        self.render_s = time.perf_counter() - t
        log.info("video %s: %d frames in %.1f s", self.path, self.frames, self.render_s)
        return self.path

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def _note(self) -> None:
        self.noted.append((self.world.state(), self.world.caption))

    def _views(self, mirror: Mirror) -> list[np.ndarray]:
        s, cam = self.settings, self.world.camera
        out = []
        if s.view in ("scene", "both"):  # the same projection at any size of the same aspect
            out.append(_render(mirror.cid, s, cam.gl_view_matrix(), cam.gl_projection_matrix()))
        if s.view in ("oblique", "both"):
            o = OBLIQUE
            view = p.computeViewMatrixFromYawPitchRoll(
                o["target"], o["distance"], o["yaw"], o["pitch"], 0.0, 2
            )
            proj = p.computeProjectionMatrixFOV(OBLIQUE_FOV_DEG, s.width / s.height, 0.02, 10.0)
            out.append(_render(mirror.cid, s, view, proj))
        return out


def check(path: Path, settings: RecordSettings) -> None:
    """A RecordError naming the fix when a video cannot be written to `path` with `settings`."""
    if settings.view not in VIEWS:
        raise RecordError(f"unknown [record] view '{settings.view}'; use {', '.join(VIEWS)}")
    if settings.fps <= 0 or settings.width < 16 or settings.height < 16:
        raise RecordError("[record] fps must be > 0 and width, height at least 16 pixels")
    if path.suffix.lower() not in FORMATS:
        raise RecordError(f"cannot write '{path.name}': name a {', '.join(FORMATS)} file")
    if not path.parent.is_dir():
        raise RecordError(f"no folder {path.parent} for the video; create it first")


def _render(cid: int, s: RecordSettings, view: list[float], proj: list[float]) -> np.ndarray:
    _, _, rgba, _, _ = p.getCameraImage(
        s.width,
        s.height,
        viewMatrix=view,
        projectionMatrix=proj,
        renderer=p.ER_TINY_RENDERER,
        flags=p.ER_NO_SEGMENTATION_MASK,
        physicsClientId=cid,
    )
    return np.asarray(rgba, dtype=np.uint8).reshape(s.height, s.width, 4)[:, :, :3]


__all__ = ["RecordError", "Recorder", "VideoError", "check"]
