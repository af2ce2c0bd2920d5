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
Executor = Annotated[
    str | None,
    typer.Option(
        "--executor",
        help="local (worker processes here) | ray (Ray actors, here or on a cluster; needs "
        f"pip install 'pfea-cli[cluster]') ({default('bench', 'executor')})",
    ),
]
Address = Annotated[
    str | None,
    typer.Option(
        "--address",
        help="Ray cluster to join: auto (the one `ray start` runs here) or host:port; "
        f"without it a private Ray starts with --workers CPUs ({default('bench', 'ray_address')})",
    ),
]
Resume = Annotated[
    str | None,
    typer.Option(
        "--resume",
        help="a directory an earlier run wrote: run only the episodes its trials.jsonl lacks "
        "(what to run comes from its run.json) and rebuild its report",
    ),
]
EpisodeTimeout = Annotated[
    float | None,
    typer.Option(
        "--episode-timeout",
        help="seconds before a running episode is killed and recorded as an error "
        f"({default('bench', 'episode_timeout_s')})",
    ),
]
MaxLlm = Annotated[
    int | None,
    typer.Option(
        "--max-concurrent-llm",
        help="with an LLM brain, at most this many episodes (so API requests) at once "
        f"({default('bench', 'max_concurrent_llm')})",
    ),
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
    executor: Executor = None,
    address: Address = None,
    resume: Resume = None,
    episode_timeout: EpisodeTimeout = None,
    max_concurrent_llm: MaxLlm = None,
) -> None:
    """Run tasks x trials x agents and write report.md, trials.json, trials.jsonl and success.png
    (every episode is appended to trials.jsonl as it ends: --resume DIR goes on after a crash)."""
    from pfea_cli.bench import campaign, report
    from pfea_cli.bench.journal import JournalError
    from pfea_cli.sim.tasks import TaskError

    cfg = cli_common.load_config()
    command = "pfea " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    try:
        if resume:
            cfg = _video_config(cfg, record, resume)
            out_dir, args = Path(resume), campaign.resumed_args(Path(resume), cfg)
        else:
            cfg = _video_config(cfg, record, out)
            out_dir = Path(cfg.bench.out_dir)
            args = campaign.RunArgs(
                suite, tasks_file, trials or cfg.bench.trials, agents, brain, seed, only, perception
            )
        plan = campaign.plan(out_dir, args, cfg, resume=bool(resume))
    except (TaskError, ValueError, JournalError) as exc:
        raise UserError(str(exc), usage=not isinstance(exc, JournalError)) from None
    runner = _executor(plan.cfg, args.brain, executor, workers, address, episode_timeout,
                       max_concurrent_llm)  # fmt: skip
    records, wall, interrupted = _run_with_progress(plan, runner, command)
    paths = campaign.write_report(plan, records, wall, command)
    rate = 60 * len(records) / max(wall, 1e-9)
    console.print(f"{len(records)} episodes in {wall:.0f} s ({rate:.1f} episodes/min)")
    for line in report.summary_lines(records, plan.tasks, plan.agents):
        console.print(line, highlight=False)
    for kind, path in paths.items():
        console.print(f"{kind}: {cli_common.plain(path)}", highlight=False, soft_wrap=True)
    if interrupted:
        console.print(
            f"interrupted: {len(records)} of {len(plan.jobs)} episodes done; "
            f"`pfea bench --resume {cli_common.plain(out_dir)}` runs the rest",
            highlight=False,
            soft_wrap=True,  # the command stays one line, to copy
        )
        raise typer.Exit(130)


def _executor(
    cfg: config_mod.Config,
    brain: str,
    name: str | None,
    workers: int | None,
    address: str | None,
    timeout_s: float | None,
    max_llm: int | None,
) -> Any:
    """The executor the options (else [bench]) ask for; a missing Ray is one line naming the
    extra."""
    from pfea_cli.bench.ray_pool import RayMissing
    from pfea_cli.bench.runner import concurrency, make_executor

    b = cfg.bench
    addr = b.ray_address if address is None else address
    n = b.workers if workers is None else workers
    if not (addr and n == 0):  # 0 workers on a cluster: one actor per CPU it has
        n = concurrency(n, brain, b.max_concurrent_llm if max_llm is None else max_llm)
    try:
        return make_executor(
            name or b.executor,
            n,
            b.episode_timeout_s if timeout_s is None else timeout_s,
            address=addr,
        )
    except (RayMissing, ValueError) as exc:
        raise UserError(str(exc), usage=isinstance(exc, ValueError)) from None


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
    plan: Any, runner: Any, command: str
) -> tuple[list[dict[str, Any]], float, bool]:
    """campaign.execute with a progress bar counting the episodes done and the successes."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeRemainingColumn,
    )

    from pfea_cli.bench import campaign

    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn())
    ok = sum(bool(r["success"]) for r in plan.done)
    with Progress(*columns, TimeRemainingColumn(), console=console) as bar:
        tid = bar.add_task(f"episodes ({ok} ok)", total=len(plan.jobs), completed=len(plan.done))

        def progress(rec: dict[str, Any]) -> None:
            nonlocal ok
            ok += bool(rec["success"])
            bar.update(tid, advance=1, description=f"episodes ({ok} ok)")

        return campaign.execute(plan, runner, command, progress)
