"""Simulator commands: `pfea scenes | tasks | sim-bench | oracle | config`."""

from __future__ import annotations

import ast
import dataclasses
import inspect
import json
import math
import statistics
import time
from pathlib import Path
from typing import Any

import typer
from rich.markup import escape
from rich.table import Table

from pfea_cli import config as config_mod
from pfea_cli.cli import common as cli_common

console = cli_common.console

CONFIG_HEADER = """\
# pfea configuration. Every setting is listed with its default; a file passed with --config or
# $PFEA_CONFIG may set any subset, and an unknown section or key is an error that names it.
# The defaults live in pfea_cli/config.py; this file is generated from it with
#   pfea config --dump --comments --defaults > config.toml
# and tests/test_config.py keeps the two equal.
"""


def _fail(message: str, code: int = 1) -> None:
    cli_common.fail(message, code)  # it escapes rich markup ("[sim] gui" is TOML, not a style)


def _config() -> config_mod.Config:
    try:
        return cli_common.load_config()
    except cli_common.UserError as exc:
        if cli_common.STATE.debug:
            raise
        _fail(str(exc), 2 if exc.usage else 1)
        raise  # unreachable: _fail exits


# ---------------------------------------------------------------- config as TOML


def field_docs(source: str | Path | None = None) -> dict[str, dict[str, str]]:
    """Field docstrings of every class in config.py: {class name: {field: docstring}}.

    Python keeps no attribute docstrings at runtime, so they are read from the source's AST: a
    string statement right after an annotated assignment documents that field.
    """
    path = Path(source) if source else Path(config_mod.__file__)
    tree = ast.parse(path.read_text(encoding="utf-8"))
    docs: dict[str, dict[str, str]] = {}
    for node in tree.body:
        if not isinstance(node, ast.ClassDef):
            continue
        fields: dict[str, str] = {}
        for stmt, nxt in zip(node.body, node.body[1:], strict=False):
            if (
                isinstance(stmt, ast.AnnAssign)
                and isinstance(stmt.target, ast.Name)
                and isinstance(nxt, ast.Expr)
                and isinstance(nxt.value, ast.Constant)
                and isinstance(nxt.value.value, str)
            ):
                fields[stmt.target.id] = inspect.cleandoc(nxt.value.value)
        docs[node.name] = fields
    return docs


def toml_value(value: Any) -> str:
    """One TOML value (the config only holds bools, numbers, strings and tuples of them)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)  # shortest text that reads back as the same float
    if isinstance(value, str):
        # JSON's escapes are valid in TOML basic strings; TOML also forbids a raw DEL.
        return json.dumps(value, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {toml_value(v)}" for k, v in value.items()) + " }"
    raise ValueError(f"cannot write {value!r} ({type(value).__name__}) as TOML")


def _comment(text: str) -> list[str]:
    return [f"# {line}".rstrip() for line in text.splitlines()]


def config_toml(cfg: config_mod.Config, comments: bool = False) -> str:
    """`cfg` as a TOML document that config.load() reads back equal; with `comments`, each key
    is preceded by its field's docstring and the file by a header."""
    docs = field_docs() if comments else {}
    lines = [CONFIG_HEADER.rstrip("\n")] if comments else []
    scalars, sections = [], []
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        (sections if dataclasses.is_dataclass(value) else scalars).append((f.name, value))
    for name, value in scalars:
        if comments and name in docs.get(type(cfg).__name__, {}):
            lines += _comment(docs[type(cfg).__name__][name])
        lines.append(f"{name} = {toml_value(value)}")
    for name, section in sections:
        if lines:
            lines.append("")
        lines.append(f"[{name}]")
        section_docs = docs.get(type(section).__name__, {})
        for f in dataclasses.fields(section):
            if comments and f.name in section_docs:
                lines += _comment(section_docs[f.name])
            lines.append(f"{f.name} = {toml_value(getattr(section, f.name))}")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------- tasks and scenes as text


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
        _fail(str(exc).splitlines()[0], code=2)
        raise  # unreachable: fail() exits


def _pick_place_call(scene: int) -> tuple[str, ...]:
    """The first pick-and-place of the first paper task in `scene` (what sim-bench times)."""
    from pfea_cli.sim.tasks import paper_tasks

    for t in paper_tasks():
        if t.scene == scene and not t.replace:
            for call in t.oracle:
                if call[0] in ("pick_place", "stack_on"):
                    return call
    _fail(f"no paper task in scene {scene} has a pick-and-place; try --scene 3", code=2)
    raise AssertionError  # unreachable


def register(app: typer.Typer) -> None:
    @app.command()
    def scenes(as_json: bool = typer.Option(False, "--json", help="print JSON")) -> None:
        """List the simulated scenes (the paper's Table "sim_data")."""
        from pfea_cli.sim.scenes import scenes as all_scenes

        rows = list(all_scenes().values())
        if as_json:
            console.print_json(json.dumps([dataclasses.asdict(s) for s in rows]))
            return
        table = Table(title=f"{len(rows)} scenes")
        for col in ("id", "name", "kind", "objects"):
            table.add_column(col, overflow="fold")
        for s in rows:
            table.add_row(str(s.id), s.name, s.kind, ", ".join(s.objects))
        console.print(table)

    @app.command()
    def tasks(
        file: Path = typer.Option(
            None, "--file", help="a task TOML file (default: the paper's 20)"
        ),
        as_json: bool = typer.Option(False, "--json", help="print JSON"),
    ) -> None:
        """List tasks: id, scene, prompted, type, instruction and goal."""
        rows = _load_tasks(file)
        if as_json:
            console.print_json(json.dumps([_task_dict(t) for t in rows]))
            return
        table = Table(title=f"{len(rows)} tasks")
        for col in ("id", "scene", "prompted", "type", "instruction", "goal"):
            table.add_column(col, overflow="fold")
        for t in rows:
            table.add_row(
                t.id,
                str(t.scene),
                "yes" if t.prompted else "no",
                t.type,
                t.instruction,
                goal_summary(t.goal),
            )
        console.print(table)

    @app.command("sim-bench")
    def sim_bench(
        scene: int = typer.Option(
            3, "--scene", help="scene whose first paper pick-and-place is timed"
        ),
        seed: int = typer.Option(0, "--seed", help="layout seed of the first trial (then +1 each)"),
        trials: int = typer.Option(3, "--trials", min=1, help="how many pick-and-places to time"),
        as_json: bool = typer.Option(False, "--json", help="print JSON"),
    ) -> None:
        """Time one pick-and-place in DIRECT mode: wall time, physics steps, render time."""
        from pfea_cli.knowledge.catalog import CatalogError
        from pfea_cli.rigs.sim_rig import make_rig
        from pfea_cli.sim.scenes import SceneError

        cfg = config_mod.replace(_config(), "sim", gui=False)
        call = _pick_place_call(scene)
        rows = []
        for k in range(trials):
            t0 = time.perf_counter()
            with cli_common.user_errors(SceneError, CatalogError):
                rig = make_rig(cfg, scene, seed + k)
            with rig:
                build_s = time.perf_counter() - t0
                w = rig.world
                steps0, render0, renders0 = w.steps, w.render_s, w.renders
                t1 = time.perf_counter()
                result = getattr(rig.skills, call[0])(*call[1:])
                wall = time.perf_counter() - t1
                steps = w.steps - steps0
                rows.append(
                    {
                        "seed": seed + k,
                        "ok": result.ok,
                        "message": result.message,
                        "wall_s": wall,
                        "build_s": build_s,
                        "steps": steps,
                        "sim_s": steps * cfg.sim.time_step_s,
                        "render_s": w.render_s - render0,
                        "renders": w.renders - renders0,
                    }
                )
        walls = [r["wall_s"] for r in rows]
        summary = {
            "scene": scene,
            "call": list(call),
            "trials": rows,
            "mean_wall_s": statistics.fmean(walls),
            "max_wall_s": max(walls),
            "ok": sum(r["ok"] for r in rows),
        }
        if as_json:
            console.print_json(json.dumps(summary))
            return
        table = Table(
            title=f"scene {scene}: {call[0]}({', '.join(map(repr, call[1:]))}), DIRECT mode"
        )
        for col in (
            "seed",
            "ok",
            "wall s",
            "physics steps",
            "sim s",
            "x real time",
            "render s",
            "renders",
            "scene build s",
        ):
            table.add_column(col, justify="right")
        for r in rows:
            table.add_row(
                str(r["seed"]),
                "yes" if r["ok"] else "[red]no[/red]",
                f"{r['wall_s']:.3f}",
                str(r["steps"]),
                f"{r['sim_s']:.2f}",
                f"{r['sim_s'] / r['wall_s']:.1f}",
                f"{r['render_s']:.3f}",
                str(r["renders"]),
                f"{r['build_s']:.2f}",
            )
        console.print(table)
        console.print(
            f"wall time per pick-and-place: mean {summary['mean_wall_s']:.3f} s, "
            f"max {summary['max_wall_s']:.3f} s over {trials} trial(s); "
            f"{summary['ok']}/{trials} succeeded"
        )
        for r in rows:
            if not r["ok"]:
                console.print(f"[red]seed {r['seed']} failed:[/red] {r['message']}")

    @app.command()
    def oracle(
        task_id: str = typer.Argument(..., help="task id, e.g. p03 (see `pfea tasks`)"),
        seed: int = typer.Option(0, "--seed", help="layout seed"),
        gui: bool = typer.Option(False, "--gui", help="open the PyBullet window"),
        file: Path = typer.Option(None, "--file", help="task TOML file (default: the paper's)"),
    ) -> None:
        """Run a task's scripted oracle; check its goal on the true state (exit 0: it holds)."""
        from pfea_cli.knowledge.catalog import CatalogError
        from pfea_cli.knowledge.goals import GoalError
        from pfea_cli.rigs.sim_rig import PerceptionError, make_rig, run_oracle
        from pfea_cli.sim.scenes import SceneError

        known = _load_tasks(file)
        task = next((t for t in known if t.id == task_id), None)
        if task is None:
            _fail(f"no task '{task_id}'; known: {', '.join(t.id for t in known)}", code=2)
            return
        if not task.oracle:
            _fail(f"task '{task_id}' has no oracle; add oracle = [[skill, args...], ...]")
        cfg = _config()
        console.print(
            f"[bold]{task.id}[/bold] (scene {task.scene}, seed {seed}): {escape(task.instruction)}"
        )
        with cli_common.user_errors(
            SceneError, CatalogError, PerceptionError, GoalError, RuntimeError
        ):
            with make_rig(cfg, task.scene, seed, replace=task.replace or None, gui=gui) as rig:
                t0 = time.perf_counter()
                for r in run_oracle(rig, task):
                    mark = "[green]ok[/green]" if r.ok else "[red]failed[/red]"
                    args = escape(", ".join(map(repr, r.args)))
                    console.print(f"  {mark} {r.skill}({args}): {escape(r.message)}")
                problems = rig.goal_problems(task.goal)
                console.print(f"  [dim]{time.perf_counter() - t0:.1f} s wall[/dim]")
                if gui and console.is_terminal:
                    typer.prompt("press Enter to close the window", default="", show_default=False)
        if problems:
            console.print("[red]goal does not hold:[/red] " + escape("; ".join(problems)))
            raise typer.Exit(1)
        console.print(f"[green]goal holds:[/green] {escape(goal_summary(task.goal))}")

    @app.command("config")
    def config_cmd(
        dump: bool = typer.Option(False, "--dump", help="print the effective config as TOML"),
        comments: bool = typer.Option(
            False, "--comments", help="with --dump: each key's docstring"
        ),
        defaults: bool = typer.Option(False, "--defaults", help="with --dump: ignore config files"),
    ) -> None:
        """Show the configuration (`--dump --comments --defaults` regenerates config.toml)."""
        if not dump:
            _fail("say what to show: `pfea config --dump [--comments] [--defaults]`", code=2)
        cfg = config_mod.Config() if defaults else _config()
        # Console.out: no markup, highlighting or wrapping, so the text stays valid TOML.
        console.out(config_toml(cfg, comments=comments), end="", highlight=False)
