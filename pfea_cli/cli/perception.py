"""`pfea perception-bench`: how well a perception engine grounds object names on the sim scenes."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Annotated

import typer
from rich.table import Table

from pfea_cli import config as config_mod
from pfea_cli.cli import common as cli_common
from pfea_cli.cli.common import default, plain

if TYPE_CHECKING:
    from pfea_cli.bench.perception import BenchResult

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


Engine = Annotated[
    str | None,
    typer.Option("--engine", help=f"perception engine ({default('perception', 'engine')})"),
]
Scenes = Annotated[str, typer.Option("--scenes", help="comma-separated scene ids")]
Seeds = Annotated[int, typer.Option("--seeds", help="layouts (seeds 0..N-1) per scene")]
Json = Annotated[bool, typer.Option("--json", help="print the result as JSON")]
Failures = Annotated[bool, typer.Option("--failures", help="list every wrong answer")]


def perception_bench(
    engine: Engine = None,
    scenes: Scenes = "2,3,10",
    seeds: Seeds = 3,
    as_json: Json = False,
    show_failures: Failures = False,
) -> None:
    """Render scenes, run the engine, and ground each object's name: precision/recall per
    category, 3D error against the simulator's truth, time per frame."""
    from pfea_cli.bench.perception import bench
    from pfea_cli.perception.engines import EngineError
    from pfea_cli.rigs.sim_rig import PerceptionError
    from pfea_cli.sim.scenes import SceneError

    cfg = cli_common.load_config()
    if engine:
        cfg = config_mod.replace(cfg, "perception", engine=engine)
    if seeds < 1:
        raise cli_common.UserError("--seeds must be at least 1", usage=True)
    ids = _scenes(scenes)
    errors = (EngineError, PerceptionError, SceneError, FileNotFoundError)
    with cli_common.user_errors(*errors):
        result = bench(cfg, ids, seeds)
    if as_json:
        cli_common.print_json(result.to_json(ids, seeds))
    else:
        _render(result, ids, seeds, show_failures)


def _seen_as(result: BenchResult, category: str) -> str:
    """'tool 2, (missed) 1': what objects of `category` were seen as instead."""
    wrong = [(p, n) for (t, p), n in result.category_confusions.items() if t == category]
    return ", ".join(f"{p} {n}" for p, n in sorted(wrong, key=lambda kv: -kv[1])) or "-"


def _render(result: BenchResult, ids: list[int], seeds: int, show_failures: bool) -> None:
    scene_ids = ",".join(map(str, ids))
    table = Table(title=f"perception-bench: {result.engine}, scenes {scene_ids}, {seeds} seed(s)")
    for col in ("category", "queries", "precision", "recall", "3D error mm", "seen as"):
        table.add_column(col, justify="right" if col in ("queries", "precision") else "left")
    rows = sorted(result.categories.items())
    for name, c in [*rows, ("all", result.total)]:
        table.add_row(
            plain(name),
            str(c.queries),
            f"{c.precision:.2f}",
            f"{c.recall:.2f}",
            _mm(c.mean_error_m),
            plain(_seen_as(result, name)),
            end_section=name == rows[-1][0] if rows else False,
        )
    console.print(table)
    if result.confusions:
        top = sorted(result.confusions.items(), key=lambda kv: (-kv[1], kv[0]))[:10]
        listed = ", ".join(f"{t} as {p} x{n}" for (t, p), n in top)
        console.print(f"confusions: {plain(listed)}")
    console.print(
        f"{result.frames} frames, {result.seconds_per_frame * 1000:.0f} ms per frame in observe() "
        f"(of which render {result.render_seconds_per_frame * 1000:.0f} ms)"
    )
    if result.failures:
        if show_failures:
            for line in result.failures:
                console.print(f"  {plain(line)}")
        else:
            n = len(result.failures)
            console.print(f"{n} wrong or missing answers (--failures lists them)")
