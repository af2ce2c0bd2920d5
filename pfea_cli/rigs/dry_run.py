"""Rehearse in the simulator before a real arm moves (`--dry-run`, [arm] require_dry_run).

Each round: look with the real camera, build a simulated twin of what was seen (catalog entries
at the perceived positions and headings), run one plan -> programs -> evaluate attempt on the
twin, and only when the twin's evaluator says done replay *that* plan and *those* programs on
the real arm (the brain is not asked again, so what runs is what was rehearsed). A failed
rehearsal ends the run with the arm untouched. Up to [agent] max_attempts rounds.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Callable
from typing import Any

from pfea_cli.agent.brain import Brain
from pfea_cli.agent.loop import AgentLoop, Attempt, RunResult
from pfea_cli.config import Config, replace
from pfea_cli.knowledge import catalog
from pfea_cli.messages import ObjectView, Observation, Plan, Program, Step, Verdict
from pfea_cli.rigs.sim_rig import make_detector
from pfea_cli.sim.world import World
from pfea_cli.skills.vlamove import Skills

log = logging.getLogger(__name__)


def _entry_for(view: ObjectView) -> catalog.Entry | None:
    cat = catalog.catalog()
    if view.name in cat:
        return cat[view.name]
    label = view.label.lower()
    for e in cat.values():
        if label == e.label.lower() or label in (a.lower() for a in e.aliases):
            return e
    return None


PROXY_RGB = (0.5, 0.5, 0.5)


def _proxy(view: ObjectView) -> catalog.Entry:
    """A stand-in for an object the catalog does not know (an open-vocabulary or tabletop-seg
    label): a box, or a tray for a container, of the perceived size."""
    lo, hi = view.aabb_min, view.aabb_max
    ax, ay, h = (max(hi[i] - lo[i], 0.01) for i in range(3))
    size = [max(ax, ay), min(ax, ay), h]
    return catalog.Entry(
        name=view.name,
        label=view.label,
        category=view.category,
        color=view.color,
        shape="tray" if view.is_container else "box",
        rgb=PROXY_RGB,
        dims={"size": size, "wall": 0.01},
        container=view.is_container,
    )


def twin_world(cfg: Config, obs: Observation) -> tuple[World, list[str]]:
    """A World holding the objects seen in `obs` where they were seen (catalog entries, or boxes
    of the perceived size for what the catalog does not know); and the labels of the proxies."""
    world = World(replace(cfg, "sim", gui=False), gui=False)
    missing = []
    try:
        for v in obs.objects:
            e = _entry_for(v)
            if e is None:
                missing.append(v.label)
                e = _proxy(v)
            if e.fixture:
                continue
            fx, fy = e.footprint_m
            # Perception reports the footprint's long axis; the catalog's long side is x or y.
            yaw = v.yaw if fx >= fy else v.yaw - math.pi / 2
            world.add(e, v.position[0], v.position[1], yaw)
        world.settle()
    except Exception:
        world.close()
        raise
    return world, missing


class _Rehearsed:
    """A brain that hands out one rehearsed attempt's plan and programs; evaluates for real."""

    def __init__(self, brain: Brain, attempt: Attempt) -> None:
        self.name = brain.name
        self._brain = brain
        self._plan = attempt.plan
        self._programs = {p.step_index: p for p in attempt.programs}

    def plan(self, instruction: str, obs: Observation, feedback: str = "") -> Plan:
        return self._plan

    def convert(self, step: Step, index: int, obs: Observation, feedback: str = "") -> Program:
        return self._programs[index]

    def evaluate(self, plan: Plan, obs: Observation) -> Verdict:
        return self._brain.evaluate(plan, obs)


class DryRun:
    def __init__(
        self,
        cfg: Config,
        brain: Brain,
        rig: Any,
        report: Callable[[str], None],
        fallback: Brain | None = None,
    ) -> None:
        self.cfg = cfg
        self.brain = brain
        self.fallback = fallback
        self.rig = rig
        self.report = report
        self.stopped = False
        self._loop: AgentLoop | None = None

    def _rehearse(self, instruction: str, obs: Observation) -> RunResult:
        world, missing = twin_world(self.cfg, obs)
        try:
            if missing:
                self.report(
                    f"dry run: not in the catalog, boxes of the seen size: {', '.join(missing)}"
                )
            twin_cfg = replace(self.cfg, "perception", engine="sim-mask")
            detector = make_detector(twin_cfg, world)
            skills = Skills(world.arm, detector, approach_m=self.cfg.arm.approach_height_m)
            self._loop = AgentLoop(
                self.brain,
                skills,
                detector,
                1,
                report=lambda line: self.report(f"dry run: {line}"),
                fallback=self.fallback,
                near_miss_max_ratio=self.cfg.agent.near_miss_max_ratio,
                still_thinking_s=self.cfg.agent.still_thinking_s,
            )
            return self._loop.run(instruction)
        finally:
            world.close()

    def run(self, instruction: str) -> RunResult:
        total = RunResult(instruction, brain=self.brain.name)
        self.stopped = False
        for _ in range(max(1, self.cfg.agent.max_attempts)):
            obs = self.rig.detector.observe()
            dry = self._rehearse(instruction, obs)
            _add_timings(total, dry, "dry_run_")
            if self.stopped:
                total.message = "Stopped."
                return total
            if not dry.success or not dry.attempts:
                total.message = (
                    f"The dry run in the simulator did not succeed ({dry.message}); "
                    "the real arm did not move."
                )
                self.report(total.message)
                return total
            attempt = dry.attempts[-1]
            if not attempt.plan.steps:
                total.success, total.message = True, dry.message
                return total
            self.report("dry run: succeeded; now on the real arm.")
            self._loop = AgentLoop(
                _Rehearsed(self.brain, attempt), self.rig.skills, self.rig.detector, 1, self.report
            )
            real = self._loop.run(instruction)
            total.attempts += real.attempts
            _add_timings(total, real, "")
            total.success, total.message = real.success, real.message
            if real.success or self.stopped:
                return total
        return dataclasses.replace(
            total, message=f"I gave up after {self.cfg.agent.max_attempts} rehearsed attempts"
        )

    def stop(self) -> None:
        self.stopped = True
        if self._loop is not None:
            self._loop.stop()


def _add_timings(total: RunResult, part: RunResult, prefix: str) -> None:
    for k, v in part.timings_ms.items():
        total.timings_ms[prefix + k] = total.timings_ms.get(prefix + k, 0.0) + v
