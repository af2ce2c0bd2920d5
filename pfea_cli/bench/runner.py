"""Trials x tasks x agents on an executor: local worker processes (default) or Ray actors.

Both keep their worker processes for the whole run, stream each record back the moment its
episode ends, and turn an episode that raises, hangs past the per-episode timeout or kills
its worker into an error record, so one bad episode never ends a run.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterable
from typing import Any, Protocol

from pfea_cli.bench.agents import AGENTS
from pfea_cli.bench.jobs import EPISODE, Job, jobs_for
from pfea_cli.bench.journal import in_job_order
from pfea_cli.config import Config
from pfea_cli.sim.tasks import Task, load_task_paths, suite_tasks

__all__ = ["EXECUTORS", "Job", "choose_tasks", "jobs_for", "make_executor", "run_jobs"]

EXECUTORS = ("local", "ray")


class Executor(Protocol):
    name: str

    def run(
        self, cfg: Config, jobs: list[Job], on_record: Callable[[dict[str, Any]], None]
    ) -> None:
        """Run every job; call on_record(record) as each finishes, in finishing order."""

    def close(self) -> None: ...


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


def concurrency(workers: int, brain: str, max_concurrent_llm: int) -> int:
    """Episodes at once: `workers` (0: one per core); with an LLM brain at most
    `max_concurrent_llm`, since each running episode may hold one request to the API."""
    n = workers or os.cpu_count() or 1
    return n if brain == "rules" else max(1, min(n, max_concurrent_llm))


def make_executor(
    name: str,
    workers: int,
    timeout_s: float,
    address: str = "",
    episode: str = EPISODE,
) -> Executor:
    """'local' or 'ray' (RayMissing, naming the extra, when ray is not installed). For Ray,
    `workers` 0 with an address means one actor per CPU of the cluster."""
    if name == "local":
        from pfea_cli.bench.pool import LocalExecutor

        return LocalExecutor(workers or os.cpu_count() or 1, timeout_s, episode)
    if name == "ray":
        from pfea_cli.bench.ray_pool import RayExecutor

        if not address:
            workers = workers or os.cpu_count() or 1
        return RayExecutor(workers, timeout_s, episode, address)
    raise ValueError(f"unknown executor '{name}'; choose from {', '.join(EXECUTORS)}")


def run_jobs(
    cfg: Config,
    jobs: list[Job],
    workers: int = 0,
    progress: Callable[[dict[str, Any]], None] | None = None,
    executor: Executor | None = None,
    timeout_s: float | None = None,
) -> tuple[list[dict[str, Any]], float]:
    """Run every job; return the records (in job order) and the wall time in seconds.
    `progress(record)` is called as each episode finishes (e.g. to append it to a journal)."""
    own = executor is None
    ex = executor or make_executor(
        "local", workers, cfg.bench.episode_timeout_s if timeout_s is None else timeout_s
    )
    records: list[dict[str, Any]] = []

    def on_record(record: dict[str, Any]) -> None:
        records.append(record)
        if progress:
            progress(record)

    t0 = time.perf_counter()
    try:
        ex.run(cfg, jobs, on_record)
    finally:
        if own:
            ex.close()
    return in_job_order(jobs, records), time.perf_counter() - t0


def tasks_of(jobs: Iterable[Job]) -> list[Task]:
    return list({j.task.id: j.task for j in jobs}.values())
