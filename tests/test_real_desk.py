"""The paper's real-world desk in the simulator: catalog fixture (desk mat), scene 11, the `real`
suite (Table "real_data"), and the rules parser on its instructions."""

from __future__ import annotations

import pybullet as p
import pytest

from pfea_cli.bench import report
from pfea_cli.config import Config
from pfea_cli.knowledge import catalog
from pfea_cli.language.grammar import parse
from pfea_cli.rigs.sim_rig import make_rig, run_oracle
from pfea_cli.sim.scenes import TABLE_X, get_scene, layout
from pfea_cli.sim.tasks import TaskError, find_task, get_task, real_tasks, suite_tasks


def test_desk_mat_is_a_fixture_and_the_desk_items_are_objects() -> None:
    mat = catalog.get("desk_mat")
    assert mat.fixture and not mat.container and mat.color == "black"
    for name in ("binder_clip", "stapler", "eraser", "tape_roll", "marker"):
        e = catalog.get(name)
        assert not e.fixture and e.category == "stationery"
    assert "iron clip" in catalog.get("binder_clip").aliases


def test_layout_puts_the_mat_under_the_objects_at_the_middle() -> None:
    poses = layout(get_scene(11).objects, seed=3)
    assert poses["desk_mat"] == pytest.approx(((TABLE_X[0] + TABLE_X[1]) / 2, 0.0, 0.0))
    assert set(poses) == set(get_scene(11).objects)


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


def test_real_suite_has_the_four_paper_tasks_with_their_numbers() -> None:
    tasks = real_tasks()
    assert [t.id for t in tasks] == ["r01", "r02", "r03", "r04"]
    assert all(t.scene == 11 and "planning" not in t.paper for t in tasks)
    assert [t.paper["pfea"] for t in tasks] == [0.80, 0.65, 0.70, 0.60]
    assert suite_tasks("real") == tasks
    with pytest.raises(TaskError, match="known: paper, real"):
        suite_tasks("nope")
    assert find_task("Everything but the stapler goes in the box.", 11) == tasks[3]


def test_report_has_a_real_total_with_the_paper_numbers() -> None:
    recs = [
        {
            "task": t.id,
            "trial": 0,
            "agent": "pfea",
            "seed": 0,
            "success": True,
            "score": 1.0,
            "planning_success": True,
            "attempts": 1,
            "wall_s": 1.0,
            "stages_ms": {},
        }
        for t in real_tasks()
    ]
    md = report.markdown(recs, list(real_tasks()), ["pfea"], 1.0, "pfea bench --suite real")
    assert "**Real total**" in md and "| 68% |" in md and "4 real tasks" in md
    assert "Ten" not in md


@pytest.mark.parametrize(
    "text",
    ["Everything but the stapler goes in the box", "everything except the stapler go into the box"],
)
def test_subject_first_go_sentences_parse(text: str) -> None:
    (intent,) = parse(text)
    assert intent.kind == "place" and intent.dest == "the box"
    assert intent.objects.everything and intent.objects.exclude_names == ("stapler",)


def test_everything_on_the_table_parses() -> None:
    (intent,) = parse("Put everything on the table in the box")
    assert intent.objects.everything and intent.dest == "the box"
