"""What the executors run: one Job per (agent, task, trial), the episode function a worker
calls for it, and the record of an episode that never finished (it raised, hung or killed its
worker) — an error episode with its replay command, so a run always goes on."""

from __future__ import annotations

import importlib
import shlex
import signal
import traceback
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from pfea_cli.bench.episode import empty_record, run_episode, trial_seed
from pfea_cli.config import Config
from pfea_cli.sim.tasks import Task

EPISODE = "pfea_cli.bench.jobs:run_job"
"""The episode function workers call, as 'module:function' (a worker imports it by name: it is
what crosses a process or machine boundary, never a pickled closure)."""

EpisodeFn = Callable[[Config, "Job"], dict[str, Any]]
"""(cfg, job) -> the episode's record; the job's options are its extra keyword options."""


@dataclass(frozen=True)
class Job:
    task: Task
    trial: int
    agent: str
    brain: str
    base_seed: int
    options: tuple[tuple[str, Any], ...] = ()
    """Extra per-episode keyword options for the episode function (e.g. what to record)."""

    @property
    def key(self) -> tuple[str, str, int]:
        """What identifies the episode in trials.jsonl (a resumed run skips the keys it has)."""
        return (self.agent, self.task.id, self.trial)

    @property
    def seed(self) -> int:
        return trial_seed(self.task.id, self.trial, self.base_seed)


def record_key(record: Mapping[str, Any]) -> tuple[str, str, int]:
    return (str(record["agent"]), str(record["task"]), int(record["trial"]))


def jobs_for(
    tasks: Iterable[Task],
    trials: int,
    agents: Iterable[str],
    brain: str,
    base_seed: int,
    options: Mapping[str, Any] | None = None,
) -> list[Job]:
    opts = tuple(sorted((options or {}).items()))
    return [
        Job(t, k, a, brain, base_seed, opts) for a in agents for t in tasks for k in range(trials)
    ]


def replay_command(task: Task, seed: int, brain: str = "rules") -> str:
    """The `pfea run` line that replays the pfea agent's episode of `task` with `seed`."""
    with_brain = "" if brain == "rules" else f" --brain {shlex.quote(brain)}"
    return f"pfea run --task {task.id} --seed {seed}{with_brain} {shlex.quote(task.instruction)}"


def error_record(job: Job, error: str, detail: str = "") -> dict[str, Any]:
    """The record of an episode that did not finish: failed, with why and how to replay it."""
    record = empty_record(job.task, job.trial, job.agent, job.seed)
    record["error"] = error
    record["replay"] = replay_command(job.task, job.seed, job.brain)
    if detail:
        record["traceback"] = detail
    return record


def died(exitcode: int | None) -> str:
    """Why a worker process ended, in words ('killed by SIGSEGV', 'exited with 3')."""
    if exitcode is not None and exitcode < 0:
        try:
            return f"killed by {signal.Signals(-exitcode).name}"
        except ValueError:
            return f"killed by signal {-exitcode}"
    return f"exited with {exitcode}"


def resolve(path: str) -> EpisodeFn:
    """'module:function' -> the function (a ValueError names a path that does not resolve)."""
    module, _, name = path.partition(":")
    try:
        fn = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"episode function '{path}' not found: {exc}") from None
    return fn


def run_job(cfg: Config, job: Job) -> dict[str, Any]:
    """The default episode function: run_episode with the job's options as keywords."""
    record = run_episode(
        cfg, job.task, job.trial, job.agent, job.brain, job.base_seed, **dict(job.options)
    )
    record["replay"] = replay_command(job.task, record["seed"], job.brain)
    return record


def call_episode(fn: EpisodeFn, cfg: Config, job: Job) -> dict[str, Any]:
    """fn(cfg, job); whatever it raises becomes the job's error record."""
    try:
        return fn(cfg, job)
    except Exception as exc:  # noqa: BLE001 - the run must go on; the trial is recorded as failed
        return error_record(job, f"{type(exc).__name__}: {exc}", traceback.format_exc(limit=5))
