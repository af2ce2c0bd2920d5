"""`pfea snapshot`: the camera image with what a perception engine found drawn on it, and what
an instruction's object phrases ground to — the picture to look at when perception or
grounding goes wrong.

The engine is used only through Detector.observe() (and expect() for the open-vocabulary
ones, told the instruction's phrases first); grounding is the rules brain's: each phrase
resolved against the observation (agent/resolve.py) and the plan's steps, whose arguments are
the labels of the objects they move and where they go.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from pfea_cli.agent.resolve import Refusal, Scene, resolve, resolve_dest
from pfea_cli.agent.rules import RulesBrain
from pfea_cli.config import Config
from pfea_cli.knowledge.geometry import DEFAULT_VIEW
from pfea_cli.language.frames import Place, Ref, Unclear
from pfea_cli.language.parser import parse
from pfea_cli.messages import ObjectView, Observation
from pfea_cli.perception.overlay import Box, draw_detections, legend
from pfea_cli.rigs.sim_rig import make_rig


@dataclass(frozen=True)
class Snapshot:
    image: np.ndarray
    """RGB: the camera image with the detections, and the grounding listed under it."""
    boxes: list[Box]
    """Each detection as drawn (pixel box, role)."""
    observation: Observation
    lines: list[str]
    """What is written under the image: the engine's count, then the grounding."""


def take_snapshot(
    cfg: Config, scene: int, seed: int = 0, instruction: str | None = None
) -> Snapshot:
    """Build the scene, look once with `[perception] engine`, draw; the rig is closed after."""
    with make_rig(cfg, scene, seed) as rig:
        return snapshot_of(rig, cfg, f"scene {scene}, seed {seed}", instruction)


def snapshot_of(rig: Any, cfg: Config, where: str, instruction: str | None = None) -> Snapshot:
    """One look with the rig's detector, drawn (a simulated rig or a real one: the daemon's
    `pfea status --snapshot` on the rig it is driving)."""
    phrases = _phrases(instruction) if instruction else []
    expect = getattr(rig.detector, "expect", None)
    if phrases and callable(expect):
        expect([p.words for p in phrases if p.words])
    obs = rig.detector.observe()
    world = getattr(rig, "world", None)
    if obs.rgb is not None:
        rgb = obs.rgb
    elif world is not None:
        rgb = world.render().rgb
    else:
        raise ValueError("the camera gave no colour image")
    camera = world.camera if world is not None else rig.camera
    roles, grounding = ground(instruction, obs) if instruction else ({}, [])
    image, boxes = draw_detections(rgb, obs.objects, camera, roles)
    engine = cfg.perception.engine
    lines = [f"{where}: {engine} sees {len(obs.objects)} object(s)"]
    if instruction:
        lines.append(f'"{instruction}" (thick yellow: what moves, thick magenta: where it goes)')
    lines += grounding
    return Snapshot(legend(image, lines), boxes, obs, lines)


def _phrases(instruction: str) -> list[Ref]:
    try:
        cmd = parse(instruction)
    except Unclear:
        return []
    refs = []
    for action in cmd.actions:
        refs.append(action.objects)
        if isinstance(action, Place):
            refs += list(action.dest)
    return refs


def ground(instruction: str, obs: Observation) -> tuple[dict[str, str], list[str]]:
    """(object name -> 'source' | 'target', lines saying what each phrase and step means)."""
    lines: list[str] = []
    try:
        cmd = parse(instruction)
    except Unclear as exc:
        return {}, [f"not understood: {exc}"]
    scene = Scene(obs, right=DEFAULT_VIEW.right, front=DEFAULT_VIEW.front)
    for action in cmd.actions:
        lines.append(_meaning(action.objects, lambda r: resolve(r, scene)))
        if isinstance(action, Place):
            for dest in action.dest:
                lines.append(_meaning(dest, lambda r: resolve_dest(r, action.relation, scene)))
    plan = RulesBrain(DEFAULT_VIEW).plan(instruction, obs)
    names = {v.label: v.name for v in obs.objects}
    roles: dict[str, str] = {}
    for i, step in enumerate(plan.steps, 1):
        lines.append(f"{i}) {step.text} [{step.skill}({', '.join(map(str, step.args))})]")
        for k, arg in enumerate(step.args[:2]):
            if arg in names:
                roles.setdefault(names[arg], "source" if k == 0 else "target")
    if plan.message:
        lines.append(f"pfea would say: {plan.message}")
    return roles, [line for line in lines if line]


def _meaning(ref: Ref, find: Callable[[Ref], list[ObjectView]]) -> str:
    if not ref.words:
        return ""
    try:
        views = find(ref)
    except Refusal as exc:
        if exc.choices:  # 'the bowl that matches its colour': one per object, see the steps
            return f"'{ref.words}' -> one of: {', '.join(exc.choices)}"
        return f"'{ref.words}' -> nothing: {exc}"
    return f"'{ref.words}' -> " + (", ".join(v.label for v in views) or "nothing")
