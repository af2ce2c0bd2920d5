"""pfea bench: a tiny suite end to end, bad task files, and crashing trials."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from pfea_cli.bench import episode, report
from pfea_cli.bench.jobs import jobs_for, run_job
from pfea_cli.cli.main import app
from pfea_cli.config import Config
from pfea_cli.sim.tasks import get_task


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    result = CliRunner().invoke(
        app,
        [
            "bench",
            "--only",
            "u10a,u10c",
            "--trials",
            "2",
            "--agents",
            "pfea,llm-clip,no-planner,no-evaluator",
            "--workers",
            "1",
            "--out",
            str(out),
        ],
    )
    assert result.exit_code == 0, result.output
    return out


def test_tiny_suite_report_has_every_column(tiny):
    md = (tiny / "report.md").read_text()
    for col in (
        "Planning (pfea)",
        "PFEA success",
        "LLM+CLIP success",
        "paper",
        "attempts",
        "s/episode",
    ):
        assert col in md
    assert "## Ablation" in md and "no-planner" in md and "no-evaluator" in md
    assert "episodes/minute" in md
    assert "corresponding action" in md  # the partial-credit scoring is defined in the report


def test_tiny_suite_json_has_every_trial(tiny):
    data = json.loads((tiny / "trials.json").read_text())
    trials = data["trials"]
    assert len(trials) == 2 * 2 * 4
    assert {t["agent"] for t in trials} == {"pfea", "llm-clip", "no-planner", "no-evaluator"}
    for t in trials:
        assert t["seed"] == episode.trial_seed(t["task"], t["trial"])
        assert t["score"] in (0.0, 0.25, 1.0)
    pfea = [t for t in trials if t["agent"] == "pfea"]
    assert all(t["success"] for t in pfea), [t.get("problems") for t in pfea]
    assert (tiny / "success.png").stat().st_size > 1000


def test_failures_print_a_replay_command():
    rec = {
        "task": "u10a",
        "trial": 0,
        "agent": "pfea",
        "seed": 123,
        "success": False,
        "score": 0.0,
        "planning_success": False,
        "attempts": 3,
        "wall_s": 1.0,
        "problems": ["x"],
        "stages_ms": {},
    }
    md = report.markdown([rec], [get_task("u10a")], ["pfea"], 1.0, "pfea bench")
    assert "pfea run --task u10a --seed 123" in md


def test_bad_task_file_is_a_clear_error(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(
        '[[task]]\nid = "x"\nscene = 99\ninstruction = "do it"\ngoal = [{pred = "in"}]\n'
    )
    result = CliRunner().invoke(
        app, ["bench", "--tasks", str(bad), "--trials", "1", "--workers", "1"]
    )
    assert result.exit_code == 2
    assert "no scene 99" in result.output


def test_a_trial_that_raises_is_a_failed_trial_and_the_run_goes_on(monkeypatch):
    """In the episode itself (in this process): the crash is the record's error, with the
    replay command, and the next episode runs. (Crashes of worker processes:
    test_bench_executors.py.)"""
    real = episode.make_rig
    calls = {"n": 0}

    def flaky(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 1:
            raise RuntimeError("simulated crash")
        return real(*args, **kwargs)

    monkeypatch.setattr(episode, "make_rig", flaky)
    jobs = jobs_for([get_task("u10a")], 2, ["no-evaluator"], "rules", 0)
    records = [run_job(Config(), job) for job in jobs]
    assert records[0]["success"] is False and "simulated crash" in records[0]["error"]
    assert records[0]["replay"].startswith("pfea run --task u10a --seed ")
    assert records[1]["error"] == "" and records[1]["success"]


def test_planning_success_uses_perfect_skills():
    from pfea_cli.agent.rules import RulesBrain
    from pfea_cli.messages import Observation
    from pfea_cli.sim.scenes import build_scene

    task = get_task("p10")
    with build_scene(Config(), task.scene, 0) as world:
        state = world.true_views()
    brain = RulesBrain()
    good = brain.plan(task.instruction, Observation(state))
    wrong = brain.plan(
        "Place the fruits into the box and the blocks onto the plate", Observation(state)
    )
    from pfea_cli.knowledge import goals

    assert goals.holds(episode.simulate_plan(state, good), task.goal)
    assert not goals.holds(episode.simulate_plan(state, wrong), task.goal)
