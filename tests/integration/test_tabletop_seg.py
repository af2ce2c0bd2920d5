"""tabletop-seg on the simulator's rendered RGB-D: no identity oracle, only depth, colour, shape."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from pfea_cli import config
from pfea_cli.perception import engines
from pfea_cli.perception.grounding import GroundingError, ground
from pfea_cli.perception.tabletop_seg import PlaneError, TabletopSegmenter, fit_plane
from pfea_cli.rigs.sim_rig import make_rig, run_oracle
from pfea_cli.sim.tasks import get_task

CFG = config.replace(config.load(None), "perception", engine="tabletop-seg")
FOUND_M = 0.02
"""A view within this xy distance of a true object is that object."""


def _truth_point(t) -> tuple[float, float, float]:
    # xy of the body's origin (a triangle's AABB centre is not its centre), z of its AABB centre.
    return (*t.attributes["origin"][:2], t.position[2])


def _match(obs, truth):
    out = {}
    for t in truth:
        near = min(obs.objects, key=lambda v: math.dist(v.position[:2], _truth_point(t)[:2]))
        if math.dist(near.position[:2], _truth_point(t)[:2]) < FOUND_M:
            out[t.name] = near
    return out


@pytest.fixture(scope="module")
def frames(rendered_scene):
    # (frame, true views, camera) per scene, from tests/conftest.py; the perception settings
    # (CFG's tabletop-seg) do not change how a scene is built or rendered
    return {sid: rendered_scene(sid) for sid in (2, 3, 10)}


def _observe(frames, sid, depth=None):
    frame, truth, camera = frames[sid]
    det = TabletopSegmenter(lambda: frame, camera, CFG.perception)
    return det.observe_frame(frame.rgb, frame.depth if depth is None else depth), truth


@pytest.mark.parametrize("sid", [2, 3, 10])
def test_finds_every_block_bowl_plate_and_box(frames, sid):
    obs, truth = _observe(frames, sid)
    matched = _match(obs, truth)
    for t in truth:
        if t.category not in ("block", "bowl", "plate", "box"):
            continue
        assert t.name in matched, f"scene {sid}: {t.name} not found in {obs.names}"
        v = matched[t.name]
        assert v.category == t.category, (t.name, v.category)
        assert v.color == t.color, (t.name, v.color)
        assert math.dist(v.position, _truth_point(t)) < 0.01, (t.name, v.position, t.position)
        if t.category == "block":
            assert v.attributes["corners"] == t.attributes["sides"], (t.name, v.attributes)
            assert v.attributes["sides"] == t.attributes["sides"]
        else:
            assert v.is_container and len(v.attributes["footprint"]) >= 4
    assert len(set(obs.names)) == len(obs.names)


def test_labels_ground_the_phrases_the_tasks_use(frames):
    obs, _ = _observe(frames, 2)
    assert ground("hexagon block", obs).color == "green"
    assert ground("green block", obs).attributes["corners"] == 6
    assert ground("square block", obs).color == "red"
    assert ground("red block", obs).attributes["corners"] == 4
    assert ground("the triangle block", obs).color == "yellow"
    obs3, _ = _observe(frames, 3)
    assert ground("blue bowl", obs3).category == "bowl"
    assert ground("red block", obs3).category == "block"
    with pytest.raises(GroundingError):
        ground("bowl", obs3)  # three of them: ask back
    obs10, _ = _observe(frames, 10)
    assert ground("plate", obs10).color == "white"
    assert ground("box", obs10).category == "box"


def _degrade(depth: np.ndarray, seed: int) -> np.ndarray:
    """A real sensor's depth: 2 mm noise, 5 % dropouts, a dozen 12-pixel holes."""
    rng = np.random.default_rng(seed)
    d = depth + rng.normal(0, 0.002, depth.shape).astype(np.float32)
    d[rng.random(depth.shape) < 0.05] = 0
    for _ in range(12):
        v, u = rng.integers(0, depth.shape[0] - 12), rng.integers(0, depth.shape[1] - 12)
        d[v : v + 12, u : u + 12] = 0
    return d


@pytest.mark.parametrize("sid", [2, 3, 10])
def test_noisy_depth_with_holes_degrades_gracefully(frames, sid):
    frame, truth, _ = frames[sid]
    obs, _ = _observe(frames, sid, depth=_degrade(frame.depth, sid))
    matched = _match(obs, truth)
    assert len(matched) >= 0.8 * len(truth), (sorted(matched), [t.name for t in truth])
    assert len(obs.objects) <= len(truth) + 2, obs.names
    for name, v in matched.items():
        assert math.dist(v.position, _truth_point(next(t for t in truth if t.name == name))) < 0.02


def test_depth_with_no_table_is_a_one_line_error(frames):
    frame, _, camera = frames[2]
    det = TabletopSegmenter(lambda: frame, camera, CFG.perception)
    with pytest.raises(PlaneError, match="depth"):
        det.observe_frame(frame.rgb, np.zeros_like(frame.depth))


def test_plane_fit_on_a_tilted_table():
    rng = np.random.default_rng(0)
    xy = rng.uniform(-0.5, 0.5, size=(5000, 2))
    z = 0.1 + 0.05 * xy[:, 0] - 0.02 * xy[:, 1] + rng.normal(0, 0.001, 5000)
    pts = np.c_[xy, z]
    pts[:500, 2] += 0.05  # objects on it
    plane = fit_plane(pts, 0.005)
    n = np.array([-0.05, 0.02, 1.0])
    assert np.allclose(plane.normal, n / np.linalg.norm(n), atol=0.01)
    assert abs(plane.z_at(0.2, 0.1) - (0.1 + 0.01 - 0.002)) < 0.002


def test_engine_registry_over_a_frame_source(frames):
    frame, _, camera = frames[3]
    source = SimpleNamespace(read=lambda: SimpleNamespace(rgb=frame.rgb, depth=frame.depth))
    det = engines.build("tabletop-seg", CFG, source.read, camera)
    assert det.name == "tabletop-seg" and len(det.observe().objects) == 6
    with pytest.raises(engines.EngineError, match="tabletop-seg"):
        engines.build("nope", CFG, source.read, camera)
    assert {"tabletop-seg", "owlv2", "owl-vit", "clip"} <= set(engines.FRAME_ENGINES)


@pytest.mark.slow
def test_scene3_oracle_succeeds_without_the_mask():
    task = get_task("p03")
    with make_rig(CFG, task.scene, 0) as rig:
        assert rig.detector.name == "tabletop-seg"
        results = run_oracle(rig, task)
        assert all(r.ok for r in results), [r.message for r in results]
        assert rig.goal_problems(task.goal) == []
        # The blocks now lie in the bowls: seen as objects of their own, not as part of a bowl.
        obs = rig.detector.observe()
        blocks = [v for v in obs.objects if v.category == "block"]
        bowls = {v.color: v for v in obs.objects if v.category == "bowl"}
        assert sorted(b.color for b in blocks) == ["blue", "green", "red"]
        for b in blocks:
            assert math.dist(b.position[:2], bowls[b.color].position[:2]) < 0.06
