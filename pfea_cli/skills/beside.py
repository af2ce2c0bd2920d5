"""Putting things down on the table beside others: `put_near` (next to, or left of / right
of / in front of / behind one object, as the user sees the table) and `put_between` (between two).
A mixin of vlamove.Skills: it uses the skills' own grasping, motion and looking."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from pfea_cli.knowledge.geometry import (
    DEFAULT_VIEW,
    NEAR_GAP_M,
    SIDES,
    TABLE_Z,
    View,
    footprint,
    footprint_gap,
    view_from_cam_to_world,
)
from pfea_cli.messages import ObjectView, Observation, SkillResult
from pfea_cli.perception.grounding import GroundingError, ground
from pfea_cli.robots.arm import ArmError
from pfea_cli.skills.placement import (
    PHRASES,
    in_the_way,
    spot_beside,
    spot_between,
    where_it_rests,
)

RELEASE_GAP_M = 0.012
"""The held object's bottom is this far above the surface when the fingers open."""
VIEW_MARGIN_PX = 8
"""A put-down object must lie this far inside the image to be checked afterwards."""


class BesideSkills:
    """Needs from the class it is mixed into: arm, detector, held, _expect, _look, _pick,
    _set_down, _drop_and_home, _placeable, _fail, _record."""

    arm: Any
    detector: Any
    held: Any

    if TYPE_CHECKING:  # provided by vlamove.Skills

        def _expect(self, *phrases: str) -> None: ...
        def _look(self) -> Observation: ...
        def _pick(self, obj: str) -> SkillResult: ...
        def _set_down(
            self, x: float, y: float, release_z: float, clear_z: float, yaw: float
        ) -> str: ...
        def _drop_and_home(self) -> None: ...
        def _fail(self, skill: str, args: tuple[Any, ...], message: str) -> SkillResult: ...
        def _record(self, result: SkillResult) -> SkillResult: ...

    def put_near(self, obj: str, reference: str, side: str = "") -> SkillResult:
        """Put `obj` down on the table next to `reference`, on `side` as the user sees it."""
        args = (obj, reference, side)
        side = str(side).strip().lower()
        if side not in ("", *SIDES):
            return self._fail("put_near", args, f"side must be left, right, front, behind or "
                              f"'' (any), not '{side}'")  # fmt: skip
        self._expect(obj, reference)
        obs = self._look()
        try:
            view = ground(obj, obs)
            ref = ground(reference, obs, exclude=(view.name,))
        except GroundingError as exc:
            return self._fail("put_near", args, str(exc))
        user = self.user_view()
        spot = spot_beside(view, ref, obs.objects, side, user, self._placeable)
        if spot is None:
            where = f"there is no free spot {PHRASES[side]} the {ref.label}"
            crowd = in_the_way(view, ref, obs.objects, side, user, self._placeable)
            if crowd:
                listed = " and ".join(f"the {lab}" for lab in crowd[:2])
                verb = "are" if len(crowd[:2]) > 1 else "is"
                return self._fail("put_near", args, f"{where}: {listed} {verb} in the way")
            return self._fail("put_near", args, f"{where} that I can reach and see")
        why = self._put_down_at(obj, spot, ref.top_z, f"{PHRASES[side]} the {ref.label}")
        if why:
            return self._fail("put_near", args, why)
        after = self._look()  # where did it come to rest? (a sphere rolls)
        now = after.find(view.name)
        ok, message = where_it_rests(now, after.find(ref.name) or ref, side, user, after.objects)
        return self._record(SkillResult("put_near", args, ok, message))

    def put_between(self, obj: str, first: str, second: str) -> SkillResult:
        """Put `obj` down on the table between `first` and `second`, next to both."""
        args = (obj, first, second)
        self._expect(obj, first, second)
        obs = self._look()
        try:
            view = ground(obj, obs)
            a = ground(first, obs, exclude=(view.name,))
            b = ground(second, obs, exclude=(view.name, a.name))
        except GroundingError as exc:
            return self._fail("put_between", args, str(exc))
        spot = spot_between(view, a, b, obs.objects, self._placeable)
        if spot is None:
            return self._fail("put_between", args, f"there is no free spot between the "
                              f"{a.label} and the {b.label} that I can reach")  # fmt: skip
        why = self._put_down_at(obj, spot, max(a.top_z, b.top_z), f"between the {a.label} and "
                                f"the {b.label}")  # fmt: skip
        if why:
            return self._fail("put_between", args, why)
        after = self._look()
        now = after.find(view.name)
        near = [r for r in (a, b) if now is not None and footprint_gap(now, after.find(r.name) or r)
                <= NEAR_GAP_M]  # fmt: skip
        if now is None or len(near) < 2:
            return self._fail("put_between", args, f"the {view.label} did not come to rest "
                              f"between the {a.label} and the {b.label}")  # fmt: skip
        return self._record(SkillResult("put_between", args, True, f"put the {view.label} "
                                        f"between the {a.label} and the {b.label}"))  # fmt: skip

    def _put_down_at(self, obj: str, spot: Any, clear_z: float, where: str) -> str:
        """Pick `obj` and set it down on the table at `spot`; '' or why it could not."""
        picked = self._pick(obj)
        if not picked.ok or self.held is None:
            return picked.message
        held = self.held
        release_z = TABLE_Z + held.grasp_height_m + RELEASE_GAP_M
        try:
            yaw = math.remainder(self.arm.tool_pose().yaw + spot.turn, 2 * math.pi)
            return self._set_down(spot.x, spot.y, release_z, max(release_z, clear_z), yaw)
        except ArmError as exc:
            self._drop_and_home()
            return f"could not put the {held.view.label} {where}: {exc}"

    def user_view(self) -> View:
        """Left/right/front/behind as the user sees the table: from the detector's camera."""
        camera = getattr(self.detector, "camera", None)
        if camera is None:
            return DEFAULT_VIEW
        try:
            return view_from_cam_to_world(np.asarray(camera.cam_to_world).tolist())
        except ValueError:
            return DEFAULT_VIEW

    def _placeable(self, there: ObjectView) -> bool:
        """Inside the arm's workspace and wholly in the camera's view (to check it afterwards)."""
        limits = getattr(self.arm, "limits", None)
        if limits is not None:
            lo, hi = limits.settings.workspace_min, limits.settings.workspace_max
            x, y = there.position[0], there.position[1]
            if not (lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1]):
                return False
        camera = getattr(self.detector, "camera", None)
        if camera is None:
            return True
        z0, z1 = there.aabb_min[2], there.aabb_max[2]
        pts = np.array([(px, py, z) for px, py in footprint(there) for z in (z0, z1)])
        u, v, depth = camera.project(pts).T
        i, m = camera.intrinsics, VIEW_MARGIN_PX
        seen = (u >= m) & (u <= i.width - m) & (v >= m) & (v <= i.height - m) & (depth > 0)
        return bool(seen.all())
