"""Every paper task's scripted oracle, in DIRECT mode on seed 0: at least 18 of 20 goals hold.

Each task also has its own test that reports (as an expected failure, with the reason) when its
goal does not hold, so a run shows which tasks fail without failing the suite for them; the
suite fails when fewer than MIN_PASSING hold, or when an oracle raises.
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass

import pytest

from pfea_cli.config import Config
from pfea_cli.rigs.sim_rig import make_rig, run_oracle
from pfea_cli.sim.tasks import Task, paper_tasks

SEED = 0
MIN_PASSING = 18
TASKS = paper_tasks()

pytestmark = pytest.mark.slow


@dataclass(frozen=True)
class Outcome:
    task: str
    problems: tuple[str, ...]
    """What is wrong with the true state after the oracle (empty: the goal holds)."""
    skill_failures: tuple[str, ...]
    error: str = ""
    """The traceback when the oracle or the goal check raised."""
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        return not self.problems and not self.error

    def why(self) -> str:
        return "; ".join(self.problems + tuple(f"skill failed: {m}" for m in self.skill_failures))


def run(task: Task) -> Outcome:
    t0 = time.perf_counter()
    try:
        with make_rig(Config(), task.scene, SEED, replace=task.replace or None) as rig:
            results = run_oracle(rig, task)
            problems = tuple(rig.goal_problems(task.goal))
    except Exception:
        return Outcome(task.id, ("raised",), (), traceback.format_exc(), time.perf_counter() - t0)
    failures = tuple(r.message for r in results if not r.ok)
    return Outcome(task.id, problems, failures, seconds=time.perf_counter() - t0)


@pytest.fixture(scope="module")
def outcome() -> Callable[[Task], Outcome]:
    """Each oracle runs once per module, whichever test asks first."""
    cache: dict[str, Outcome] = {}

    def get(task: Task) -> Outcome:
        if task.id not in cache:
            cache[task.id] = run(task)
        return cache[task.id]

    return get


@pytest.mark.parametrize("task", TASKS, ids=[t.id for t in TASKS])
def test_oracle(outcome: Callable[[Task], Outcome], task: Task) -> None:
    o = outcome(task)
    if o.error:
        pytest.fail(f"{task.id}: the oracle raised\n{o.error}")
    if not o.ok:
        pytest.xfail(f"{task.id} (seed {SEED}): {o.why()}")


def test_at_least_18_of_20_oracles_reach_their_goal(outcome: Callable[[Task], Outcome]) -> None:
    assert len(TASKS) == 20
    results = [outcome(t) for t in TASKS]
    failed = {o.task: o.why() or o.error for o in results if not o.ok}
    passed = len(results) - len(failed)
    assert passed >= MIN_PASSING, f"only {passed}/20 goals hold on seed {SEED}; failed: {failed}"
