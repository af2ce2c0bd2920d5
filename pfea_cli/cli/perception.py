"""`pfea perception-bench`: how well a perception engine grounds object names on the sim scenes."""

from __future__ import annotations

import json
import math

import typer
from rich.markup import escape
from rich.table import Table

from pfea_cli import config as config_mod
from pfea_cli.cli import common as cli_common

console = cli_common.console


def _scenes(text: str) -> list[int]:
    try:
        out = [int(s) for s in text.replace(" ", "").split(",") if s]
    except ValueError:
        raise cli_common.UserError(
            f"--scenes wants numbers like 2,3,10, not '{text}'", usage=True
        ) from None
    if not out:
        raise cli_common.UserError("--scenes names no scene", usage=True)
    return out


def _mm(metres: float) -> str:
    return "-" if math.isnan(metres) else f"{metres * 1000:.1f}"


def register(app: typer.Typer) -> None:
    @app.command("perception-bench")
    def perception_bench(
        engine: str = typer.Option(
            "", "--engine", help="perception engine (default: [perception] engine)"
        ),
        scenes: str = typer.Option("2,3,10", "--scenes", help="comma-separated scene ids"),
        seeds: int = typer.Option(3, "--seeds", help="layouts (seeds 0..N-1) per scene"),
        as_json: bool = typer.Option(False, "--json", help="print the result as JSON"),
        show_failures: bool = typer.Option(False, "--failures", help="list every wrong answer"),
    ) -> None:
        """Render scenes, run the engine, and ground each object's name: precision/recall per
        category, 3D error against the simulator's truth, time per frame."""
        from pfea_cli.bench.perception import bench
        from pfea_cli.perception.engines import EngineError
        from pfea_cli.rigs.sim_rig import PerceptionError
        from pfea_cli.sim.scenes import SceneError

        def run() -> None:
            cfg = cli_common.load_config()
            if engine:
                cfg = config_mod.replace(cfg, "perception", engine=engine)
            if seeds < 1:
                raise cli_common.UserError("--seeds must be at least 1", usage=True)
            ids = _scenes(scenes)
            errors = (EngineError, PerceptionError, SceneError, FileNotFoundError)
            with cli_common.user_errors(*errors):
                result = bench(cfg, ids, seeds)
            _render(result, ids, seeds, as_json, show_failures)

        run()


def _render(result, ids: list[int], seeds: int, as_json: bool, show_failures: bool) -> None:
    per_frame = result.seconds / max(result.frames, 1)
    render = result.render_seconds / max(result.frames, 1)
    if as_json:
        cats = {
            name: {
                "queries": c.queries,
                "precision": c.precision,
                "recall": c.recall,
                "mean_error_m": None if math.isnan(c.mean_error_m) else c.mean_error_m,
            }
            for name, c in sorted(result.categories.items())
        }
        t = result.total
        console.print_json(
            json.dumps(
                {
                    "engine": result.engine,
                    "scenes": ids,
                    "seeds": seeds,
                    "frames": result.frames,
                    "seconds_per_frame": per_frame,
                    "render_seconds_per_frame": render,
                    "categories": cats,
                    "precision": t.precision,
                    "recall": t.recall,
                    "mean_error_m": None if math.isnan(t.mean_error_m) else t.mean_error_m,
                    "failures": result.failures,
                }
            )
        )
        return
    table = Table(
        title=f"perception-bench: {result.engine}, scenes {','.join(map(str, ids))}, "
        f"{seeds} seed(s)"
    )
    for col in ("category", "queries", "precision", "recall", "3D error mm"):
        table.add_column(col, justify="left" if col == "category" else "right")
    rows = sorted(result.categories.items())
    for name, c in [*rows, ("all", result.total)]:
        table.add_row(
            name,
            str(c.queries),
            f"{c.precision:.2f}",
            f"{c.recall:.2f}",
            _mm(c.mean_error_m),
            end_section=name == rows[-1][0] if rows else False,
        )
    console.print(table)
    console.print(
        f"{result.frames} frames, {per_frame * 1000:.0f} ms per frame in observe() "
        f"(of which render {render * 1000:.0f} ms)"
    )
    if result.failures:
        if show_failures:
            for line in result.failures:
                console.print(f"  {escape(line)}")
        else:
            n = len(result.failures)
            console.print(f"{n} wrong or missing answers (--failures lists them)")
