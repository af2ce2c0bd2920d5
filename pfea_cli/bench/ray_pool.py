"""The Ray executor: the same episodes on Ray actors, on this machine or a whole cluster.

Each actor is a worker process that lives for the whole run and runs one episode at a time,
as a local worker does; the driver keeps every actor busy, streams the
records back as they finish, and replaces an actor that died (a segfault) or ran past the
per-episode timeout (ray.kill), recording the episode as an error. Without an address a
private Ray starts here with `workers` CPUs; `--address auto` (or host:port) joins a running
cluster (`ray start --head` / `ray start --address ...`), one actor per CPU it offers.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pfea_cli
from pfea_cli.bench.jobs import Job, call_episode, error_record, resolve
from pfea_cli.config import Config

EXTRA = "pip install 'pfea-cli[cluster]'"
OnRecord = Callable[[dict[str, Any]], None]


class RayMissing(RuntimeError):
    """ray is not installed (it is the optional extra 'cluster')."""


def import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise RayMissing(f"--executor ray needs Ray: {EXTRA}") from None
    return ray


def start_local(ray: Any, num_cpus: int, **kwargs: Any) -> None:
    """A private Ray on this machine with `num_cpus` CPUs, whose workers import this checkout's
    pfea_cli (and its tests' helpers) whatever else is installed; no dashboard, no usage
    reports (nothing leaves the machine)."""
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    root = str(Path(pfea_cli.__file__).resolve().parent.parent)
    path = os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p)
    ray.init(
        num_cpus=max(1, num_cpus),
        runtime_env={"env_vars": {"PYTHONPATH": path, "RAY_USAGE_STATS_ENABLED": "0"}},
        include_dashboard=False,
        **kwargs,
    )


class EpisodeActor:
    """One Ray worker process: runs one episode at a time."""

    def __init__(self, cfg: Config, episode: str) -> None:
        self.cfg = cfg
        self.fn = resolve(episode)

    def run(self, job: Job) -> dict[str, Any]:
        return call_episode(self.fn, self.cfg, job)

    def pid(self) -> int:
        return os.getpid()


class RayExecutor:
    name = "ray"

    def __init__(self, workers: int, timeout_s: float, episode: str, address: str = "") -> None:
        self.workers = workers
        self.timeout_s = timeout_s
        self.episode = episode
        self.address = address
        self.ray = import_ray()
        self._started_here = False
        self.actor_pids: list[int] = []

    def _init(self) -> int:
        """Start or join Ray; the number of actors to run."""
        ray = self.ray
        if not ray.is_initialized():
            quiet: dict[str, Any] = {"log_to_driver": False, "logging_level": logging.WARNING}
            if self.address:
                os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
                ray.init(address=self.address, **quiet)
            else:
                start_local(ray, self.workers, **quiet)
            self._started_here = True
        if self.workers > 0:
            return self.workers
        return max(1, int(ray.cluster_resources().get("CPU", 1)))

    def run(self, cfg: Config, jobs: list[Job], on_record: OnRecord) -> None:
        if not jobs:
            return
        ray = self.ray
        n = min(self._init(), len(jobs))
        actor_cls = ray.remote(num_cpus=1, max_restarts=0)(EpisodeActor)
        cfg_ref = ray.put(cfg)
        pending = list(reversed(jobs))
        inflight: dict[Any, tuple[Any, Job, float]] = {}
        actors: list[Any] = []

        def new_actor() -> Any:
            actor = actor_cls.remote(cfg_ref, self.episode)
            actors.append(actor)
            return actor

        def submit(actor: Any | None) -> None:
            """Give `actor` (None: a new one) the next job."""
            if pending:
                actor = actor or new_actor()
                job = pending.pop()
                inflight[actor.run.remote(job)] = (actor, job, time.monotonic())

        try:
            # Started (and their pids known, for memory accounting) before the clock of the
            # first episode's timeout runs.
            first = [new_actor() for _ in range(n)]
            self.actor_pids = ray.get([a.pid.remote() for a in first])
            for actor in first:
                submit(actor)
            while inflight:
                oldest = min(t for _, _, t in inflight.values())
                timeout = max(0.0, oldest + self.timeout_s - time.monotonic())
                ready, _ = ray.wait(list(inflight), num_returns=1, timeout=timeout)
                for ref in ready:
                    actor, job, _t = inflight.pop(ref)
                    record, alive = self._result(ref, job)
                    on_record(record)
                    submit(actor if alive else None)
                for actor, job in self._expired(inflight):
                    ray.kill(actor)
                    why = f"timed out after {self.timeout_s:g} s (the worker was killed)"
                    on_record(error_record(job, why))
                    submit(None)
        finally:
            for actor in actors:
                ray.kill(actor)

    def _result(self, ref: Any, job: Job) -> tuple[dict[str, Any], bool]:
        """The episode's record and whether its actor lives on."""
        try:
            return self.ray.get(ref), True
        except self.ray.exceptions.RayActorError as exc:
            text = str(exc).strip()
            why = text.splitlines()[0][:200] if text else type(exc).__name__
            return error_record(job, f"the worker process died ({why})"), False
        except self.ray.exceptions.RayError as exc:
            return error_record(job, f"{type(exc).__name__}: {str(exc)[:200]}"), False

    def _expired(self, inflight: dict[Any, tuple[Any, Job, float]]) -> list[tuple[Any, Job]]:
        """The (actor, job) pairs whose episode ran past the timeout, taken out of `inflight`."""
        now = time.monotonic()
        out = []
        for ref, (actor, job, started) in list(inflight.items()):
            if now - started > self.timeout_s:
                del inflight[ref]
                out.append((actor, job))
        return out

    def close(self) -> None:
        if self._started_here and self.ray.is_initialized():
            self.ray.shutdown()
        self._started_here = False
