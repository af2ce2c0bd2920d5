"""Trials x tasks x agents, in parallel worker processes (each with its own PyBullet clients)."""

from __future__ import annotations

import multiprocessing as mp
import os
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from pfea_cli.bench.agents import AGENTS
from pfea_cli.bench.episode import empty_record, run_episode
from pfea_cli.config import Config
from pfea_cli.sim.tasks import Task, load_task_paths, suite_tasks


@dataclass(frozen=True)
class Job:
    task: Task
    trial: int
    agent: str
    brain: str
    base_seed: int


def _work(args: tuple[Config, Job]) -> dict[str, Any]:
    cfg, job = args
    try:
        return run_episode(cfg, job.task, job.trial, job.agent, job.brain, job.base_seed)
    except BaseException as exc:  # noqa: BLE001 - the run must go on; the trial is recorded as failed
        record = empty_record(job.task, job.trial, job.agent, -1)
        record["error"] = f"{type(exc).__name__}: {exc}"
        return record


def choose_tasks(suite: str, tasks_file: str | None = None, only: str | None = None) -> list[Task]:
    """The tasks of `tasks_file`, else of the named suite (an unknown one is a TaskError that
    names the known ones); `only`: comma-separated ids to keep."""
    chosen = list(load_task_paths(tasks_file) if tasks_file else suite_tasks(suite))
    if only:
        keep = {s.strip() for s in only.split(",")}
        chosen = [t for t in chosen if t.id in keep]
    return chosen


def parse_agents(text: str) -> list[str]:
    """Comma-separated agent names; an unknown one is a ValueError that lists the known ones."""
    names = [a.strip() for a in text.split(",") if a.strip()]
    bad = [a for a in names if a not in AGENTS]
    if bad:
        raise ValueError(f"unknown agent(s) {', '.join(bad)}; choose from {', '.join(AGENTS)}")
    return names


def jobs_for(
    tasks: Iterable[Task], trials: int, agents: Iterable[str], brain: str, base_seed: int
) -> list[Job]:
    return [Job(t, k, a, brain, base_seed) for a in agents for t in tasks for k in range(trials)]


def run_jobs(
    cfg: Config,
    jobs: list[Job],
    workers: int = 0,
    progress: Callable[[dict[str, Any]], None] | None = None,
) -> tuple[list[dict[str, Any]], float]:
    """Run every job; return the records (in job order) and the wall time in seconds."""
    workers = workers or os.cpu_count() or 1
    t0 = time.perf_counter()
    records: list[dict[str, Any]] = []
    if workers == 1:
        for job in jobs:
            rec = _work((cfg, job))
            records.append(rec)
            if progress:
                progress(rec)
    else:
        # spawn: PyBullet clients must not be inherited across fork.
        with mp.get_context("spawn").Pool(workers, maxtasksperchild=20) as pool:
            for rec in pool.imap(_work, [(cfg, j) for j in jobs]):
                records.append(rec)
                if progress:
                    progress(rec)
    return records, time.perf_counter() - t0
