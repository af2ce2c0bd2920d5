"""`pfea perception-bench`: measure a perception engine on the simulator's scenes.

Render each scene, observe it with the engine, ground every object's catalog label, and score the
answer against the simulator's truth (by 3D distance): precision, recall and error per category.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Any

from pfea_cli.config import Config
from pfea_cli.messages import ObjectView

log = logging.getLogger(__name__)

CORRECT_M = 0.03
"""A grounded view this close (xy) to the queried object's true centre, or centred inside its
true box (a screwdriver's handle is 4 cm from its body origin), is the right object."""


@dataclass
class CategoryScore:
    queries: int = 0
    answered: int = 0
    """Queries grounded to some object (the rest: not seen, or ambiguous)."""
    correct: int = 0
    errors_m: list[float] = field(default_factory=list)
    """3D error of each correct answer against the simulator's truth."""

    @property
    def precision(self) -> float:
        return self.correct / self.answered if self.answered else 0.0

    @property
    def recall(self) -> float:
        return self.correct / self.queries if self.queries else 0.0

    @property
    def mean_error_m(self) -> float:
        return sum(self.errors_m) / len(self.errors_m) if self.errors_m else float("nan")

    def to_json(self) -> dict[str, Any]:
        error = self.mean_error_m
        return {
            "queries": self.queries,
            "precision": self.precision,
            "recall": self.recall,
            "mean_error_m": None if math.isnan(error) else error,
        }


@dataclass
class BenchResult:
    engine: str
    frames: int = 0
    seconds: float = 0.0
    """Time in observe() (render included), summed over frames."""
    render_seconds: float = 0.0
    categories: dict[str, CategoryScore] = field(default_factory=dict)
    failures: list[str] = field(default_factory=list)
    """'scene 3 seed 0: red block -> ...' for every wrong or missing answer."""
    confusions: dict[tuple[str, str], int] = field(default_factory=dict)
    """(true label, perceived label) -> count, for every object the view at its place calls
    something else ('(missed)' when no view is there)."""
    category_confusions: dict[tuple[str, str], int] = field(default_factory=dict)
    """(true category, perceived category) -> count, likewise."""

    @property
    def total(self) -> CategoryScore:
        t = CategoryScore()
        for c in self.categories.values():
            t.queries += c.queries
            t.answered += c.answered
            t.correct += c.correct
            t.errors_m += c.errors_m
        return t

    @property
    def seconds_per_frame(self) -> float:
        return self.seconds / max(self.frames, 1)

    @property
    def render_seconds_per_frame(self) -> float:
        return self.render_seconds / max(self.frames, 1)

    def to_json(self, scenes: list[int], seeds: int) -> dict[str, Any]:
        """What `pfea perception-bench --json` prints."""
        total = self.total.to_json()
        return {
            "engine": self.engine,
            "scenes": scenes,
            "seeds": seeds,
            "frames": self.frames,
            "seconds_per_frame": self.seconds_per_frame,
            "render_seconds_per_frame": self.render_seconds_per_frame,
            "categories": {name: c.to_json() for name, c in sorted(self.categories.items())},
            "precision": total["precision"],
            "recall": total["recall"],
            "mean_error_m": total["mean_error_m"],
            "failures": self.failures,
            "confusions": _pairs(self.confusions),
            "category_confusions": _pairs(self.category_confusions),
        }


def _at(view: ObjectView, truth: ObjectView) -> bool:
    """The view stands where the true object does."""
    x, y = view.position[:2]
    if math.dist((x, y), _truth_point(truth)[:2]) < CORRECT_M:
        return True
    lo, hi = truth.aabb_min, truth.aabb_max
    return lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1]


def _pairs(counts: dict[tuple[str, str], int]) -> list[dict[str, Any]]:
    ranked = sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))
    return [{"true": t, "seen": p, "count": n} for (t, p), n in ranked]


def _confuse(result: BenchResult, truth: ObjectView, views: tuple[ObjectView, ...]) -> None:
    """Count what the view standing where `truth` stands calls it, when that is wrong."""
    want = _truth_point(truth)
    near = min(views, key=lambda v: math.dist(v.position[:2], want[:2]), default=None)
    if near is None or not _at(near, truth):
        seen, category = "(missed)", "(missed)"
    else:
        seen, category = near.label, near.category
    if seen != truth.label:
        key = (truth.label, seen)
        result.confusions[key] = result.confusions.get(key, 0) + 1
    if category != truth.category:
        key = (truth.category, category)
        result.category_confusions[key] = result.category_confusions.get(key, 0) + 1


def _truth_point(view: ObjectView) -> tuple[float, float, float]:
    # xy of the body origin (a triangle's AABB centre is not its centre), z of its AABB centre.
    origin = view.attributes.get("origin", view.position)
    return (float(origin[0]), float(origin[1]), view.position[2])


def bench(cfg: Config, scenes: list[int], seeds: int) -> BenchResult:
    """Render each scene, observe it with `cfg.perception.engine`, and ground every object's
    catalog label: is the answer the right object (by 3D distance to the truth)?"""
    from pfea_cli.perception.grounding import GroundingError, ground
    from pfea_cli.rigs.sim_rig import make_rig

    result = BenchResult(cfg.perception.engine)
    for sid in scenes:
        for seed in range(seeds):
            with make_rig(cfg, sid, seed) as rig:
                render0 = rig.world.render_s
                t = time.perf_counter()
                obs = rig.detector.observe()
                result.seconds += time.perf_counter() - t
                result.render_seconds += rig.world.render_s - render0
                result.frames += 1
                for truth in rig.world.true_views():
                    _confuse(result, truth, obs.objects)
                    score = result.categories.setdefault(truth.category, CategoryScore())
                    score.queries += 1
                    where = f"scene {sid} seed {seed}: '{truth.label}'"
                    try:
                        got = ground(truth.label, obs)
                    except GroundingError as exc:
                        result.failures.append(f"{where} -> {exc}")
                        continue
                    score.answered += 1
                    want = _truth_point(truth)
                    if _at(got, truth):
                        score.correct += 1
                        score.errors_m.append(math.dist(got.position, want))
                    else:
                        result.failures.append(f"{where} -> {got.name} ({got.label}), wrong object")
    log.info("perception bench %s: %d frames", result.engine, result.frames)
    return result
