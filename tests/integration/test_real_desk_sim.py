"""The paper's real-world desk in the simulator: scene 11 keeps the desk mat as a static fixture
flush with the table, and its tasks run (the catalog, suite and parser checks are
tests/unit/test_real_desk.py)."""

from __future__ import annotations

import pybullet as p
import pytest

from pfea_cli.config import Config
from pfea_cli.rigs.sim_rig import make_rig, run_oracle
from pfea_cli.sim.tasks import get_task


def test_scene_11_keeps_the_mat_with_the_table_and_its_tasks_run() -> None:
    with make_rig(Config(), 11, 0) as rig:
        w = rig.world
        assert set(w.fixtures) == {"desk_mat"}
        names = {v.name for v in w.true_views()}
        assert "desk_mat" not in names and {"binder_clip", "stapler", "box"} <= names
        assert "desk_mat" not in {v.name for v in rig.detector.observe().objects}
        body = w.fixtures["desk_mat"]
        assert p.getDynamicsInfo(body, -1, physicsClientId=w.cid)[0] == 0.0  # static
        lo, hi = p.getAABB(body, physicsClientId=w.cid)
        assert hi[2] == pytest.approx(0.0005, abs=0.002)  # flush with the table top
        task = get_task("r01")
        results = run_oracle(rig, task)
        assert all(r.ok for r in results)
        assert rig.goal_problems(task.goal) == []
