"""The one place that decides which rig a command drives: `[arm] kind` picks the simulated scene
or the real JAKA arm with its camera, and every command (`pfea run`, `listen`, `replay`, and the
bench's episodes through sim_rig) gets its session from here."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from pfea_cli.config import Config
from pfea_cli.rigs.session import AgentSession, SessionError
from pfea_cli.sim.tasks import Task

ARMS = ("sim", "jaka")


class OpenError(ValueError):
    """The rig or session cannot be opened: one line naming the fix."""


def open_session(
    cfg: Config,
    scene: int,
    seed: int = 0,
    *,
    task: Task | None = None,
    brain: str | None = None,
    frames: str | None = None,
    gui: bool | None = None,
    dry_run: bool = False,
    report: Callable[[str], None] | None = None,
) -> AgentSession:
    """An agent session on the rig `[arm] kind` names. A real arm reads the camera from
    `frames` (a directory of published frames) or a RealSense, and rehearses every program in a
    simulated twin first when `dry_run` or `[arm] require_dry_run` says so."""
    from pfea_cli.sim.scenes import SceneError
    from pfea_cli.sim.viewer import WindowError

    if cfg.arm.kind not in ARMS:
        raise OpenError(f"unknown arm '{cfg.arm.kind}'; use one of: {', '.join(ARMS)} ([arm] kind)")
    rig: Any = None
    if cfg.arm.kind == "jaka":
        from pfea_cli.rigs.real_rig import RigError, make_real_rig

        try:
            rig = make_real_rig(cfg, frames or None)
        except RigError as exc:
            raise OpenError(str(exc)) from None
    try:
        return AgentSession(
            cfg,
            scene,
            seed,
            task=task,
            brain=brain,
            gui=gui,
            report=report,
            rig=rig,
            dry_run=rig is not None and (dry_run or cfg.arm.require_dry_run),
        )
    except (SessionError, SceneError, WindowError) as exc:
        if rig is not None:
            rig.close()
        raise OpenError(str(exc)) from None


def rehearses(cfg: Config, dry_run: bool = False) -> bool:
    """Whether a session opened with these settings rehearses in the simulator first."""
    return cfg.arm.kind == "jaka" and (dry_run or cfg.arm.require_dry_run)
