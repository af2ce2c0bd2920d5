"""tabletop-seg recognition on the simulator's renders: names from measurements only (the
segmentation buffer is never read), stacks of look-alike letter blocks, and teaching by voice."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from pfea_cli import config
from pfea_cli.config import Config
from pfea_cli.knowledge import catalog
from pfea_cli.language.teaching import teach_request
from pfea_cli.perception.tabletop_seg import TabletopSegmenter
from pfea_cli.perception.teach import reply, teach_detector
from pfea_cli.rigs.sim_rig import make_rig, run_oracle
from pfea_cli.sim.tasks import get_task
from pfea_cli.sim.world import World

CFG = config.replace(config.load(None), "perception", engine="tabletop-seg")


@dataclass
class Blind:
    """A frame with only what a real RGB-D camera gives: touching `.seg` fails the test."""

    rgb: np.ndarray
    depth: np.ndarray

    @property
    def seg(self) -> np.ndarray:
        raise AssertionError("tabletop-seg read the simulator's segmentation buffer")


def _at(view, truth) -> bool:
    x, y = view.position[:2]
    lo, hi = truth.aabb_min, truth.aabb_max
    return lo[0] - 0.01 <= x <= hi[0] + 0.01 and lo[1] - 0.01 <= y <= hi[1] + 0.01


@pytest.mark.parametrize("sid", range(1, 11))
def test_every_object_is_named_from_measurements_alone(rendered_scene, sid):
    frame, truth, camera = rendered_scene(sid)
    blind = Blind(frame.rgb, frame.depth)
    det = TabletopSegmenter(lambda: blind, camera, CFG.perception)
    obs = det.observe()
    for t in truth:
        view = obs.find(t.name)
        assert view is not None, f"scene {sid}: no {t.name} in {obs.names}"
        assert _at(view, t), (t.name, view.position, t.position)
        assert view.category == t.category and view.label == t.label
        assert view.attributes["readings"][0][0] == t.name
    assert len(obs.objects) == len(truth), obs.names


@pytest.mark.slow
def test_a_stack_of_lookalike_letter_blocks_keeps_every_name():
    task = get_task("p01")  # four tan 4 cm cubes: only the printed letter tells them apart
    with make_rig(CFG, task.scene, 0) as rig:
        before = {v.name: v.attributes.get("letter") for v in rig.detector.observe().objects}
        assert before["letter_a"] == "A" and before["letter_p"] == "P"
        results = run_oracle(rig, task)
        assert all(r.ok for r in results), [r.message for r in results]
        assert rig.goal_problems(task.goal) == []
        obs = rig.detector.observe()
        letters = sorted((v for v in obs.objects if v.category == "letter"), key=lambda v: v.top_z)
        assert [v.name for v in letters] == ["letter_a", "letter_f", "letter_h", "letter_p"]
        for low, high in zip(letters, letters[1:]):
            assert math.dist(low.position[:2], high.position[:2]) < 0.02
            assert abs(high.aabb_min[2] - low.aabb_max[2]) < 0.01  # each rests on the one below


def test_teaching_by_voice_then_recognising_it_among_others(tmp_path, rendered_scene):
    cfg = config.replace(CFG, "perception", user_catalog=str(tmp_path / "taught.json"),
                         recognise="taught")  # fmt: skip
    with World(Config()) as world:  # the cookie alone in front of the camera
        world.add(catalog.get("cookie"), 0.55, 0.05, 0.3)
        world.settle()
        frame = world.render()
        det = TabletopSegmenter(lambda: Blind(frame.rgb, frame.depth), world.camera,
                                cfg.perception)  # fmt: skip
        words = teach_request("This is my lucky coin.")
        assert words == "lucky coin"
        taught = teach_detector(det, words)
    assert taught.name == "lucky_coin" and taught.category == "object"
    assert reply(taught).startswith("Got it: this is your lucky coin (tan, 6 by 6 cm")
    frame6, truth, camera = rendered_scene(6)
    later = TabletopSegmenter(lambda: Blind(frame6.rgb, frame6.depth), camera, cfg.perception)
    obs = later.observe()
    coin = obs.find("lucky_coin")
    assert coin is not None, obs.names
    assert _at(coin, next(t for t in truth if t.name == "cookie"))
    # Only taught things are recognised: the rest are described, not named.
    assert all(not v.attributes.get("recognised") for v in obs.objects if v is not coin)
