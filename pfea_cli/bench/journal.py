"""A bench run's files that make it resumable: run.json (what was asked: the tasks, trials,
agents, brain, seed and the whole config) and trials.jsonl (one line per finished episode,
appended and flushed to disk the moment it finishes, so a crash, a kill or Ctrl-C loses at
most the episodes still running)."""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Iterable
from pathlib import Path
from typing import IO, Any

from pfea_cli.bench.jobs import Job, record_key
from pfea_cli.config import Config

TRIALS = "trials.jsonl"
RUN = "run.json"


class JournalError(ValueError):
    """A directory that cannot be resumed (the message names what to do)."""


def config_json(cfg: Config) -> dict[str, Any]:
    """The config as JSON data (what a resumed run must match)."""
    return json.loads(json.dumps(dataclasses.asdict(cfg)))


def write_run(out_dir: Path, args: dict[str, Any], cfg: Config, command: str) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    data = {"command": command, "args": args, "config": config_json(cfg), "sessions": []}
    (out_dir / RUN).write_text(json.dumps(data, indent=1))


def read_run(out_dir: Path) -> dict[str, Any]:
    path = out_dir / RUN
    if not path.is_file():
        raise JournalError(f"{out_dir} holds no {RUN}: resume a directory a bench run wrote")
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise JournalError(f"{path} is not valid JSON ({exc}); start the run again") from None


def add_session(out_dir: Path, wall_s: float, episodes: int, executor: str) -> float:
    """Note one session's wall time in run.json; return the run's total wall time so far."""
    data = read_run(out_dir)
    session = {"wall_s": round(wall_s, 3), "episodes": episodes, "executor": executor}
    data["sessions"].append(session)
    (out_dir / RUN).write_text(json.dumps(data, indent=1))
    return float(sum(s["wall_s"] for s in data["sessions"]))


def load_records(out_dir: Path) -> list[dict[str, Any]]:
    """Every whole line of trials.jsonl (a line cut short by a kill is left out); the last
    record of an episode wins."""
    path = out_dir / TRIALS
    if not path.is_file():
        return []
    by_key: dict[tuple[str, str, int], dict[str, Any]] = {}
    for line in path.read_text().splitlines():
        try:
            record = json.loads(line)
            by_key[record_key(record)] = record
        except (json.JSONDecodeError, KeyError, TypeError, ValueError):
            continue
    return list(by_key.values())


def missing(jobs: Iterable[Job], records: Iterable[dict[str, Any]]) -> list[Job]:
    done = {record_key(r) for r in records}
    return [j for j in jobs if j.key not in done]


def in_job_order(jobs: list[Job], records: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """The records of `jobs`, in job order (executors finish them in any order)."""
    by_key = {record_key(r): r for r in records}
    return [by_key[j.key] for j in jobs if j.key in by_key]


class Journal:
    """Appends records to trials.jsonl, each flushed and synced at once."""

    def __init__(self, out_dir: Path, fresh: bool) -> None:
        out_dir.mkdir(parents=True, exist_ok=True)
        self.path = out_dir / TRIALS
        if not fresh and self.path.is_file():
            _end_with_newline(self.path)
        self._file: IO[str] = self.path.open("w" if fresh else "a", encoding="utf-8")

    def append(self, record: dict[str, Any]) -> None:
        self._file.write(json.dumps(record) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> Journal:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _end_with_newline(path: Path) -> None:
    """A line cut short by a kill must not swallow the next record."""
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        with path.open("ab") as f:
            f.write(b"\n")
