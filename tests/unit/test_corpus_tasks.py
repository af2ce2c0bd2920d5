"""Issue 12's task format (expect / expect_words / tags, the new clause fields) and the corpus
suite. The held-out part is only ever loaded and counted here, never printed."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import pytest

from pfea_cli.config import Config
from pfea_cli.knowledge import goals
from pfea_cli.sim.scenes import SceneError, build_scene
from pfea_cli.sim.tasks import (
    CORPUS_DIR,
    TaskError,
    corpus_tasks,
    get_task,
    load_task_paths,
    load_tasks,
    parse_tasks,
    suite_tasks,
)

REFUSE = """[[task]]
id = "r1"
scene = 4
instruction = "Put the lemon on the plate."
goal = []
expect = "refuse"
expect_words = ["lemon"]
tags = ["refuse"]

[[task]]
id = "n1"
scene = 4
instruction = "Put the apple left of the cup."
goal = [{ pred = "left_of", objects = "apple", reference = ["cup", "plate"] },
        { pred = "unmoved", objects = ["pear"], at = { pear = [0.4, 0.1] } },
        { pred = "in", objects = "category:fruit", container = "plate", count = 2 }]
"""


def test_expect_tasks_and_new_clauses_load() -> None:
    r1, n1 = parse_tasks(REFUSE, "mine.toml")
    assert (r1.expect, r1.expect_words, r1.tags, r1.goal) == ("refuse", ("lemon",), ("refuse",), ())
    assert n1.expect == "" and n1.goal[0]["reference"] == ["cup", "plate"]
    assert n1.goal[2]["count"] == 2


def second(old: str, new: str) -> str:
    head, tail = REFUSE.split('id = "n1"\n')
    assert old in tail
    return head + 'id = "n1"\n' + tail.replace(old, new, 1)


def first(old: str, new: str) -> str:
    assert old in REFUSE
    return REFUSE.replace(old, new, 1)


@pytest.mark.parametrize(
    "text, line, tid, message",
    [
        (first('expect = "refuse"', 'expect = "maybe"'), 2, "r1", "expect must be one of refuse"),
        (first('expect = "refuse"\n', ""), 2, "r1", "an empty list only with expect"),
        (first("goal = []", 'goal = [{ pred = "unmoved", objects = "all" }]'), 2, "r1",
         "must have goal = \\[\\]"),
        (first('expect_words = ["lemon"]', "expect_words = [1]"), 2, "r1", "list of words"),
        (first('tags = ["refuse"]', 'tags = "refuse"'), 2, "r1", "tags must be a list"),
        (second("count = 2", "count = -2"), 11, "n1", "count must be a whole number"),
        (second(', reference = ["cup", "plate"]', ""), 11, "n1",
         "needs 'reference'"),
        (second("at = { pear = [0.4, 0.1] }", "at = { pear = [0.4] }"), 11, "n1",
         r"at.pear must be \[x, y\]"),
        (second("objects = \"apple\"", "objects = \"apple\", top = \"cup\""), 11, "n1",
         "unknown field"),
        (REFUSE + 'expect_words = ["x"]\n', 11, "n1",
         "expect_words needs expect"),
    ],
)  # fmt: skip
def test_format_errors_name_file_line_and_task(text, line, tid, message) -> None:
    with pytest.raises(TaskError, match=message) as err:
        parse_tasks(text, "mine.toml")
    assert str(err.value).startswith(f"mine.toml:{line}: task '{tid}'"), str(err.value)


def test_task_paths_take_files_and_folders(tmp_path: Path) -> None:
    (tmp_path / "corpus" / "a").mkdir(parents=True)
    (tmp_path / "corpus" / "a" / "one.toml").write_text(REFUSE)
    other = tmp_path / "two.toml"
    other.write_text(REFUSE.replace('"r1"', '"r2"').replace('"n1"', '"n2"'))
    a = tmp_path / "corpus" / "a"
    tasks = load_task_paths(f"{a},{other}")
    assert [(t.id, t.part) for t in tasks] == [("r1", "a"), ("n1", "a"), ("r2", ""), ("n2", "")]
    assert [t.part for t in load_tasks(tmp_path / "corpus")] == ["a", "a"]  # folders of parts
    with pytest.raises(TaskError, match="task id 'r1' appears twice"):
        load_task_paths(f"{a},{a / 'one.toml'}")
    (tmp_path / "empty").mkdir()
    with pytest.raises(TaskError, match="holds no task files"):
        load_tasks(tmp_path / "empty")


def test_the_corpus_suite_has_both_parts() -> None:
    tasks = suite_tasks("corpus")
    assert tasks == corpus_tasks()
    parts = Counter(t.part for t in tasks)
    assert parts == {"tuned": 546, "heldout": 156}
    for t in tasks:
        assert bool(t.expect) == (not t.goal)
    expects = Counter(t.expect for t in tasks if t.part == "tuned")
    assert expects == {"": 428, "refuse": 70, "ask": 48}
    assert get_task("c04-016").scene == 4  # pfea run --task finds corpus tasks too
    assert len(list(CORPUS_DIR.glob("*/*.toml"))) == 45


@pytest.mark.slow
def test_every_corpus_goal_resolves_on_its_scene() -> None:
    """No GoalError on the starting layout (seed 0): names, selectors and references all exist.
    Only counts are reported, so nothing of the held-out part is shown."""
    by_scene: dict[tuple, list] = {}
    for t in corpus_tasks():
        if t.goal:
            by_scene.setdefault((t.scene, tuple(sorted(t.replace.items()))), []).append(t)
    bad: Counter = Counter()
    for (scene, replace), tasks in by_scene.items():
        initial = first_layout(scene, dict(replace))
        for t in tasks:
            try:
                goals.check(initial, t.goal, initial=initial)
            except goals.GoalError as exc:
                bad[t.part] += 1
                if t.part == "tuned":
                    bad[f"{t.id}: {exc}"] += 1
    assert not bad, sorted(bad)


def first_layout(scene: int, replace: dict[str, str]):
    """The true views of the first seed whose layout fits (a long object can crowd a scene)."""
    for seed in range(200):
        try:
            with build_scene(Config(), scene, seed, replace=replace) as world:
                return world.true_views(fixtures=True)
        except SceneError:
            continue
    raise AssertionError(f"scene {scene} with {replace} never fits on the table")
