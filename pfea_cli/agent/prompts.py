"""Render prompts/*.md: the paper's task description + examples + user input, strictly.

Templates name their variables as `{{name}}` (JSON examples use single braces, so the two never
clash). Rendering is one pass: a placeholder without a value, or a value the template never uses,
is a PromptError, and text inserted for one variable is never scanned for others. `<!-- ... -->`
comments (where a template documents its variables) are removed before rendering. The examples
for a role live in prompts/examples/<role>.md and are inserted only when `prompted` is true, so
prompted and unprompted prompts differ in exactly that block.
"""

from __future__ import annotations

import json
import logging
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pfea_cli.messages import ObjectView, Observation, Step
from pfea_cli.resources import data_path
from pfea_cli.skills.api import SKILL_API

log = logging.getLogger(__name__)

ROLES = ("planner", "converter", "evaluator")
_PLACEHOLDER = re.compile(r"\{\{\s*([A-Za-z_][A-Za-z0-9_]*)\s*\}\}")
_COMMENT = re.compile(r"<!--.*?-->[ \t]*\n?", re.DOTALL)
_BLANK_RUNS = re.compile(r"\n{3,}")

# Geometry tolerances for the "in/on" and "on top of" relations in the scene description.
_REST_TOLERANCE_M = 0.02
"""An object's bottom this close to a support's top counts as resting on it, metres."""
_CONTAINER_RIM_M = 0.03
"""An object's bottom may sit up to this far above a container's top and still be in/on it."""


_NOT_SHOWN = {"container", "pixels", "origin", "footprint"}
"""Attributes left out of the scene text: shown another way, or bookkeeping a model cannot use."""


class PromptError(ValueError):
    """A prompt template is missing, or its variables do not match what the code supplies."""


def render(template: str, variables: Mapping[str, str], *, name: str = "template") -> str:
    """Substitute every `{{var}}` in `template`; missing or unused variables are errors."""
    text = _COMMENT.sub("", template)
    used = {m.group(1) for m in _PLACEHOLDER.finditer(text)}
    missing = sorted(used - variables.keys())
    if missing:
        raise PromptError(f"{name} uses {{{{{missing[0]}}}}} but no value was given for it")
    unused = sorted(variables.keys() - used)
    if unused:
        raise PromptError(
            f"{name} has no {{{{{unused[0]}}}}} placeholder; add it to the template or stop "
            f"passing it"
        )
    rendered = _PLACEHOLDER.sub(lambda m: str(variables[m.group(1)]), text)
    return _BLANK_RUNS.sub("\n\n", rendered).strip() + "\n"


def skill_reference() -> str:
    """The skill API as the converter and planner see it: one line per function."""
    return "\n".join(f"- {doc}" for doc in SKILL_API.values())


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.3g}"
    return str(value)


def _inside_xy(point: tuple[float, ...], box: ObjectView) -> bool:
    return (
        box.aabb_min[0] <= point[0] <= box.aabb_max[0]
        and box.aabb_min[1] <= point[1] <= box.aabb_max[1]
    )


def _support(obj: ObjectView, objects: tuple[ObjectView, ...]) -> str:
    """Where `obj` rests, from the boxes alone: 'in/on red plate', 'on top of letter A block'."""
    if obj.is_container:
        return ""
    bottom = obj.aabb_min[2]
    for other in objects:
        if other is obj or not _inside_xy(obj.position, other):
            continue
        if other.is_container:
            if other.aabb_min[2] - 0.01 <= bottom <= other.aabb_max[2] + _CONTAINER_RIM_M:
                return f"in/on {other.label}"
        elif abs(bottom - other.aabb_max[2]) <= _REST_TOLERANCE_M:
            return f"on top of {other.label}"
    return ""


def describe_object(obj: ObjectView, objects: tuple[ObjectView, ...] = ()) -> str:
    x, y, z = obj.position
    facts = [obj.category, obj.color] if obj.color else [obj.category]
    if obj.is_container:
        facts.append("container")
    for key, value in sorted(obj.attributes.items()):
        if key in _NOT_SHOWN or not isinstance(value, (str, int, float, bool)):
            continue
        facts.append(f"{key}={_fmt(value)}")
    line = f"- {obj.label}: {', '.join(f for f in facts if f)}; at ({x:.2f}, {y:.2f}, {z:.2f})"
    where = _support(obj, objects)
    return f"{line}; {where}" if where else line


def describe_observation(obs: Observation) -> str:
    """The scene as text: one line per object with its facts, position and what it rests on."""
    if not obs.objects:
        return "No objects are visible."
    header = "Objects seen (positions in metres: x, y, z; robot base at the origin, z up):"
    lines = [describe_object(o, obs.objects) for o in obs.objects]
    return "\n".join([header, *lines])


def _call_text(step: Step) -> str:
    if not step.skill:
        return "none"
    owner = "" if step.skill == "say" else "vlamove."
    return f"{owner}{step.skill}({', '.join(json.dumps(a) for a in step.args)})"


class Prompts:
    """Loads the role templates once and renders them for one brain."""

    def __init__(self, prompted: bool = True, prompts_dir: str | Path | None = None) -> None:
        self.prompted = prompted
        self.dir = Path(prompts_dir).expanduser() if prompts_dir else data_path("prompts")
        self._templates = {role: self._read(self.dir / f"{role}.md") for role in ROLES}
        self._examples = {
            role: self._read(self.dir / "examples" / f"{role}.md") if prompted else ""
            for role in ROLES
        }

    @staticmethod
    def _read(path: Path) -> str:
        try:
            return path.read_text(encoding="utf-8")
        except OSError as exc:
            raise PromptError(
                f"prompt file {path} is unreadable ({exc.strerror}); restore it from pfea's "
                f"prompts/ ({data_path('prompts')}) or set [agent] prompts_dir"
            ) from None

    def examples(self, role: str) -> str:
        """The examples block inserted into `role`'s prompt ('' when unprompted)."""
        return _COMMENT.sub("", self._examples[role]).strip()

    def _render(self, role: str, **variables: str) -> str:
        variables["examples"] = self.examples(role)
        return render(self._templates[role], variables, name=f"prompts/{role}.md")

    def planner(self, instruction: str, obs: Observation, feedback: str = "") -> str:
        return self._render(
            "planner",
            skills=skill_reference(),
            scene=describe_observation(obs),
            feedback=feedback.strip() or "none (first attempt)",
            instruction=instruction.strip(),
        )

    def converter(self, step: Step, index: int, obs: Observation, feedback: str = "") -> str:
        return self._render(
            "converter",
            skills=skill_reference(),
            scene=describe_observation(obs),
            feedback=feedback.strip() or "none",
            number=str(index + 1),
            step=step.text.strip(),
            suggested=_call_text(step),
        )

    def evaluator(self, expected_outcome: str, obs: Observation) -> str:
        return self._render(
            "evaluator",
            scene=describe_observation(obs),
            expected_outcome=expected_outcome.strip(),
        )
