"""`pfea bench`: the paper's simulation tables reproduced on pfea's own world."""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

import typer

from pfea_cli.cli import common as cli_common
from pfea_cli.cli.common import UserError, console


def register(app: typer.Typer) -> None:
    @app.command()
    def bench(
        suite: str = typer.Option(
            "paper",
            "--suite",
            help="paper (the 20 tasks of Table sim_data) | real (the 4 of Table real_data) | "
            "corpus (issue 12: tests/corpus tuned + heldout, reported apart)",
        ),
        tasks_file: str = typer.Option(
            "",
            "--tasks",
            help="task TOML files and/or folders, comma-separated, instead of a suite "
            "(a folder of folders: one part each)",
        ),
        trials: int = typer.Option(0, "--trials", help="trials per task (default: [bench] trials)"),
        agents: str = typer.Option(
            "pfea,llm-clip,no-planner,no-evaluator", "--agents", help="comma-separated"
        ),
        brain: str = typer.Option("rules", "--brain", help="rules | openai"),
        workers: int = typer.Option(
            -1, "--workers", help="processes (default: [bench] workers, 0 = cores)"
        ),
        seed: int = typer.Option(0, "--seed", help="base seed added to every trial's seed"),
        only: str = typer.Option("", "--only", help="comma-separated task ids to keep"),
        perception: str = typer.Option(
            "", "--perception", help="detector engine (default: [perception] engine)"
        ),
        out: str = typer.Option("", "--out", help="output directory (default: [bench] out_dir)"),
    ) -> None:
        """Run tasks x trials x agents and write report.md, trials.json and success.png."""
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeRemainingColumn,
        )

        from pfea_cli import config as config_mod
        from pfea_cli.bench import report
        from pfea_cli.bench.agents import AGENTS
        from pfea_cli.bench.runner import jobs_for, run_jobs
        from pfea_cli.sim.tasks import TaskError, load_task_paths, suite_tasks

        cfg = cli_common.load_config()
        if perception:
            cfg = config_mod.replace(cfg, "perception", engine=perception)
        try:
            if tasks_file:
                task_list = load_task_paths(tasks_file)
            else:
                task_list = list(suite_tasks(suite))  # an unknown suite names the known ones
        except TaskError as exc:
            raise UserError(str(exc), usage=True) from None
        if only:
            keep = {s.strip() for s in only.split(",")}
            task_list = [t for t in task_list if t.id in keep]
        agent_list = [a.strip() for a in agents.split(",") if a.strip()]
        bad = [a for a in agent_list if a not in AGENTS]
        if bad:
            raise UserError(
                f"unknown agent(s) {', '.join(bad)}; choose from {', '.join(AGENTS)}", usage=True
            )
        n = trials or cfg.bench.trials
        jobs = jobs_for(task_list, n, agent_list, brain, seed)
        command = "pfea " + " ".join(shlex.quote(a) for a in sys.argv[1:])
        n_workers = cfg.bench.workers if workers < 0 else workers
        with Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeRemainingColumn(),
            console=console,
        ) as bar:
            tid = bar.add_task("episodes", total=len(jobs))
            ok = [0]

            def progress(rec: dict) -> None:
                ok[0] += bool(rec["success"])
                bar.update(tid, advance=1, description=f"episodes ({ok[0]} ok)")

            records, wall = run_jobs(cfg, jobs, n_workers, progress)
        paths = report.write(
            Path(out or cfg.bench.out_dir), records, task_list, agent_list, wall, command
        )
        console.print(
            f"{len(records)} episodes in {wall:.0f} s ({60 * len(records) / max(wall, 1e-9):.1f} episodes/min)"  # noqa: E501
        )
        for line in report.summary_lines(records, task_list, agent_list):
            console.print(line, highlight=False)
        for kind, path in paths.items():
            console.print(f"{kind}: {path}")
