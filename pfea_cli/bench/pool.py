"""The local executor: worker processes on this machine, one episode at a time each.

Workers live for the whole run (no re-spawn, no re-import per batch of episodes). The parent
hands out jobs and waits on the workers' pipes and process sentinels: an episode that
runs past the per-episode timeout is killed with its worker, a worker that dies (a PyBullet
segfault) ends its episode; both become error records and a new worker takes the next job.
Workers ignore Ctrl-C: the parent stops them and keeps what finished.
"""

from __future__ import annotations

import multiprocessing as mp
import signal
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from multiprocessing.process import BaseProcess
from typing import Any

from pfea_cli.bench.jobs import Job, call_episode, died, error_record, resolve
from pfea_cli.config import Config

OnRecord = Callable[[dict[str, Any]], None]


def _worker_main(conn: Connection, cfg: Config, episode: str) -> None:
    """A worker: jobs in, records out, until the pipe closes or a None job arrives."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    fn = resolve(episode)
    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):
            return
        if job is None:
            return
        record = call_episode(fn, cfg, job)
        try:
            conn.send(record)
        except (BrokenPipeError, OSError):
            return


@dataclass
class _Worker:
    process: BaseProcess
    conn: Connection
    job: Job | None = None
    started: float = 0.0


class LocalExecutor:
    """`workers` processes (spawned: PyBullet clients must not be inherited across fork)."""

    name = "local"

    def __init__(self, workers: int, timeout_s: float, episode: str) -> None:
        self.workers = max(1, workers)
        self.timeout_s = timeout_s
        self.episode = episode
        self._ctx = mp.get_context("spawn")

    def _start(self, cfg: Config) -> _Worker:
        parent, child = self._ctx.Pipe()
        proc = self._ctx.Process(target=_worker_main, args=(child, cfg, self.episode), daemon=True)
        proc.start()
        child.close()
        return _Worker(proc, parent)

    def run(self, cfg: Config, jobs: list[Job], on_record: OnRecord) -> None:
        """Run every job, calling on_record(record) as each finishes (in finishing order)."""
        pending = deque(jobs)
        pool = [self._start(cfg) for _ in range(min(self.workers, len(jobs)))]
        try:
            while pending or any(w.job is not None for w in pool):
                for w in pool:
                    if w.job is None and pending:
                        w.job, w.started = pending.popleft(), time.monotonic()
                        w.conn.send(w.job)
                self._collect(cfg, pool, on_record)
        finally:
            _stop(pool)

    def _collect(self, cfg: Config, pool: list[_Worker], on_record: OnRecord) -> None:
        """Wait for the first worker to finish, die or time out; record it; replace the dead."""
        busy = [w for w in pool if w.job is not None]
        deadline = min(w.started for w in busy) + self.timeout_s
        handles: list[Any] = [w.conn for w in busy] + [w.process.sentinel for w in busy]
        wait(handles, timeout=max(0.0, deadline - time.monotonic()))
        now = time.monotonic()
        for i, w in enumerate(pool):
            if w.job is None:
                continue
            record = _receive(w)
            if record is None and w.process.is_alive() and now - w.started <= self.timeout_s:
                continue
            if record is None:
                timed_out = w.process.is_alive()
                _kill(w)
                why = (
                    f"timed out after {self.timeout_s:g} s (the worker was killed)"
                    if timed_out
                    else f"the worker process died ({died(w.process.exitcode)})"
                )
                record = error_record(w.job, why)
                pool[i] = self._start(cfg)
            else:
                w.job = None
            on_record(record)

    def close(self) -> None:
        """Nothing outlives run()."""


def _receive(w: _Worker) -> dict[str, Any] | None:
    """The worker's record if it has sent one, else None (also when it died mid-send)."""
    try:
        if w.conn.poll():
            return w.conn.recv()
    except (EOFError, OSError):
        pass
    return None


def _kill(w: _Worker) -> None:
    if w.process.is_alive():
        w.process.kill()
    w.process.join(5)
    w.conn.close()


def _stop(pool: list[_Worker]) -> None:
    """Ask idle workers to leave, kill busy ones (Ctrl-C, or an error in the parent)."""
    for w in pool:
        try:
            if w.job is None and w.process.is_alive():
                w.conn.send(None)
        except OSError:
            pass
    deadline = time.monotonic() + 5
    for w in pool:
        if w.job is None:
            w.process.join(max(0.0, deadline - time.monotonic()))
        _kill(w)
