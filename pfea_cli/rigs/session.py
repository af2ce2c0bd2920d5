"""AgentSession: one scene + brain + loop; what `pfea run` and the daemon drive."""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from typing import Any

from pfea_cli.agent.brain import Brain
from pfea_cli.agent.loop import AgentLoop, Prepared, RunResult
from pfea_cli.agent.rules import RulesBrain
from pfea_cli.config import Config
from pfea_cli.messages import Observation
from pfea_cli.rigs.sim_rig import Rig, make_rig
from pfea_cli.sim.recorder import Recorder, RecordError
from pfea_cli.sim.tasks import Task, find_task

log = logging.getLogger(__name__)

SEEN_MAX_AGE_S = 10.0
"""A look taken for ASR biasing serves the next command if it is at most this old."""

BRAINS = ("auto", "rules", "openai")


class SessionError(ValueError):
    """A session cannot be built (unknown brain, missing API key ...): one line naming the fix."""


def make_brain(cfg: Config, name: str | None = None) -> Brain:
    """The brain `name` (default `[agent] brain`); 'auto' without a configured LLM (see
    agent.llm.llm_configured) is the rules brain."""
    name = name or cfg.agent.brain
    if name == "rules":
        return RulesBrain()
    if name == "auto":
        from pfea_cli.agent.llm import llm_configured

        if not llm_configured(cfg.llm):
            return RulesBrain()
        from pfea_cli.agent.auto_brain import AutoBrain

        return AutoBrain(RulesBrain(), make_brain(cfg, "openai"), model=cfg.llm.model)
    if name == "openai":
        from pfea_cli.agent.llm import LlmError
        from pfea_cli.agent.openai_brain import OpenAIBrain

        try:
            return OpenAIBrain.from_config(cfg)
        except LlmError as exc:
            raise SessionError(str(exc)) from None
    raise SessionError(
        f"unknown brain '{name}'; choose one of: {', '.join(BRAINS)} ([agent] brain)"
    )


class AgentSession:
    def __init__(
        self,
        cfg: Config,
        scene: int,
        seed: int = 0,
        task: Task | None = None,
        brain: str | None = None,
        gui: bool | None = None,
        report: Callable[[str], None] | None = None,
        rig: Any = None,
        dry_run: bool = False,
    ) -> None:
        """`rig`: a prebuilt rig (agent/real_rig.RealRig for a real arm) instead of a simulated
        scene; `dry_run`: rehearse every attempt in a simulated twin first (agent/dry_run)."""
        self.cfg = cfg
        self.scene = scene
        self.seed = seed
        self.task = task
        self.brain = make_brain(cfg, brain)
        fallback = None
        if self.brain.name not in (cfg.agent.fallback, "auto") and cfg.agent.fallback:
            fallback = make_brain(cfg, cfg.agent.fallback)
        self.rig: Rig = rig or make_rig(
            cfg, scene, seed, replace=task.replace if task else None, gui=gui
        )
        self._report = report or (lambda line: None)
        self.world = self.rig.world if isinstance(self.rig, Rig) else None
        """The simulated world (None on a real arm): its caption shows what pfea is doing."""
        self.initial = self.rig.truth() if isinstance(self.rig, Rig) else None
        """The simulated scene's true starting state (for `unmoved` and 'the leftmost ...')."""
        self.loop = AgentLoop(
            self.brain,
            self.rig.skills,
            self.rig.detector,
            cfg.agent.max_attempts,
            report=self._reported,
            fallback=fallback,
            near_miss_max_ratio=cfg.agent.near_miss_max_ratio,
            still_thinking_s=cfg.agent.still_thinking_s,
        )
        self.loop.progress = self._caption
        self._seen: tuple[float, Observation] | None = None
        self.gate = None
        if dry_run:
            from pfea_cli.rigs.dry_run import DryRun

            self.gate = DryRun(cfg, self.brain, self.rig, lambda line: self._report(line), fallback)

    def _reported(self, line: str) -> None:
        self._caption(line)
        self._report(line)

    def _caption(self, line: str) -> None:
        if self.world is not None:
            self.world.caption = line

    def record(self, path: str) -> Recorder:
        """Start a video of what happens next in the simulated world (sim/recorder.py); the
        recorder's save() writes the file."""
        if self.world is None:
            raise SessionError("--record films the simulated world; the real arm has no video")
        try:
            return Recorder(self.world, path, self.cfg.record)
        except RecordError as exc:
            raise SessionError(str(exc)) from None

    def snapshot(self, path: str) -> str:
        """The camera image with what perception sees now, drawn and written to `path`."""
        import cv2

        from pfea_cli.rigs.snapshot import snapshot_of

        where = f"scene {self.scene}, seed {self.seed}" if self.world is not None else "the arm"
        snap = snapshot_of(self.rig, self.cfg, where)
        if not cv2.imwrite(path, cv2.cvtColor(snap.image, cv2.COLOR_RGB2BGR)):
            raise SessionError(f"could not write {path}; name a .png file in a folder that exists")
        return snap.lines[0]

    def run(
        self,
        instruction: str,
        ask: Callable[[str], str | None] | None = None,
        prepared: Prepared | None = None,
    ) -> RunResult:
        """`ask` puts a question to the user (ambiguity) and returns the answer, or None;
        `prepared`: what prepare() made of the same instruction."""
        self.loop.ask = ask
        seen, self._seen = self._seen, None
        fresh = seen is not None and time.monotonic() - seen[0] <= SEEN_MAX_AGE_S
        try:
            if self.gate is not None:
                return self.gate.run(instruction)
            return self.loop.run(
                instruction, seen=seen[1] if fresh and seen else None, prepared=prepared
            )
        finally:
            self.loop.ask = None

    def prepare(self, text: str) -> Prepared | None:
        """Plan `text` ahead on the look hints() took (the daemon, while the endpoint's silence
        runs); None without a fresh look or with a dry-run gate (it rehearses first)."""
        seen = self._seen
        if seen is None or self.gate is not None or time.monotonic() - seen[0] > SEEN_MAX_AGE_S:
            return None
        return self.loop.prepare(text, seen[1])

    def hints(self) -> list[str]:
        """Labels of what the camera sees now: vocabulary to bias speech recognition with. The
        observation is kept for the command that follows, so perception runs once per command."""
        obs = self.loop.detector.observe()
        self._seen = (time.monotonic(), obs)
        return [o.label for o in obs.objects]

    def true_goal_problems(self, instruction: str) -> list[str] | None:
        """Problems with the simulator's true state for the matching paper task (None: no task)."""
        task = self.task or find_task(instruction, self.scene)
        if task is None:
            return None
        if isinstance(self.rig, Rig):
            return self.rig.goal_problems(task.goal, self.initial)
        return self.rig.goal_problems(task.goal)

    # --- the daemon's CommandHandler protocol ---

    def handle(
        self,
        text: str,
        report: Callable[[str], None],
        ask: Callable[[str], str | None] | None = None,
        prepared: Prepared | None = None,
    ) -> bool:
        previous = self._report
        self._report = report
        try:
            self.rig.arm.clear_stop()
            return self.run(text, ask=ask, prepared=prepared).success
        finally:
            self._report = previous

    def stop(self) -> None:
        self.loop.stop()
        if self.gate is not None:
            self.gate.stop()
        self.rig.arm.stop()

    def close(self) -> None:
        self.rig.close()

    def __enter__(self) -> AgentSession:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
