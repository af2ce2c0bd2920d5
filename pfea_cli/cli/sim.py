"""Simulator commands: `pfea scenes | tasks | oracle`."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.table import Table

from pfea_cli.cli import common as cli_common
from pfea_cli.cli.common import GuiFlag, JsonFlag, SeedOption, plain

console = cli_common.console

TaskFile = Annotated[
    Path | None, typer.Option("--file", help="a task TOML file (default: the paper's 20)")
]


def _names(value: Any) -> str:
    return ", ".join(map(str, value)) if isinstance(value, (list, tuple)) else str(value)


def goal_summary(goal: tuple[dict[str, Any], ...] | list[dict[str, Any]]) -> str:
    """A goal's clauses in one line: 'category:block in category:bowl (same color)'."""
    parts = []
    for c in goal:
        pred, objs = c["pred"], _names(c.get("objects", "all"))
        if pred in ("in", "not_in"):
            text = f"{objs} {pred.replace('_', ' ')} {_names(c.get('container', '?'))}"
        elif pred == "on":
            text = f"{objs} on {_names(c.get('base', '?'))}"
        elif pred == "stack":
            text = f"stack {objs}" + (f" on {_names(c['base'])}" if c.get("base") else "")
            text += " (any order)" if c.get("order") == "any" else " (bottom to top)"
        else:
            text = f"{objs} {pred} over {_names(c.get('containers', []))}"
        if c.get("except"):
            text += f" except {_names(c['except'])}"
        if c.get("match"):
            text += f" ({c['match'].replace('_', ' ')})"
        parts.append(text)
    return "; ".join(parts)


def _task_dict(t: Any) -> dict[str, Any]:
    return {
        "id": t.id,
        "scene": t.scene,
        "prompted": t.prompted,
        "type": t.type,
        "instruction": t.instruction,
        "goal": list(t.goal),
        "goal_summary": goal_summary(t.goal),
        "oracle": [list(call) for call in t.oracle],
        "replace": t.replace,
        "paper": t.paper,
    }


def _load_tasks(file: Path | None) -> list[Any]:
    from pfea_cli.sim.tasks import TaskError, load_tasks, paper_tasks

    try:
        return list(load_tasks(file)) if file else list(paper_tasks())
    except TaskError as exc:
        cli_common.fail(str(exc).splitlines()[0], code=2)


def scenes(as_json: JsonFlag = False) -> None:
    """List the simulated scenes (the paper's Table "sim_data")."""
    from pfea_cli.sim.scenes import scenes as all_scenes

    rows = list(all_scenes().values())
    if as_json:
        cli_common.print_json([dataclasses.asdict(s) for s in rows])
        return
    table = Table(title=f"{len(rows)} scenes")
    for col in ("id", "name", "kind", "objects"):
        table.add_column(col, overflow="fold")
    for s in rows:
        table.add_row(str(s.id), plain(s.name), plain(s.kind), plain(", ".join(s.objects)))
    console.print(table)


def tasks(file: TaskFile = None, as_json: JsonFlag = False) -> None:
    """List tasks: id, scene, prompted, type, instruction and goal."""
    rows = _load_tasks(file)
    if as_json:
        cli_common.print_json([_task_dict(t) for t in rows])
        return
    table = Table(title=f"{len(rows)} tasks")
    for col in ("id", "scene", "prompted", "type", "instruction", "goal"):
        table.add_column(col, overflow="fold")
    for t in rows:
        prompted = "yes" if t.prompted else "no"
        cells = (t.id, str(t.scene), prompted, t.type, t.instruction, goal_summary(t.goal))
        table.add_row(*map(plain, cells))
    console.print(table)


def _find_task(task_id: str, file: Path | None) -> Any:
    known = _load_tasks(file)
    task = next((t for t in known if t.id == task_id), None)
    if task is None:
        cli_common.fail(f"no task '{task_id}'; known: {', '.join(t.id for t in known)}", code=2)
    if not task.oracle:
        cli_common.fail(f"task '{task_id}' has no oracle; add oracle = [[skill, args...], ...]")
    return task


def oracle(
    task_id: Annotated[str, typer.Argument(help="task id, e.g. p03 (see `pfea tasks`)")],
    seed: SeedOption = 0,
    gui: GuiFlag = False,
    file: TaskFile = None,
) -> None:
    """Run a task's scripted oracle; check its goal on the true state (exit 0: it holds)."""
    from pfea_cli.knowledge.catalog import CatalogError
    from pfea_cli.knowledge.goals import GoalError
    from pfea_cli.rigs.sim_rig import PerceptionError, make_rig, run_oracle
    from pfea_cli.sim.scenes import SceneError

    task = _find_task(task_id, file)
    cfg = cli_common.load_config()
    console.print(
        f"[bold]{plain(task.id)}[/bold] (scene {task.scene}, seed {seed}): "
        f"{plain(task.instruction)}"
    )
    errors = (SceneError, CatalogError, PerceptionError, GoalError, RuntimeError)
    with cli_common.user_errors(*errors):
        with make_rig(cfg, task.scene, seed, replace=task.replace or None, gui=gui) as rig:
            t0 = time.perf_counter()
            for r in run_oracle(rig, task):
                mark = "[green]ok[/green]" if r.ok else "[red]failed[/red]"
                args = plain(", ".join(map(repr, r.args)))
                console.print(f"  {mark} {plain(r.skill)}({args}): {plain(r.message)}")
            problems = rig.goal_problems(task.goal)
            console.print(f"  [dim]{time.perf_counter() - t0:.1f} s wall[/dim]")
            if gui and console.is_terminal:
                typer.prompt("press Enter to close the window", default="", show_default=False)
    if problems:
        console.print("[red]goal does not hold:[/red] " + plain("; ".join(problems)))
        raise typer.Exit(1)
    console.print(f"[green]goal holds:[/green] {plain(goal_summary(task.goal))}")
