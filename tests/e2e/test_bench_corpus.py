"""Bench scoring for issue 12: refuse / ask tasks, the false-Done metric, the initial state
passed to the goal check, and a corpus-shaped run whose held-out part stays in aggregate."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from pfea_cli.bench import report
from pfea_cli.bench.scoring import judge, moved_objects, names_word
from pfea_cli.cli.main import app
from pfea_cli.messages import ObjectView
from pfea_cli.sim.tasks import get_task, parse_tasks


def box(name, x, y, z0=0.0) -> ObjectView:
    return ObjectView(name, name, "fruit", "red", (x, y, z0 + 0.02), (x - 0.02, y - 0.02, z0),
                      (x + 0.02, y + 0.02, z0 + 0.04), attributes={"container": False})  # fmt: skip


TASKS = parse_tasks(
    """[[task]]
id = "refuse"
scene = 4
instruction = "Put the lemon on the plate."
goal = []
expect = "refuse"
expect_words = ["lemon"]

[[task]]
id = "ask"
scene = 5
instruction = "put the apple on the plate"
goal = []
expect = "ask"
expect_words = ["plate"]

[[task]]
id = "ask-nothing"
scene = 1
instruction = "put it in the box"
goal = []
expect = "ask"

[[task]]
id = "left"
scene = 4
instruction = "Put the apple left of the cup."
goal = [{ pred = "left_of", objects = "apple", reference = "cup" },
        { pred = "unmoved", objects = ["cup"] }]
""",
    "mine.toml",
)
REFUSE, ASK, ASK_NOTHING, LEFT = TASKS
START = [box("cup", 0.5, 0.0), box("apple", 0.6, 0.2)]


def test_words_are_matched_at_word_starts() -> None:
    assert names_word("I don't see any Lemons here", "lemon")
    assert not names_word("a pineapple", "apple")
    assert names_word("Which plate: the red plate or the white plate?", "PLATE")


def test_moved_objects_measures_xy_from_the_start() -> None:
    later = [box("cup", 0.5, 0.029), box("apple", 0.5, -0.1)]
    assert [n for n, _ in moved_objects(START, later)] == ["apple"]
    assert moved_objects(START, later[:1])[0][0] == "apple"  # vanished counts as moved


def test_a_refusal_that_names_the_problem_succeeds() -> None:
    out = judge(REFUSE, False, "I don't see a lemon.", [], START, START)
    assert out.success and not out.false_done and out.problems == ()
    out = judge(REFUSE, False, "I can't do that.", [], START, START)
    assert not out.success and out.problems == ("the reply does not name 'lemon'",)


def test_a_refusal_fails_when_something_moved_or_success_was_claimed() -> None:
    pushed = [box("cup", 0.5, 0.0), box("apple", 0.6, 0.25)]
    out = judge(REFUSE, False, "no lemon here", [], START, pushed)
    assert not out.success and out.problems == ("the apple moved 0.05 m",)
    out = judge(REFUSE, True, "Done: the lemon is on the plate.", [], START, START)
    assert not out.success and out.false_done  # any claimed success on a refuse task
    assert "it reported success; it should refuse" in out.problems


def test_ask_tasks_need_a_question_or_the_words() -> None:
    assert judge(ASK, False, "Cancelled; nothing moved.", ["Which plate: red or white?"],
                 START, START).success  # fmt: skip
    assert judge(ASK, False, "which plate do you mean?", [], START, START).success
    out = judge(ASK, False, "Cancelled; nothing moved.", ["Which one?"], START, START)
    assert out.problems == ("the reply does not name 'plate'",)
    assert judge(ASK_NOTHING, False, "Cancelled.", ["What should I put in the box?"],
                 START, START).success  # fmt: skip
    out = judge(ASK_NOTHING, False, "I have no steps for that.", [], START, START)
    assert out.problems == ("it asked no question",)


def test_false_done_is_a_claimed_success_the_truth_denies() -> None:
    right = [box("cup", 0.5, 0.0), box("apple", 0.6, 0.2)]  # the apple is in front, not left
    out = judge(LEFT, True, "Done: the apple is left of the cup.", [], START, right)
    assert not out.success and out.false_done
    assert out.problems[0].startswith("the apple is not left of the cup")
    left = [box("cup", 0.5, 0.0), box("apple", 0.5, -0.1)]
    assert judge(LEFT, True, "Done.", [], START, left) == judge(LEFT, True, "", [], START, left)
    assert judge(LEFT, True, "Done.", [], START, left).success
    out = judge(LEFT, False, "I gave up.", [], START, right)
    assert not out.success and not out.false_done  # failing honestly is not a false Done


def test_the_paper_table_has_a_false_done_column() -> None:
    rec = {"task": "u10a", "trial": 0, "agent": "pfea", "seed": 1, "success": False,
           "false_done": True, "score": 0.0, "planning_success": False, "attempts": 1,
           "wall_s": 1.0, "problems": ["x"], "stages_ms": {},
           "message": "Done: it is there."}  # fmt: skip
    md = report.markdown([rec], [get_task("u10a")], ["pfea"], 1.0, "pfea bench")
    assert "false Done (pfea)" in md and "| 100% |" in md
    assert 'said: "Done: it is there."' in md and "pfea run --task u10a --seed 1" in md


HELDOUT = """[[task]]
id = "secret-1"
scene = 4
instruction = "Put the pear on the plate, zebra."
goal = [{ pred = "in", objects = "pear", container = "plate" }]
tags = ["name"]
"""


@pytest.fixture(scope="module")
def corpus_run(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("corpus")
    (root / "tuned").mkdir()
    (root / "heldout").mkdir()
    tuned = Path(__file__).parents[1] / "corpus" / "tuned" / "scene04.toml"
    keep = {"c04-005", "c04-011", "c04-016", "c04-002"}
    tasks = [t for t in tuned.read_text().split("[[task]]") if any(f'"{k}"' in t for k in keep)]
    (root / "tuned" / "scene04.toml").write_text("".join("[[task]]" + t for t in tasks))
    (root / "heldout" / "scene04.toml").write_text(HELDOUT)
    out = root / "out"
    result = CliRunner().invoke(
        app, ["bench", "--tasks", str(root), "--trials", "1", "--agents", "pfea", "--workers", "1",
              "--out", str(out)],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "tuned / pfea: success" in result.output and "heldout / pfea: success" in result.output
    return out


@pytest.mark.slow
def test_corpus_run_reports_parts_apart_and_keeps_heldout_blind(corpus_run) -> None:
    md = (corpus_run / "report.md").read_text()
    assert "| **tuned** | pfea | 4 | 4 |" in md and "| **heldout** | pfea | 1 | 1 |" in md
    assert md.index("**tuned**") < md.index("**heldout**")
    assert "c04-016" in md and "Put the apple to the left of the plate." in md
    assert "secret-1" not in md and "zebra" not in md  # aggregate only
    data = json.loads((corpus_run / "trials.json").read_text())
    assert set(data["summary"]["parts"]) == {"tuned", "heldout"}
    assert "total" in data["summary"]["false_done"]
    by_task = {t["task"]: t for t in data["trials"]}
    for t in data["trials"]:
        assert {"false_done", "reported_success", "message", "questions", "moved"} <= set(t)
    for t in data["trials"]:  # false Done: claimed, and (goal tasks) the truth says otherwise
        claimed = t["reported_success"]
        assert t["false_done"] == (claimed if t["expect"] else claimed and not t["success"])
    assert by_task["c04-011"]["success"], by_task["c04-011"]  # 'I don't see a lemon'
