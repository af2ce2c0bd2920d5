"""Pixel + depth -> world against the simulator's ground truth (the rendered scene 3)."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from pfea_cli.config import Config
from pfea_cli.rigs.sim_rig import make_detector
from pfea_cli.sim.scenes import build_scene
from pfea_cli.sim.world import Frame, World


@pytest.fixture(scope="module")
def world() -> Iterator[World]:
    w = build_scene(Config(), 3, seed=0)  # blocks and bowls: convex, upright objects
    yield w
    w.close()


@pytest.fixture(scope="module")
def frame(world: World) -> Frame:
    return world.render()


# ---------------------------------------------------------------- against the rendered scene


def test_table_pixels_deproject_onto_the_table_plane(world: World, frame: Frame) -> None:
    vs, us = np.nonzero(frame.seg == world.table)
    assert len(us) > 100_000  # the table fills most of the view
    pts = world.camera.deproject(us, vs, frame.depth[vs, us])
    assert np.abs(pts[:, 2]).max() < 0.005  # the table top is z = 0
    assert pts[:, 0].min() > -0.3 - 0.005 and pts[:, 0].max() < 1.1 + 0.005  # table: x -0.3..1.1
    assert np.abs(pts[:, 1]).max() < 0.9 + 0.005


def test_rendered_depth_matches_the_ray_plane_intersection(world: World, frame: Frame) -> None:
    """Ground truth for depth: each table pixel's ray meets the plane z = 0 at a depth (along the
    optical axis) computed from the camera model alone; the renderer's depth must agree."""
    vs, us = np.nonzero(frame.seg == world.table)
    idx = np.random.default_rng(1).choice(len(us), 500, replace=False)
    u, v = us[idx].astype(float), vs[idx].astype(float)
    i, T = world.camera.intrinsics, world.camera.cam_to_world
    rays = np.column_stack([(u - i.cx) / i.fx, (v - i.cy) / i.fy, np.ones_like(u)]) @ T[:3, :3].T
    true_depth = -T[2, 3] / rays[:, 2]  # camera-frame z of the ray is 1 per unit of depth
    np.testing.assert_allclose(frame.depth[vs[idx], us[idx]], true_depth, atol=0.005)


def test_sim_mask_positions_match_the_true_poses(world: World) -> None:
    obs = make_detector(world.cfg, world).observe()
    truth = {v.name: v for v in world.true_views()}
    assert set(obs.names) == set(truth)  # every object is seen
    for seen in obs.objects:
        true = truth[seen.name]
        err_xy = np.hypot(seen.position[0] - true.position[0], seen.position[1] - true.position[1])
        assert err_xy < 0.005, f"{seen.name}: {err_xy * 1000:.1f} mm off in xy"
        assert abs(seen.top_z - true.top_z) < 0.003, f"{seen.name}: top z off"
        if not seen.is_container:
            # Tops are what the camera sees: the visible box's xy extent matches the true one.
            np.testing.assert_allclose(seen.aabb_min[:2], true.aabb_min[:2], atol=0.006)
            np.testing.assert_allclose(seen.aabb_max[:2], true.aabb_max[:2], atol=0.006)
