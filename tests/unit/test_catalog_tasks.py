"""The catalog, scenes and tasks as data: the paper's suite loads, malformed files are clear errors
with the line, and `pfea scenes` / `pfea tasks` list them."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from pfea_cli.cli.main import app
from pfea_cli.knowledge import catalog as catalog_mod
from pfea_cli.knowledge.catalog import CatalogError, load_catalog
from pfea_cli.sim.scenes import SceneError, get_scene, layout, scenes
from pfea_cli.sim.tasks import TaskError, get_task, load_tasks, paper_tasks, parse_tasks
from tests.support.cli import flat

# ---------------------------------------------------------------- catalog


def test_the_catalog_covers_the_papers_categories() -> None:
    cat = catalog_mod.catalog()
    by_category: dict[str, list] = {}
    for e in cat.values():
        by_category.setdefault(e.category, []).append(e)
    assert {"letter", "block", "bowl", "fruit", "plate", "snack", "daily", "tool", "box"} <= set(
        by_category
    )
    assert {e.sides for e in by_category["block"] if e.shape == "prism"} >= {3, 4, 5, 6, 8}
    assert all(e.letter and e.symmetric is not None for e in by_category["letter"])
    assert all(e.container for e in by_category["bowl"] + by_category["plate"] + by_category["box"])


def write_catalog(tmp_path: Path, objects: str) -> Path:
    p = tmp_path / "catalog.toml"
    p.write_text("[colors]\nred = [1.0, 0.0, 0.0]\n\n" + objects, encoding="utf-8")
    return p


GOOD = '[objects.cube]\nlabel = "cube"\ncategory = "block"\ncolor = "red"\nshape = "box"\n'


@pytest.mark.parametrize(
    "extra, message",
    [
        ("weight = 3\n", r"'cube': unknown field\(s\) \['weight'\]"),
        ('shape = "blob"\n', "shape 'blob' is not one of"),
        ('color = "mauve"\n', "colour 'mauve' is not in"),
        ('shape = "prism"\n', "a prism needs 'sides'"),
    ],
)
def test_catalog_errors_name_the_object_and_field(tmp_path: Path, extra: str, message: str) -> None:
    key = extra.split(" =")[0]
    body = "".join(line + "\n" for line in GOOD.splitlines() if not line.startswith(key + " "))
    with pytest.raises(CatalogError, match=message):
        load_catalog(write_catalog(tmp_path, body + extra))


def test_catalog_missing_field_and_bad_toml(tmp_path: Path) -> None:
    assert set(load_catalog(write_catalog(tmp_path, GOOD))) == {"cube"}
    with pytest.raises(CatalogError, match="'cube' needs 'label'"):
        load_catalog(write_catalog(tmp_path, GOOD.replace('label = "cube"\n', "")))
    with pytest.raises(CatalogError, match="line 5"):
        load_catalog(write_catalog(tmp_path, "[objects.cube]\nlabel = \n"))


def test_unknown_object_lists_the_known_ones() -> None:
    with pytest.raises(CatalogError, match="unknown object 'dragonfruit'; known: .*apple"):
        catalog_mod.get("dragonfruit")


# ---------------------------------------------------------------- scenes


def test_eleven_scenes_of_known_objects() -> None:
    all_scenes = scenes()
    assert list(all_scenes) == list(range(1, 12))  # the paper's 10 + its real desk
    for s in all_scenes.values():
        assert s.objects and all(catalog_mod.get(n) for n in s.objects)
    with pytest.raises(SceneError, match="no scene 12"):
        get_scene(12)


@pytest.mark.parametrize("sid", range(1, 12))
def test_layouts_are_seeded_and_never_overlap(sid: int) -> None:
    names = tuple(n for n in get_scene(sid).objects if not catalog_mod.get(n).fixture)
    for seed in range(3):
        poses = layout(names, seed)
        assert poses == layout(names, seed)  # the seed fixes the layout
        assert set(poses) == set(names)
        for a in names:
            for b in names:
                if a < b:
                    ra = math.hypot(*catalog_mod.get(a).footprint_m) / 2
                    rb = math.hypot(*catalog_mod.get(b).footprint_m) / 2
                    gap = math.dist(poses[a][:2], poses[b][:2]) - ra - rb
                    assert gap > 0, f"scene {sid} seed {seed}: {a} overlaps {b}"
    assert layout(names, 0) != layout(names, 1)


# ---------------------------------------------------------------- tasks


def test_the_papers_twenty_tasks() -> None:
    tasks = paper_tasks()
    assert len(tasks) == 20 and len({t.id for t in tasks}) == 20
    assert sum(t.prompted for t in tasks) == 10
    assert all(t.oracle and t.goal for t in tasks)
    assert {t.scene for t in tasks} == set(range(1, 11))
    assert get_task("p03").instruction == "Place each block into the bowl that matches its color"
    with pytest.raises(TaskError, match="no task 'p99'"):
        get_task("p99")


TASK_FILE = """\
# my tasks
[[task]]
id = "mine1"
scene = 3
instruction = "Put the red block in the blue bowl"
goal = [{ pred = "in", objects = "red_block", container = "blue_bowl" }]

[[task]]
id = "mine2"
scene = 3
instruction = "Put the green block in the red bowl"
goal = [{ pred = "in", objects = "green_block", container = "red_bowl" }]
"""
SECOND_TASK_LINE = 9  # where `id = "mine2"` is


def test_a_user_task_file_loads(tmp_path: Path) -> None:
    p = tmp_path / "mine.toml"
    p.write_text(TASK_FILE)
    tasks = load_tasks(p)
    assert [t.id for t in tasks] == ["mine1", "mine2"]
    assert tasks[0].prompted is False and tasks[0].oracle == ()
    with pytest.raises(TaskError, match="not found"):
        load_tasks(tmp_path / "missing.toml")


def broken(old: str, new: str) -> str:
    """TASK_FILE with the second task's `old` line replaced."""
    head, tail = TASK_FILE.split('id = "mine2"\n')
    assert old in tail
    return head + 'id = "mine2"\n' + tail.replace(old, new, 1)


@pytest.mark.parametrize(
    "text, message",
    [
        (broken("scene = 3", "scene = 3\ncolour = 1"), r"unknown field\(s\) \['colour'\]"),
        (broken('goal = [{ pred = "in", objects = "green_block", container = "red_bowl" }]', ""),
         "missing 'goal'"),
        (broken('pred = "in"', 'pred = "inside"'), "needs pred = one of in, not_in, on"),
        (broken('container = "red_bowl"', 'container = "red_bowl", bowl = 1'),
         r"unknown field\(s\) \['bowl'\]"),
        (broken("scene = 3", "scene = 42"), "no scene 42"),
        (broken("scene = 3", 'scene = "three"'), "invalid literal"),
        (broken('goal = [{ pred = "in", objects = "green_block", container = "red_bowl" }]',
                "goal = []"), "non-empty list"),
        (TASK_FILE.replace("mine2", "mine1"), "duplicate id"),
    ],
)  # fmt: skip
def test_task_file_errors_name_the_task_and_line(text: str, message: str) -> None:
    with pytest.raises(TaskError, match=message) as err:
        parse_tasks(text, "mine.toml")
    first = str(err.value).splitlines()[0]
    assert first == str(err.value)  # one line
    if "duplicate" not in message:
        assert first.startswith(f"mine.toml:{SECOND_TASK_LINE}: task 'mine2'"), first


def test_task_file_toml_syntax_error_names_the_line() -> None:
    with pytest.raises(TaskError, match=r"mine.toml: .*line 4"):
        parse_tasks('[[task]]\nid = "x"\nscene = 3\ninstruction = "unterminated\n', "mine.toml")
    with pytest.raises(TaskError, match=r"no \[\[task\]\] tables"):
        parse_tasks('[task]\nid = "x"\n', "mine.toml")


# ---------------------------------------------------------------- pfea scenes / pfea tasks


def test_cli_scenes_table_and_json() -> None:
    r = CliRunner().invoke(app, ["scenes"])
    assert r.exit_code == 0, r.output
    assert "11 scenes" in r.output and "blocks and bowls" in flat(r.output)
    r = CliRunner().invoke(app, ["scenes", "--json"])
    data = json.loads(r.stdout)
    assert [s["id"] for s in data] == list(range(1, 12))
    assert "red_bowl" in data[2]["objects"]


def test_cli_tasks_table_and_json() -> None:
    r = CliRunner().invoke(app, ["tasks"])
    assert r.exit_code == 0, r.output
    assert "20 tasks" in r.output
    assert all(t.id in r.output for t in paper_tasks())  # cells wrap: look for the ids only
    data = json.loads(CliRunner().invoke(app, ["tasks", "--json"]).stdout)
    assert len(data) == 20 and sum(t["prompted"] for t in data) == 10
    p02 = next(t for t in data if t["id"] == "p02")
    assert p02["goal_summary"].startswith("stack hexagon_block, pentagon_block")


def test_cli_tasks_from_a_file(tmp_path: Path) -> None:
    p = tmp_path / "mine.toml"
    p.write_text(TASK_FILE)
    data = json.loads(CliRunner().invoke(app, ["tasks", "--file", str(p), "--json"]).stdout)
    assert [t["id"] for t in data] == ["mine1", "mine2"]


def test_cli_malformed_task_file_is_one_line_with_exit_2(tmp_path: Path) -> None:
    p = tmp_path / "bad.toml"
    p.write_text(broken('pred = "in"', 'pred = "inside"'))
    r = CliRunner().invoke(app, ["tasks", "--file", str(p)])
    assert r.exit_code == 2
    assert re.search(rf"error: .*bad\.toml:{SECOND_TASK_LINE}: task 'mine2'", flat(r.output))
    assert "Traceback" not in r.output
