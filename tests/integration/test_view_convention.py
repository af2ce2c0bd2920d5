"""The user's view of the table, checked against rendered frames: with the default camera an
object at larger world y appears further right in the image (larger u), one at larger x lower in
it (larger v: nearer the camera, 'in front'). Fixtures (the desk mat) are never scene objects."""

from __future__ import annotations

import numpy as np

from pfea_cli.config import Config
from pfea_cli.knowledge import goals
from pfea_cli.knowledge.geometry import DEFAULT_VIEW, on_table, view_from_cam_to_world
from pfea_cli.rigs.sim_rig import make_detector
from pfea_cli.sim.scenes import build_scene


def test_default_view_matches_the_rendered_image() -> None:
    cfg = Config()
    with build_scene(cfg, 4, 0) as world:
        frame = world.render()
        truth = world.true_views()
        where = {}
        for v in truth:
            vs, us = np.nonzero(frame.seg == world.bodies[v.name])
            assert len(us) > 100, f"the {v.name} is not in view"
            where[v.name] = (v.position[0], v.position[1], us.mean(), vs.mean())
        assert view_from_cam_to_world(world.camera.cam_to_world) == DEFAULT_VIEW
    names = sorted(where)
    for a in names:
        for b in names:
            xa, ya, ua, va = where[a]
            xb, yb, ub, vb = where[b]
            if ya > yb + 0.05:  # further right in the world -> further right in the image
                assert ua > ub, (a, b)
            if xa > xb + 0.05:  # nearer the camera -> lower in the image
                assert va > vb, (a, b)
    # The goal predicates read the same: whatever is 'rightmost' is furthest right in the image.
    (rightmost,) = goals.select(truth, "all,rightmost")
    assert where[rightmost.name][2] == max(u for n, (_, _, u, _) in where.items() if n != "plate")


def test_fixtures_are_never_scene_objects() -> None:
    cfg = Config()
    with build_scene(cfg, 11, 0) as world:
        assert "desk_mat" in world.fixtures
        truth = world.true_views()
        seen = make_detector(cfg, world).observe()
        with_mat = world.true_views(fixtures=True)
    assert "desk_mat" not in {v.name for v in truth}
    assert "desk_mat" not in seen.names
    # The goal checker may be given the furniture ('put the marker on the mat'): it is never one
    # of 'all', never 'the leftmost', and what lies on it still stands on the table.
    mat = next(v for v in with_mat if v.name == "desk_mat")
    assert mat.attributes["fixture"] and mat.aabb_max[2] < 0.01
    assert goals.select(with_mat, "all") == goals.select(truth, "all")
    assert goals.select(with_mat, "leftmost") == goals.select(truth, "leftmost")
    on_mat = [v for v in truth if goals.holds(with_mat, [{"pred": "on", "objects": v.name,
                                                        "base": "desk_mat"}])]  # fmt: skip
    assert on_mat, "some objects start on the mat"
    assert all(on_table(v, with_mat) for v in on_mat if v.name != "box")
