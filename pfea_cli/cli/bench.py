"""`pfea bench`: the paper's simulation tables reproduced on pfea's own world."""

from __future__ import annotations

import shlex
import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from pfea_cli import config as config_mod
from pfea_cli.cli import common as cli_common
from pfea_cli.cli.common import UserError, console, default

Suite = Annotated[
    str,
    typer.Option(
        "--suite",
        help="paper (the 20 tasks of Table sim_data) | real (the 4 of Table real_data) | "
        "corpus (issue 12: tests/corpus tuned + heldout, reported apart)",
    ),
]
TasksFile = Annotated[
    str | None,
    typer.Option(
        "--tasks",
        help="task TOML files and/or folders, comma-separated, instead of a suite "
        "(a folder of folders: one part each)",
    ),
]
Trials = Annotated[
    int | None, typer.Option("--trials", help=f"trials per task ({default('bench', 'trials')})")
]
Agents = Annotated[str, typer.Option("--agents", help="comma-separated")]
Brain = Annotated[str, typer.Option("--brain", help="rules | openai | auto")]
Workers = Annotated[
    int | None,
    typer.Option("--workers", help=f"processes ({default('bench', 'workers')}; 0 = one per core)"),
]
Seed = Annotated[int, typer.Option("--seed", help="base seed added to every trial's seed")]
Only = Annotated[str | None, typer.Option("--only", help="comma-separated task ids to keep")]
Perception = Annotated[
    str | None,
    typer.Option("--perception", help=f"detector engine ({default('perception', 'engine')})"),
]
Record = Annotated[
    str | None,
    typer.Option(
        "--record",
        help="none | failures | all: a video of each failed (or every) episode in OUT/videos, "
        f"linked from report.md ({default('record', 'bench')})",
    ),
]
Out = Annotated[
    str | None, typer.Option("--out", help=f"output directory ({default('bench', 'out_dir')})")
]


def bench(
    suite: Suite = "paper",
    tasks_file: TasksFile = None,
    trials: Trials = None,
    agents: Agents = "pfea,llm-clip,no-planner,no-evaluator",
    brain: Brain = "rules",
    workers: Workers = None,
    seed: Seed = 0,
    only: Only = None,
    perception: Perception = None,
    out: Out = None,
    record: Record = None,
) -> None:
    """Run tasks x trials x agents and write report.md, trials.json and success.png."""
    from pfea_cli.bench import report
    from pfea_cli.bench.runner import choose_tasks, jobs_for, parse_agents
    from pfea_cli.sim.tasks import TaskError

    cfg = cli_common.load_config()
    if perception:
        cfg = config_mod.replace(cfg, "perception", engine=perception)
    cfg = _video_config(cfg, record, out)
    try:
        task_list = choose_tasks(suite, tasks_file, only)
        agent_list = parse_agents(agents)
    except (TaskError, ValueError) as exc:
        raise UserError(str(exc), usage=True) from None
    jobs = jobs_for(task_list, trials or cfg.bench.trials, agent_list, brain, seed)
    n_workers = cfg.bench.workers if workers is None else workers
    records, wall = _run_with_progress(cfg, jobs, n_workers)
    command = "pfea " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    paths = report.write(Path(cfg.bench.out_dir), records, task_list, agent_list, wall, command)
    rate = 60 * len(records) / max(wall, 1e-9)
    console.print(f"{len(records)} episodes in {wall:.0f} s ({rate:.1f} episodes/min)")
    for line in report.summary_lines(records, task_list, agent_list):
        console.print(line, highlight=False)
    for kind, path in paths.items():
        console.print(f"{kind}: {cli_common.plain(path)}", highlight=False)


def _video_config(cfg: config_mod.Config, record: str | None, out: str | None) -> config_mod.Config:
    """`--out` and `--record` in the config the workers get (they write the videos)."""
    from pfea_cli.bench.videos import MODES
    from pfea_cli.sim.video import FORMATS

    if out:
        cfg = config_mod.replace(cfg, "bench", out_dir=out)
    if record:
        cfg = config_mod.replace(cfg, "record", bench=record)
    if cfg.record.bench not in MODES:
        raise UserError(f"unknown --record '{cfg.record.bench}'; use {', '.join(MODES)}", True)
    if f".{cfg.record.format}" not in FORMATS:
        raise UserError(f"unknown [record] format '{cfg.record.format}'; use mp4, webm, avi or gif")
    return cfg


def _run_with_progress(
    cfg: config_mod.Config, jobs: list[Any], workers: int
) -> tuple[list[dict[str, Any]], float]:
    """run_jobs with a progress bar counting the episodes done and the successes."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeRemainingColumn,
    )

    from pfea_cli.bench.runner import run_jobs

    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn())
    with Progress(*columns, TimeRemainingColumn(), console=console) as bar:
        tid = bar.add_task("episodes", total=len(jobs))
        ok = 0

        def progress(rec: dict[str, Any]) -> None:
            nonlocal ok
            ok += bool(rec["success"])
            bar.update(tid, advance=1, description=f"episodes ({ok} ok)")

        return run_jobs(cfg, jobs, workers, progress)
