"""`pfea bench --record failures|all`: a video of each failed (or every) episode, linked from
report.md next to its replay command.

Every episode is filmed while it runs (the recorder only notes states, sim/recorder.py); when it
ends, the video is rendered into `<out>/videos/` if it is wanted, else dropped. A crash is a
failure too: the film is a view of the world (world.views), so closing the world saves it.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from pfea_cli.agent.loop import AgentLoop
from pfea_cli.config import Config
from pfea_cli.sim.recorder import Recorder
from pfea_cli.sim.world import World

log = logging.getLogger(__name__)

MODES = ("none", "failures", "all")
VIDEO_DIR = "videos"
"""Folder of the videos, inside the bench's output folder (report.md links them relatively)."""


class EpisodeFilm:
    def __init__(self, cfg: Config, world: World, loop: AgentLoop, record: dict[str, Any]):
        out = Path(cfg.bench.out_dir) / VIDEO_DIR
        out.mkdir(parents=True, exist_ok=True)
        name = f"{record['task']}-{record['agent']}-t{record['trial']}-s{record['seed']}"
        self.relative = f"{VIDEO_DIR}/{name}.{cfg.record.format}"
        self.mode = cfg.record.bench
        self.record = record
        self.recorder = Recorder(world, Path(cfg.bench.out_dir) / self.relative, cfg.record)
        self._done = False

        def caption(line: str) -> None:
            world.caption = line

        loop.progress = loop.report = caption
        world.views.append(self)

    def finish(self) -> None:
        """Save the video if the mode wants this episode's, and say so in the record."""
        if self._done:
            return
        self._done = True
        if self.mode == "all" or not self.record.get("success"):
            try:
                self.recorder.save()
                self.record["video"] = self.relative
            except Exception as exc:  # noqa: BLE001 - a video is never worth the trial
                log.warning("video %s not written: %s", self.relative, exc)
        else:
            self.recorder.stop()

    # --- the world's View protocol: closing the world (also on a crash) finishes the film ---

    def add(self, *_: object) -> None:
        """Objects added later are in the world when the video is rendered."""

    def remove(self, *_: object) -> None:
        """Nothing to do: the video is rendered from the world as it is at the end."""

    def close(self) -> None:
        self.finish()


def film(cfg: Config, world: World, loop: AgentLoop, record: dict[str, Any]) -> EpisodeFilm | None:
    """A film of this episode when `[record] bench` asks for videos, else None."""
    if cfg.record.bench == "none":
        return None
    return EpisodeFilm(cfg, world, loop, record)
