"""How fast the simulator runs one pick-and-place in DIRECT mode, and with the `--gui` window
(what `pfea sim-bench [--gui]` shows)."""

from __future__ import annotations

import os
import statistics
import time
from typing import Any

from pfea_cli import config as config_mod
from pfea_cli.rigs.sim_rig import make_rig
from pfea_cli.sim.tasks import paper_tasks


class SimSpeedError(ValueError):
    """The scene has nothing to time."""


def pick_place_call(scene: int) -> tuple[str, ...]:
    """The first pick-and-place of the first paper task in `scene` (what is timed)."""
    for t in paper_tasks():
        if t.scene == scene and not t.replace:
            for call in t.oracle:
                if call[0] in ("pick_place", "stack_on"):
                    return tuple(call)
    raise SimSpeedError(f"no paper task in scene {scene} has a pick-and-place; try --scene 3")


def time_trial(
    cfg: config_mod.Config, scene: int, seed: int, call: tuple[str, ...], gui: bool = False
) -> dict:
    """Build `scene` with layout `seed`, run `call` once; wall time, physics steps, renders."""
    t0 = time.perf_counter()
    rig = make_rig(cfg, scene, seed, gui=gui)
    with rig:
        build_s = time.perf_counter() - t0
        w = rig.world
        steps0, render0, renders0 = w.steps, w.render_s, w.renders
        t1 = time.perf_counter()
        result = getattr(rig.skills, call[0])(*call[1:])
        wall = time.perf_counter() - t1
        steps = w.steps - steps0
        return {
            "seed": seed,
            "ok": result.ok,
            "message": result.message,
            "wall_s": wall,
            "build_s": build_s,
            "steps": steps,
            "sim_s": steps * cfg.sim.time_step_s,
            "render_s": w.render_s - render0,
            "renders": w.renders - renders0,
        }


def sim_speed(
    cfg: config_mod.Config, scene: int, seed: int, trials: int, gui: bool = False
) -> dict[str, Any]:
    """Time `trials` pick-and-places (seeds seed, seed+1, ...) with the window off; with `gui`,
    the same ones again with the window open (paced by `[gui] pace`) under "gui"."""
    cfg = config_mod.replace(cfg, "sim", gui=False)
    call = pick_place_call(scene)
    rows = [time_trial(cfg, scene, seed + k, call) for k in range(trials)]
    walls = [r["wall_s"] for r in rows]
    out: dict[str, Any] = {
        "scene": scene,
        "call": list(call),
        "trials": rows,
        "mean_wall_s": statistics.fmean(walls),
        "max_wall_s": max(walls),
        "ok": sum(r["ok"] for r in rows),
    }
    if gui:
        gui_rows = [time_trial(cfg, scene, seed + k, call, gui=True) for k in range(trials)]
        gui_mean = statistics.fmean(r["wall_s"] for r in gui_rows)
        out["gui"] = {
            "pace": cfg.gui.pace,
            "trials": gui_rows,
            "mean_wall_s": gui_mean,
            "x_direct": gui_mean / out["mean_wall_s"],
            "ok": sum(r["ok"] for r in gui_rows),
        }
    out["load_average"] = list(os.getloadavg())
    return out
