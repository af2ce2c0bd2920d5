"""The paper's real-world desk as data: catalog fixture (desk mat), scene 11's layout, the `real`
suite (Table "real_data"), and the rules parser on its instructions (scene 11 in the simulator is
tests/integration/test_real_desk_sim.py)."""

from __future__ import annotations

import pytest

from pfea_cli.bench import report
from pfea_cli.knowledge import catalog
from pfea_cli.language.frames import Place
from pfea_cli.language.parser import parse
from pfea_cli.sim.scenes import TABLE_X, get_scene, layout
from pfea_cli.sim.tasks import TaskError, find_task, real_tasks, suite_tasks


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
    (action,) = parse(text).actions
    assert isinstance(action, Place) and action.relation == "in"
    assert "box" in action.dest[0].named() | set(action.dest[0].categories)
    assert action.objects.generic and [x.named() for x in action.objects.exclude] == [{"stapler"}]


def test_everything_on_the_table_parses() -> None:
    (action,) = parse("Put everything on the table in the box").actions
    assert isinstance(action, Place)
    assert "box" in action.dest[0].named() | set(action.dest[0].categories)
    assert action.objects.generic and action.objects.location == "table"
