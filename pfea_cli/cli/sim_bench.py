"""`pfea sim-bench`: the simulator's speed on one pick-and-place (bench/sim_speed.py measures)."""

from __future__ import annotations

from typing import Annotated, Any

import typer
from rich.table import Table

from pfea_cli.cli import common as cli_common
from pfea_cli.cli.common import JsonFlag, UserError, console, plain

COLUMNS = (
    "seed",
    "ok",
    "wall s",
    "physics steps",
    "sim s",
    "x real time",
    "render s",
    "renders",
    "scene build s",
)


def sim_bench(
    scene: Annotated[
        int, typer.Option("--scene", help="scene whose first paper pick-and-place is timed")
    ] = 3,
    seed: Annotated[
        int, typer.Option("--seed", help="layout seed of the first trial (then +1 each)")
    ] = 0,
    trials: Annotated[
        int, typer.Option("--trials", min=1, help="how many pick-and-places to time")
    ] = 3,
    as_json: JsonFlag = False,
) -> None:
    """Time one pick-and-place in DIRECT mode: wall time, physics steps, render time."""
    from pfea_cli.bench.sim_speed import SimSpeedError, sim_speed
    from pfea_cli.knowledge.catalog import CatalogError
    from pfea_cli.sim.scenes import SceneError

    cfg = cli_common.load_config()
    try:
        with cli_common.user_errors(SceneError, CatalogError):
            summary = sim_speed(cfg, scene, seed, trials)
    except SimSpeedError as exc:
        raise UserError(str(exc), usage=True) from None
    if as_json:
        cli_common.print_json(summary)
    else:
        _render(summary, trials)


def _render(summary: dict[str, Any], trials: int) -> None:
    call = summary["call"]
    title = f"scene {summary['scene']}: {call[0]}({', '.join(map(repr, call[1:]))}), DIRECT mode"
    table = Table(title=plain(title))
    for col in COLUMNS:
        table.add_column(col, justify="right")
    for r in summary["trials"]:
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
    for r in summary["trials"]:
        if not r["ok"]:
            console.print(f"[red]seed {r['seed']} failed:[/red] {plain(r['message'])}")
