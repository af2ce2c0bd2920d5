"""The bench's executors: an episode that raises, hangs past the timeout or kills its worker
(SIGSEGV) is an error episode with its replay command and the run goes on — locally and on
Ray; the same seeds give the same outcomes on both; `--executor ray` without Ray is one line."""

from __future__ import annotations

import dataclasses
import sys

import pytest
from typer.testing import CliRunner

from pfea_cli.bench.jobs import jobs_for
from pfea_cli.bench.runner import concurrency, make_executor, run_jobs
from pfea_cli.cli.main import app
from pfea_cli.config import Config
from pfea_cli.sim.tasks import get_task
from tests.support.bench_faults import FAULT_PATH, QUICK_PATH

try:
    import ray
except ImportError:  # the optional extra pfea-cli[cluster]
    ray = None

needs_ray = pytest.mark.skipif(
    ray is None, reason="ray is not installed (pip install 'pfea-cli[cluster]')"
)
FAULTS = {0: "raise", 1: "hang", 2: "segv"}
COMPARED = ("success", "attempts", "false_done", "message", "moved", "physics_steps", "error")


@pytest.fixture(scope="module")
def local_ray():
    """One private 2-CPU Ray for the module (starting one takes seconds)."""
    from pfea_cli.bench.ray_pool import start_local

    if ray is None:
        pytest.skip("ray is not installed (pip install 'pfea-cli[cluster]')")
    start_local(ray, 2, log_to_driver=False)
    yield ray
    ray.shutdown()


def _faulty_jobs(trials: int = 5):
    jobs = jobs_for([get_task("u10a")], trials, ["pfea"], "rules", 0)
    return [
        dataclasses.replace(j, options=(("fault", FAULTS[j.trial]),)) if j.trial in FAULTS else j
        for j in jobs
    ]


def _check_faults(records, died: str) -> None:
    by_trial = {r["trial"]: r for r in records}
    assert sorted(by_trial) == [0, 1, 2, 3, 4], records
    assert "RuntimeError: simulated failure in u10a/0" in by_trial[0]["error"]
    assert "timed out after 4 s" in by_trial[1]["error"]
    assert died in by_trial[2]["error"], by_trial[2]["error"]
    for t in FAULTS:
        r = by_trial[t]
        assert r["success"] is False and r["seed"] > 0
        assert r["replay"].startswith(f"pfea run --task u10a --seed {r['seed']} "), r["replay"]
    assert by_trial[3]["success"] and by_trial[4]["success"]
    assert by_trial[3]["error"] == by_trial[4]["error"] == ""


def test_local_faults_are_error_episodes_and_the_run_goes_on():
    ex = make_executor("local", 2, timeout_s=4, episode=QUICK_PATH)
    records, _ = run_jobs(Config(), _faulty_jobs(), executor=ex)
    _check_faults(records, "the worker process died (killed by SIGSEGV)")


@needs_ray
def test_ray_faults_are_error_episodes_and_the_run_goes_on(local_ray):
    ex = make_executor("ray", 2, timeout_s=4, episode=QUICK_PATH)
    records, _ = run_jobs(Config(), _faulty_jobs(), executor=ex)
    _check_faults(records, "the worker process died")


def test_a_real_episode_after_a_crashed_one_in_the_same_worker():
    """One worker: the episode after a raise and a segfault still runs and succeeds."""
    jobs = _faulty_jobs(4)
    jobs = [j for j in jobs if j.trial != 1]  # no hang: one worker would wait for it
    ex = make_executor("local", 1, timeout_s=600, episode=FAULT_PATH)
    records, _ = run_jobs(Config(), jobs, executor=ex)
    assert [bool(r["error"]) for r in records] == [True, True, False]
    assert records[2]["success"], records[2]


@needs_ray
def test_same_seeds_same_outcomes_local_and_ray(local_ray):
    """A few tasks x 2 trials on 2 local workers and on a 2-CPU Ray: per seed, the same
    outcome (success, attempts, message, objects moved, physics steps), whichever worker ran
    which episode."""
    tasks = [get_task(t) for t in ("u10a", "u03", "p05")]
    jobs = jobs_for(tasks, 2, ["pfea"], "rules", 0)
    local, _ = run_jobs(Config(), jobs, executor=make_executor("local", 2, 600))
    on_ray, _ = run_jobs(Config(), jobs, executor=make_executor("ray", 2, 600))
    assert [r["seed"] for r in local] == [r["seed"] for r in on_ray]
    for a, b in zip(local, on_ray):
        assert {k: a.get(k) for k in COMPARED} == {k: b.get(k) for k in COMPARED}, a["task"]
    assert all(r["success"] for r in local)


def test_ray_executor_without_ray_is_one_line_naming_the_extra(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    result = CliRunner().invoke(
        app,
        ["bench", "--executor", "ray", "--only", "u10a", "--trials", "1", "--out", str(tmp_path)],
    )
    assert result.exit_code == 1
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1, result.output
    assert "pip install 'pfea-cli[cluster]'" in lines[0]


def test_llm_brains_run_at_most_max_concurrent_llm_episodes():
    assert concurrency(8, "rules", 2) == 8
    assert concurrency(8, "openai", 2) == 2
    assert concurrency(1, "openai", 4) == 1
