"""Episode functions for the bench executors' tests (workers import them by name, as they do
pfea_cli.bench.jobs:run_job).

`faulty`: a job whose options hold ("fault", kind) misbehaves in its worker before the episode
runs — "raise" raises, "hang" sleeps far past any test's timeout, "segv" kills its own process
with SIGSEGV as a PyBullet crash would; any other job runs the real episode.
`quick`: a stand-in episode that takes no physics (a record naming the worker's pid), with the
same faults, for tests about the executors rather than the episodes.
"""

from __future__ import annotations

import os
import signal
import time
from typing import Any

from pfea_cli.bench.episode import empty_record
from pfea_cli.bench.jobs import Job, run_job
from pfea_cli.config import Config

FAULT_PATH = "tests.support.bench_faults:faulty"
QUICK_PATH = "tests.support.bench_faults:quick"


def _misbehave(job: Job) -> Job:
    """Do the job's fault, if any; the job without it."""
    options = dict(job.options)
    kind = options.pop("fault", "")
    if kind == "raise":
        raise RuntimeError(f"simulated failure in {job.task.id}/{job.trial}")
    if kind == "hang":
        time.sleep(3600)
    if kind == "segv":
        os.kill(os.getpid(), signal.SIGSEGV)
        time.sleep(10)  # the signal is delivered before this returns
    return Job(job.task, job.trial, job.agent, job.brain, job.base_seed, tuple(options.items()))


def faulty(cfg: Config, job: Job) -> dict[str, Any]:
    return run_job(cfg, _misbehave(job))


def quick(cfg: Config, job: Job) -> dict[str, Any]:
    job = _misbehave(job)
    delay = float(dict(job.options).get("sleep_s", 0.0))
    if delay:
        time.sleep(delay)
    record = empty_record(job.task, job.trial, job.agent, job.seed)
    record.update(success=True, message=f"pid {os.getpid()}")
    return record
