"""Scenes as data (scenes.toml) and their random, non-overlapping layouts."""

from __future__ import annotations

import math
import random
import tomllib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from pfea_cli.config import Config
from pfea_cli.knowledge import catalog
from pfea_cli.sim.world import World

SCENES_PATH = Path(__file__).with_name("scenes.toml")
TABLE_X = (0.33, 0.72)
"""Where objects may be placed, metres (robot base frame): reachable and in the camera's view."""
TABLE_Y = (-0.36, 0.36)
GAP_M = 0.025
"""Free space kept between objects' footprint circles."""


class SceneError(ValueError):
    pass


@dataclass(frozen=True)
class Scene:
    id: int
    name: str
    kind: str
    objects: tuple[str, ...]


@lru_cache(maxsize=1)
def scenes() -> dict[int, Scene]:
    data = tomllib.loads(SCENES_PATH.read_text(encoding="utf-8"))["scenes"]
    out = {}
    for key, raw in data.items():
        sid = int(key)
        for name in raw["objects"]:
            catalog.get(name)  # fail early on a typo
        out[sid] = Scene(sid, raw["name"], raw["kind"], tuple(raw["objects"]))
    return dict(sorted(out.items()))


def get_scene(sid: int) -> Scene:
    all_scenes = scenes()
    if sid not in all_scenes:
        raise SceneError(
            f"no scene {sid}; scenes are {', '.join(map(str, all_scenes))} (see `pfea scenes`)"
        )
    return all_scenes[sid]


def layout(objects: tuple[str, ...], seed: int) -> dict[str, tuple[float, float, float]]:
    """Random (x, y, yaw) per object; containers first (they need the most room). Fixtures (a
    desk mat) lie flat at the middle of the placement area, under the objects."""
    rng = random.Random(seed)
    all_entries = [catalog.get(n) for n in objects]
    fixtures = {e.name: ((TABLE_X[0] + TABLE_X[1]) / 2, 0.0, 0.0) for e in all_entries if e.fixture}
    entries = sorted(
        (e for e in all_entries if not e.fixture),
        key=lambda e: (not e.container, -max(e.footprint_m)),
    )
    for _attempt in range(200):
        placed: dict[str, tuple[float, float, float, float]] = {}
        ok = True
        for e in entries:
            fx, fy = e.footprint_m
            r = math.hypot(fx, fy) / 2
            for _ in range(300):
                x = rng.uniform(TABLE_X[0] + r * 0.6, TABLE_X[1] - r * 0.6)
                y = rng.uniform(TABLE_Y[0] + r * 0.6, TABLE_Y[1] - r * 0.6)
                if all(
                    math.hypot(x - px, y - py) > r + pr + GAP_M for px, py, _, pr in placed.values()
                ):
                    yaw = (
                        rng.uniform(-math.pi / 2, math.pi / 2)
                        if not e.container
                        else rng.uniform(-0.4, 0.4)
                    )
                    placed[e.name] = (x, y, yaw, r)
                    break
            else:
                ok = False
                break
        if ok:
            return {**fixtures, **{n: (x, y, yaw) for n, (x, y, yaw, _) in placed.items()}}
    raise SceneError(f"could not lay out {len(objects)} objects without overlap; remove some")


def build_scene(
    cfg: Config, sid: int, seed: int, replace: dict[str, str] | None = None, gui: bool | None = None
) -> World:
    """A new World holding scene `sid` laid out from `seed` (`replace` swaps objects by name)."""
    scene = get_scene(sid)
    names = tuple((replace or {}).get(n, n) for n in scene.objects)
    poses = layout(names, seed)
    world = World(cfg, gui=gui)
    try:
        for name in names:
            x, y, yaw = poses[name]
            world.add(catalog.get(name), x, y, yaw)
        world.settle()
    except Exception:
        world.close()
        raise
    return world
