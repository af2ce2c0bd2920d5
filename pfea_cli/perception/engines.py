"""Perception engines by name (`[perception] engine`), for the simulator and for real cameras.

`build(name, cfg, read, camera)` builds an engine over any RGB-D frame source (a RealSense,
recorded frames, the simulator's renders). `sim-mask` is built by rigs/sim_rig.py: it needs the
simulator's segmentation. Model-backed engines import torch/transformers only when built.
bench/perception.py measures an engine on the simulator's scenes (`pfea perception-bench`).
"""

from __future__ import annotations

import logging
from collections.abc import Callable

from pfea_cli.config import Config
from pfea_cli.perception.camera import CameraModel
from pfea_cli.perception.detect import Detector

log = logging.getLogger(__name__)


class EngineError(ValueError):
    pass


def _tabletop(cfg: Config, read: Callable[[], object], camera: CameraModel) -> Detector:
    from pfea_cli.perception.tabletop_seg import TabletopSegmenter

    return TabletopSegmenter(read, camera, cfg.perception)


def _open_vocab(kind: str) -> Callable[[Config, Callable[[], object], CameraModel], Detector]:
    def make(cfg: Config, read: Callable[[], object], camera: CameraModel) -> Detector:
        from pfea_cli.perception.open_vocab import make_open_vocab

        return make_open_vocab(kind, cfg.perception, read, camera)

    return make


FRAME_ENGINES: dict[str, Callable[[Config, Callable[[], object], CameraModel], Detector]] = {
    "tabletop-seg": _tabletop,
    "owlv2": _open_vocab("owlv2"),
    "owl-vit": _open_vocab("owl-vit"),
    "clip": _open_vocab("clip"),
}
"""Engines that need only RGB-D frames and the camera model (real cameras and the simulator)."""


def build(name: str, cfg: Config, read: Callable[[], object], camera: CameraModel) -> Detector:
    """The engine `name` over a frame source whose `read()` gives `.rgb` and `.depth` (metres)."""
    if name not in FRAME_ENGINES:
        raise EngineError(
            f"unknown perception engine '{name}' for a camera; known: {', '.join(FRAME_ENGINES)} "
            "(set [perception] engine)"
        )
    return FRAME_ENGINES[name](cfg, read, camera)
