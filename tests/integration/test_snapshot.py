"""`pfea snapshot` (rigs/snapshot.py): the boxes drawn for each perception engine that runs here
lie where the simulator's true poses project; an instruction marks what it moves and where."""

from __future__ import annotations

import numpy as np
import pytest

from pfea_cli import config as config_mod
from pfea_cli.config import Config
from pfea_cli.perception.overlay import PLAIN_RGB, SOURCE_RGB, TARGET_RGB
from pfea_cli.rigs.snapshot import take_snapshot
from pfea_cli.sim.scenes import build_scene


def _true_boxes(scene: int, seed: int) -> dict[str, tuple[float, float, float, float]]:
    """Each object's true 3D box projected into the scene camera (pixel min/max)."""
    with build_scene(Config(), scene, seed) as world:
        out = {}
        for v in world.true_views():
            (x0, y0, z0), (x1, y1, z1) = v.aabb_min, v.aabb_max
            corners = [(x, y, z) for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)]
            uv = world.camera.project(np.array(corners))[:, :2]
            out[v.name] = (*uv.min(axis=0), *uv.max(axis=0))
        return out


def _iou(a, b) -> float:
    w = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    h = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = w * h
    return inter / ((a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter)


@pytest.mark.parametrize("engine", ["sim-mask", "tabletop-seg"])
def test_boxes_lie_where_the_true_poses_project(engine):
    """Scene 3: the boxes overlap the true ones by 0.70 (the bowls, whose PyBullet boxes hold
    their 14-sided rims' corners) to 0.96 (the blocks) for both engines."""
    cfg = config_mod.replace(Config(), "perception", engine=engine)
    snap = take_snapshot(cfg, 3, 0)
    truth = _true_boxes(3, 0)
    assert len(snap.boxes) == len(truth) == 6
    for name, true_box in truth.items():
        best = max(snap.boxes, key=lambda b: _iou(b.box, true_box))
        assert _iou(best.box, true_box) >= 0.6, (name, best, true_box)
        cu, cv = (true_box[0] + true_box[2]) / 2, (true_box[1] + true_box[3]) / 2
        assert best.box[0] < cu < best.box[2] and best.box[1] < cv < best.box[3]
        if engine == "sim-mask":
            assert best.name == name
        # the box is drawn: its colour on the image along its top edge
        u0, v0, u1, _ = best.box
        edge = snap.image[v0, u0 + 2 : u1 - 2]
        assert (np.abs(edge.astype(int) - PLAIN_RGB).sum(axis=1) < 60).mean() > 0.5


def test_an_instruction_marks_what_moves_and_where():
    snap = take_snapshot(Config(), 3, 0, "put the red block in the blue bowl")
    roles = {b.name: b.role for b in snap.boxes}
    assert roles["red_block"] == "source"
    assert roles["blue_bowl"] == "target"
    assert {roles[n] for n in roles if n not in ("red_block", "blue_bowl")} == {""}
    assert "'the red block' -> red block" in snap.lines
    assert "'the blue bowl' -> blue bowl" in snap.lines
    assert any("pick_place(red block, blue bowl)" in line for line in snap.lines)
    red = next(b for b in snap.boxes if b.name == "red_block")
    bowl = next(b for b in snap.boxes if b.name == "blue_bowl")
    for box, colour in ((red, SOURCE_RGB), (bowl, TARGET_RGB)):
        u0, v0, u1, _ = box.box
        edge = snap.image[v0, u0 + 3 : u1 - 3]
        assert (np.abs(edge.astype(int) - colour).sum(axis=1) < 60).mean() > 0.5
    # the legend under the camera image lists the grounding
    assert snap.image.shape[0] > 480


def test_an_unknown_object_is_said_not_guessed():
    snap = take_snapshot(Config(), 3, 0, "put the pear in the blue bowl")
    assert not any(b.role == "source" for b in snap.boxes)
    assert any(line.startswith("pfea would say:") for line in snap.lines)
