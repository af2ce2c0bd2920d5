"""A simulated rig: world + detector + skills, wired from config (the sim composition root)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from pfea_cli.config import Config
from pfea_cli.knowledge import goals
from pfea_cli.messages import ObjectView, SkillResult
from pfea_cli.perception import engines
from pfea_cli.perception.detect import Detector, SimMaskDetector
from pfea_cli.sim.scenes import build_scene
from pfea_cli.sim.tasks import Task
from pfea_cli.sim.world import World
from pfea_cli.skills.vlamove import Skills


class PerceptionError(ValueError):
    pass


@dataclass
class Rig:
    world: World
    detector: Detector
    skills: Skills

    @property
    def arm(self):
        return self.world.arm

    def close(self) -> None:
        self.world.close()

    def __enter__(self) -> Rig:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def truth(self) -> tuple[ObjectView, ...]:
        """The simulator's TRUE state, furniture included (a goal may say 'on the mat')."""
        return self.world.true_views(fixtures=True)

    def goal_problems(self, goal, initial: Sequence[ObjectView] | None = None) -> list[str]:
        """What is wrong with the simulator's TRUE state (held objects don't count as placed);
        `initial`: the starting truth, for `unmoved` and selectors such as 'leftmost'."""
        return goals.check(self.truth(), goal, initial=initial)


def make_detector(cfg: Config, world: World) -> Detector:
    engine = cfg.perception.engine
    if engine == "sim-mask":
        return SimMaskDetector(
            world.render,
            world.camera,
            lambda: {b: world.entries[n] for n, b in world.bodies.items()},
            cfg.perception.min_pixels,
        )
    if engine in engines.FRAME_ENGINES:
        # Engines that see only the rendered RGB-D, as they would a real camera's frames.
        return engines.build(engine, cfg, world.render, world.camera)
    raise PerceptionError(
        f"unknown perception engine '{engine}'; known: sim-mask, "
        f"{', '.join(engines.FRAME_ENGINES)} (set [perception] engine)"
    )


def make_rig(
    cfg: Config,
    scene: int,
    seed: int,
    replace: dict[str, str] | None = None,
    say: Callable[[str], None] | None = None,
    gui: bool | None = None,
) -> Rig:
    world = build_scene(cfg, scene, seed, replace=replace, gui=gui)
    try:
        detector = make_detector(cfg, world)
    except Exception:
        world.close()
        raise
    skills = Skills(world.arm, detector, say=say, approach_m=cfg.arm.approach_height_m)
    return Rig(world, detector, skills)


def run_oracle(rig: Rig, task: Task) -> list[SkillResult]:
    """Call the task's scripted skill sequence; stop at the first failure."""
    results = []
    for i, (skill, *args) in enumerate(task.oracle, 1):
        rig.world.caption = f"Oracle step {i} of {len(task.oracle)}: {skill}({', '.join(args)})"
        result = getattr(rig.skills, skill)(*args)
        results.append(result)
        if not result.ok:
            break
    rig.world.settle()
    return results
