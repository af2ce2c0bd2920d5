"""The vlamove skill library: what generated programs may call (see skills/api.SKILL_API).

Skills get an Arm and a Detector, never the simulator. Each one looks (detector), grounds its
object phrases, moves through the arm (whose safety limits apply to every target), and returns a
SkillResult: expected failures (not visible, ambiguous, slipped, unreachable) are results, not
exceptions. After a grasp the arm lifts, moves, places and returns home, as in the paper.
Every skill that puts something down looks again afterwards and reports where it came to rest:
"placed" only when it is in/on the target, else where it ended up, as a failure.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pfea_cli.knowledge.geometry import (
    footprint,
    inside,
)
from pfea_cli.messages import ObjectView, Observation, SkillResult
from pfea_cli.perception.detect import Detector
from pfea_cli.perception.grounding import GroundingError, ground
from pfea_cli.robots.arm import Arm, ArmError, Pose
from pfea_cli.skills import grasps
from pfea_cli.skills.beside import RELEASE_GAP_M, BesideSkills
from pfea_cli.skills.grasps import grasp_yaw
from pfea_cli.skills.packing import lengthwise, roomiest
from pfea_cli.skills.placement import (
    came_to_rest,
)

log = logging.getLogger(__name__)

WALL_MARGIN_M = 0.015
STUCK = "something is stuck in the gripper; please take it off"


@dataclass
class _Held:
    view: ObjectView
    grasp_height_m: float
    """TCP height above the object's bottom at the grasp."""


class Skills(BesideSkills):
    def __init__(
        self,
        arm: Arm,
        detector: Detector,
        say: Callable[[str], None] | None = None,
        approach_m: float = 0.12,
    ) -> None:
        self.arm = arm
        self.detector = detector
        self._say = say or (lambda text: None)
        self.approach_m = approach_m
        self.held: _Held | None = None
        self.last_obs: Observation | None = None
        self.pick_obs: Observation | None = None
        """What the camera saw before the current grasp (arm at home)."""
        self.calls: list[SkillResult] = []

    # ------------------------------------------------------------------ API

    def pick_place(self, obj: str, target: str) -> SkillResult:
        self._expect(obj, target)
        picked = self._pick(obj)
        if not picked.ok:
            return self._record(SkillResult("pick_place", (obj, target), False, picked.message))
        placed = self.place(target)
        return self._record(SkillResult("pick_place", (obj, target), placed.ok, placed.message))

    def stack_on(self, obj: str, base: str) -> SkillResult:
        self._expect(obj, base)
        picked = self._pick(obj)
        if not picked.ok:
            return self._record(SkillResult("stack_on", (obj, base), False, picked.message))
        placed = self._place(base, stack=True, skill="stack_on")
        return self._record(SkillResult("stack_on", (obj, base), placed.ok, placed.message))

    def pick(self, obj: str) -> SkillResult:
        self._expect(obj)
        return self._pick(obj)

    def _pick(self, obj: str) -> SkillResult:
        args = (obj,)
        if self.held is not None:
            return self._fail("pick", args, f"I am already holding the {self.held.view.label}")
        if self.arm.holding():  # not holding anything we know of, yet something hangs on it
            return self._fail("pick", args, STUCK)
        obs = self.pick_obs = self._look()
        try:
            view = ground(obj, obs)
        except GroundingError as exc:
            return self._fail("pick", args, str(exc))
        if view.is_container:
            return self._fail(
                "pick", args, f"the {view.label} is a container; I only move the things in it"
            )
        for k in range(grasps.GRASP_TRIES):
            tries = grasps.candidates(view, obs)
            if k >= len(tries):
                break
            try:
                held = self._grasp(view, *tries[k])
            except ArmError as exc:
                self._safe_home()
                return self._fail("pick", args, f"could not reach the {view.label}: {exc}")
            if held is not None:
                self.held = held
                return self._record(SkillResult("pick", args, True, f"picked up the {view.label}"))
            self.arm.open_gripper()
            self._safe_home()  # out of the camera's way, then look again: the try may have
            obs = self.pick_obs = self._look()  # nudged it
            try:
                view = ground(obj, obs)
            except GroundingError as exc:
                return self._fail("pick", args, str(exc))
        return self._fail("pick", args, f"the grasp on the {view.label} slipped")

    def _grasp(self, view: ObjectView, x: float, y: float, yaw: float) -> _Held | None:
        """Down to the object, close, back up: what is held, or None when nothing is."""
        bottom, top = view.aabb_min[2], view.aabb_max[2]
        height = max(top - bottom, 0.01)
        grasp_z = max(bottom + height / 2, top - 0.03, 0.012)
        self.arm.open_gripper()
        self.arm.move_to(Pose(x, y, top + self.approach_m, yaw))
        self.arm.move_to(Pose(x, y, grasp_z, yaw), speed=0.25)
        grasped = self.arm.close_gripper()
        self.arm.move_to(Pose(x, y, top + self.approach_m, yaw), speed=0.25)
        if not grasped or not self.arm.holding():
            return None
        return _Held(view, grasp_z - bottom)

    def place(self, target: str) -> SkillResult:
        return self._place(target, stack=False, skill="place")

    def home(self) -> SkillResult:
        try:
            self.arm.home()
        except ArmError as exc:
            return self._fail("home", (), f"could not go home: {exc}")
        return self._record(SkillResult("home", (), True, "went home"))

    def open_gripper(self) -> SkillResult:
        self.arm.open_gripper()
        self.held = None
        return self._record(SkillResult("open_gripper", (), True, "opened the gripper"))

    def close_gripper(self) -> SkillResult:
        holding = self.arm.close_gripper()
        return self._record(
            SkillResult(
                "close_gripper",
                (),
                True,
                "closed the gripper" + (" on something" if holding else ""),
            )
        )

    def say(self, text: str) -> SkillResult:
        self._say(text)
        return self._record(SkillResult("say", (text,), True, text))

    # ------------------------------------------------------------------ internals

    def _place(self, target: str, stack: bool, skill: str) -> SkillResult:
        args = (target,)
        if self.held is None:
            return self._fail(skill, args, "I am not holding anything to put down")
        held = self.held
        # The view from just before the grasp (arm at home) still shows everything but the held
        # object where it is, and the raised arm cannot hide the target in it.
        obs = self.pick_obs or self._look()
        try:
            view = ground(target, obs, exclude=(held.view.name,))
        except GroundingError as exc:
            self._put_back(held)
            return self._fail(skill, args, str(exc))
        if stack or not view.is_container:
            x, y = view.position[0], view.position[1]
            surface = view.aabb_max[2]
            yaw = (
                grasp_yaw(view)
                if abs(_wrap(grasp_yaw(view) - self.arm.tool_pose().yaw)) < math.pi / 4
                else self.arm.tool_pose().yaw
            )
            relation = "on"
        else:
            yaw = self.arm.tool_pose().yaw
            along = lengthwise(view, held.view, yaw, obs, WALL_MARGIN_M)
            x, y, yaw = along if along is not None else (*free_spot(view, obs, held.view), yaw)
            surface = view.aabb_min[2] + 0.008
            relation = "on" if view.category == "plate" else "in"
        release_z = surface + held.grasp_height_m + RELEASE_GAP_M
        try:
            why = self._set_down(x, y, release_z, max(release_z, view.aabb_max[2]), yaw)
        except ArmError as exc:
            self._drop_and_home()
            return self._fail(
                skill,
                args,
                f"could not put the {held.view.label} {relation} the {view.label}: {exc}",
            )
        if why:
            return self._fail(skill, args, why)
        after = self._look()  # where did it come to rest? (it can roll, slide or topple)
        now, base = after.find(held.view.name), after.find(view.name) or view
        ok, why = came_to_rest(now, held.view.label, base, relation, after.objects)
        if not ok:
            return self._fail(skill, args, why)
        verb = "stacked" if stack else "placed"
        return self._record(
            SkillResult(
                skill, args, True, f"{verb} the {held.view.label} {relation} the {view.label}"
            )
        )

    def _set_down(self, x: float, y: float, release_z: float, clear_z: float, yaw: float) -> str:
        """Carry the held object above (x, y), lower it to `release_z`, let go and go home;
        '' when it is down, else what went wrong. `clear_z`: the highest thing below the path."""
        held = self.held
        assert held is not None
        above = Pose(x, y, clear_z + self.approach_m, yaw)
        self.arm.move_to(above)
        if not self.arm.holding():
            self.held = None
            self._safe_home()
            return f"I dropped the {held.view.label} on the way"
        released = False
        for _ in range(2):  # a long object can wedge in the open fingers: put it down again
            self.arm.move_to(Pose(x, y, release_z, yaw), speed=0.2)
            self.arm.open_gripper()
            self.arm.move_to(above, speed=0.3)
            if not self.arm.holding():
                released = True
                break
        self.held = None
        if not released:
            self._safe_home()
            return STUCK
        self.arm.home()
        return ""

    def _drop_and_home(self) -> None:
        self.arm.open_gripper()
        self.held = None
        self._safe_home()

    def _put_back(self, held: _Held) -> None:
        """Target not found: set the object down where it was instead of keeping it in the air."""
        v = held.view
        try:
            self.arm.move_to(
                Pose(
                    v.position[0],
                    v.position[1],
                    v.aabb_min[2] + held.grasp_height_m + RELEASE_GAP_M,
                    self.arm.tool_pose().yaw,
                ),
                speed=0.2,
            )
        except ArmError:
            pass
        self.arm.open_gripper()
        self.held = None
        self._safe_home()

    def _expect(self, *phrases: str) -> None:
        """Tell an open-vocabulary detector which phrases the next looks must find."""
        expect = getattr(self.detector, "expect", None)
        if expect is not None:
            expect(list(phrases))

    def _look(self) -> Observation:
        self.last_obs = self.detector.observe()
        return self.last_obs

    def _safe_home(self) -> None:
        try:
            self.arm.home()
        except ArmError as exc:
            log.warning("could not return home: %s", exc)

    def _record(self, result: SkillResult) -> SkillResult:
        self.calls.append(result)
        return result

    def _fail(self, skill: str, args: tuple, message: str) -> SkillResult:
        return self._record(SkillResult(skill, args, False, message))


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


def free_spot(container: ObjectView, obs: Observation, held: ObjectView) -> tuple[float, float]:
    """The point inside the container's footprint farthest from what is already in it."""
    poly = footprint(container)
    r = max(held.aabb_max[0] - held.aabb_min[0], held.aabb_max[1] - held.aabb_min[1]) / 2
    margin = WALL_MARGIN_M + min(r, 0.05)
    xs = [pt[0] for pt in poly]
    ys = [pt[1] for pt in poly]
    grid = [(float(gx), float(gy)) for gx in np.linspace(min(xs), max(xs), 13)
            for gy in np.linspace(min(ys), max(ys), 13)]  # fmt: skip
    return roomiest([pt for pt in grid if inside(pt, poly, margin=margin)], container, held, obs)
