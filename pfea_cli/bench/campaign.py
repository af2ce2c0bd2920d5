"""One `pfea bench` run from start to report: what to run (RunArgs, kept in run.json so
`--resume DIR` runs only what trials.jsonl lacks), the executor, the journal, and the report
rebuilt from every record the directory holds — also after Ctrl-C, as a partial report."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pfea_cli import config as config_mod
from pfea_cli.bench import report
from pfea_cli.bench.jobs import Job
from pfea_cli.bench.journal import (
    TRIALS,
    Journal,
    JournalError,
    add_session,
    config_json,
    in_job_order,
    load_records,
    missing,
    read_run,
    write_run,
)
from pfea_cli.bench.runner import Executor, choose_tasks, jobs_for, parse_agents
from pfea_cli.config import Config
from pfea_cli.sim.tasks import Task


@dataclass(frozen=True)
class RunArgs:
    """What a bench run runs (how — executor, workers — may change when it is resumed)."""

    suite: str = "paper"
    tasks_file: str | None = None
    trials: int = 20
    agents: str = "pfea,llm-clip,no-planner,no-evaluator"
    brain: str = "rules"
    seed: int = 0
    only: str | None = None
    perception: str | None = None

    def config(self, cfg: Config) -> Config:
        if not self.perception:
            return cfg
        return config_mod.replace(cfg, "perception", engine=self.perception)


@dataclass
class Plan:
    out_dir: Path
    args: RunArgs
    cfg: Config
    tasks: list[Task]
    agents: list[str]
    jobs: list[Job]
    done: list[dict[str, Any]]
    """Records already in trials.jsonl (resume)."""
    resume: bool

    @property
    def todo(self) -> list[Job]:
        return missing(self.jobs, self.done)


def plan(out_dir: Path, args: RunArgs, cfg: Config, resume: bool) -> Plan:
    """The jobs of `args` (TaskError / ValueError for bad tasks or agents); on resume, the
    records already done. A resumed directory must have been run with the same config."""
    cfg = args.config(cfg)
    tasks = choose_tasks(args.suite, args.tasks_file, args.only)
    agents = parse_agents(args.agents)
    jobs = jobs_for(tasks, args.trials, agents, args.brain, args.seed)
    done = load_records(out_dir) if resume else []
    return Plan(out_dir, args, cfg, tasks, agents, jobs, done, resume)


def resumed_args(out_dir: Path, cfg: Config) -> RunArgs:
    """RunArgs from DIR/run.json; a JournalError when the config differs (bench and record
    settings aside, they say how to run, not what)."""
    run = read_run(out_dir)
    known = {f.name for f in dataclasses.fields(RunArgs)}
    args = RunArgs(**{k: v for k, v in run.get("args", {}).items() if k in known})
    how = ("bench", "record")  # how to run and what to film, not what
    then = {k: v for k, v in run.get("config", {}).items() if k not in how}
    now = {k: v for k, v in config_json(args.config(cfg)).items() if k not in how}
    changed = sorted(k for k in then.keys() | now.keys() if then.get(k) != now.get(k))
    if changed:
        raise JournalError(
            f"{out_dir} was run with other [{'], ['.join(changed)}] settings; "
            "resume it with the same --config"
        )
    return args


def execute(
    p: Plan,
    executor: Executor,
    command: str,
    progress: Callable[[dict[str, Any]], None] | None = None,
) -> tuple[list[dict[str, Any]], float, bool]:
    """Run what is missing, appending each record to trials.jsonl as it finishes; then every
    record in job order, the run's total wall time and whether Ctrl-C cut it short."""
    import time

    if not p.resume:
        write_run(p.out_dir, dataclasses.asdict(_absolute(p.args)), p.cfg, command)
    interrupted = False
    todo = p.todo
    t0 = time.perf_counter()
    with Journal(p.out_dir, fresh=not p.resume) as journal:

        def on_record(record: dict[str, Any]) -> None:
            journal.append(record)
            if progress:
                progress(record)

        try:
            executor.run(p.cfg, todo, on_record)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            executor.close()
    wall = add_session(p.out_dir, time.perf_counter() - t0, len(todo), executor.name)
    return in_job_order(p.jobs, load_records(p.out_dir)), wall, interrupted


def write_report(
    p: Plan, records: list[dict[str, Any]], wall: float, command: str
) -> dict[str, Path]:
    status = ""
    if len(records) < len(p.jobs):
        status = (
            f"Partial: {len(records)} of {len(p.jobs)} episodes; "
            f"`pfea bench --resume {p.out_dir}` runs the rest."
        )
    paths = report.write(p.out_dir, records, p.tasks, p.agents, wall, command, status=status)
    return {**paths, "journal": p.out_dir / TRIALS}


def _absolute(args: RunArgs) -> RunArgs:
    """Task files as absolute paths: a resume may start in another directory."""
    if not args.tasks_file:
        return args
    files = ",".join(str(Path(f).resolve()) for f in args.tasks_file.split(","))
    return dataclasses.replace(args, tasks_file=files)
