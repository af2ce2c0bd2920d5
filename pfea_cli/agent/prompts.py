"""Render prompts/*.md: the paper's task description + examples + user input, strictly.

Templates name their variables as `{{name}}` (JSON examples use single braces, so the two never
clash). Rendering is one pass: a placeholder without a value, or a value the template never uses,
is a PromptError, and text inserted for one variable is never scanned for others. `<!-- ... -->`
comments (where a template documents its variables) are removed before rendering.

A template is cut in two at its `<!-- split -->` line, for servers that cache prompt prefixes
and for small context windows: above it the static text (role, skills, rules, reply format),
sent as the system message and the same for every call of that role; below it what changes
(worked examples, scene, feedback, instruction), sent as the user message. The examples for a
role live in prompts/examples/<role>.md as `### ` blocks; only the few most like the
instruction are inserted, and only when `prompted` is true, so prompted and unprompted prompts
differ in exactly that block.
"""

from __future__ import annotations

import json
import logging
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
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


_NOT_SHOWN = {"container", "pixels", "origin", "footprint", "outline", "shape", "supports"}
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


MOVES = ("pick_place", "stack_on", "put_near")
"""The skills a planner's step may name (the converter may use all of SKILL_API)."""
PLANNER_SKILLS = """\
- pick_place(object, target): put the object in or on a container or plate.
- stack_on(object, base): set the object squarely on top of another object.
- put_near(object, reference, side): set the object on the table beside the reference; side is
  "left", "right", "front" (towards the user), "behind" or "" (any free side)."""
"""The move skills as the planner sees them: what each does, not how it is called."""
EXAMPLES_PER_PROMPT = {"planner": 2, "converter": 1, "evaluator": 1}
"""How many worked examples each role's prompt carries."""
SPLIT = "<!-- split -->"
_WORD = re.compile(r"[a-z]+")
_ASKED = ("Instruction", "Step", "Expected outcome")
"""The line of an example that its likeness to the query is measured on (with "Like:")."""
_STOP = {"the", "a", "an", "to", "please", "can", "you", "could", "would", "and", "i", "it"}


@dataclass(frozen=True)
class Prompt:
    """One rendered prompt: `static` is the same for every call of its role."""

    static: str
    dynamic: str

    @property
    def text(self) -> str:
        return f"{self.static}\n{self.dynamic}"


def skill_reference(names: Sequence[str] | None = None) -> str:
    """The skill API as the converter and planner see it: one line per function."""
    return "\n".join(f"- {SKILL_API[n]}" for n in (names or SKILL_API))


def _placeholders(template: str) -> set[str]:
    return {m.group(1) for m in _PLACEHOLDER.finditer(_COMMENT.sub("", template))}


def _words(text: str) -> set[str]:
    out = set()
    for word in _WORD.findall(text.lower()):
        if word in _STOP:
            continue
        out.add(word[:-1] if len(word) > 3 and word.endswith("s") else word)
    return out


@dataclass(frozen=True)
class Example:
    text: str
    """The block as shown in the prompt."""
    key: frozenset[str]
    """Its words and its "Like:" words, against which a query is matched."""


def parse_examples(text: str) -> list[Example]:
    """The `### ` blocks of an examples file; a block's "Like:" line is kept out of its text."""
    blocks = re.split(r"(?m)^(?=### )", _COMMENT.sub("", text))
    out = []
    for block in blocks:
        if not block.startswith("### "):
            continue
        lines = block.strip().splitlines()
        like = [ln for ln in lines if ln.startswith("Like:")]
        shown = "\n".join(ln for ln in lines if not ln.startswith("Like:"))
        asked = [ln for ln in lines if ln.split(":")[0] in _ASKED]
        out.append(Example(shown, frozenset(_words(" ".join(like + asked)))))
    return out


def choose_examples(examples: Sequence[Example], query: str, k: int) -> list[Example]:
    """The `k` examples sharing the most words with `query` (ties: file order), in file order."""
    words = _words(query)
    ranked = sorted(range(len(examples)), key=lambda i: (-len(words & examples[i].key), i))
    return [examples[i] for i in sorted(ranked[:k])]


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
    x, y = obj.position[:2]
    facts = [obj.category, obj.color] if obj.color else [obj.category]
    if obj.is_container:
        facts.append("container")
    for key, value in sorted(obj.attributes.items()):
        if key in _NOT_SHOWN or not isinstance(value, (str, int, float, bool)):
            continue
        facts.append(f"{key}={_fmt(value)}")
    line = f"- {obj.label}: {', '.join(f for f in facts if f)}; at ({x:.2f}, {y:.2f})"
    where = _support(obj, objects)
    return f"{line}; {where}" if where else line


def describe_observation(obs: Observation) -> str:
    """The scene as text: one line per object with its facts, position and what it rests on."""
    if not obs.objects:
        return "No objects are visible."
    header = "Objects seen (x, y in metres from the robot's base):"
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
        for role, template in self._templates.items():
            if template.count(SPLIT) != 1:
                raise PromptError(f"{self.dir / role}.md needs one {SPLIT} line between the "
                                  "static text and the text that changes")  # fmt: skip
        self._examples = {
            role: parse_examples(self._read(self.dir / "examples" / f"{role}.md"))
            if prompted else []
            for role in ROLES
        }  # fmt: skip

    @staticmethod
    def _read(path: Path) -> str:
        try:
            return path.read_text(encoding="utf-8")
        except OSError as exc:
            raise PromptError(
                f"prompt file {path} is unreadable ({exc.strerror}); restore it from pfea's "
                f"prompts/ ({data_path('prompts')}) or set [agent] prompts_dir"
            ) from None

    def examples(self, role: str, query: str = "") -> str:
        """The examples block for `role`'s prompt about `query` ('' when unprompted)."""
        chosen = choose_examples(self._examples[role], query, EXAMPLES_PER_PROMPT[role])
        if not chosen:
            return ""
        return "## Examples\n\n" + "\n\n".join(e.text for e in chosen)

    def _render(self, role: str, query: str, static: dict[str, str], **dynamic: str) -> Prompt:
        dynamic["examples"] = self.examples(role, query)
        name = f"prompts/{role}.md"
        top, bottom = self._templates[role].split(SPLIT)
        top_vars, bottom_vars = _placeholders(top), _placeholders(bottom)
        variables = {**static, **dynamic}
        unused = sorted(variables.keys() - top_vars - bottom_vars)
        if unused:
            raise PromptError(f"{name} has no {{{{{unused[0]}}}}} placeholder; add it to the "
                              "template or stop passing it")  # fmt: skip
        moving = sorted(top_vars & dynamic.keys())
        if moving:
            raise PromptError(f"{name}: {{{{{moving[0]}}}}} changes with every call; move it "
                              f"below the {SPLIT} line")  # fmt: skip
        pick = lambda names: {k: v for k, v in variables.items() if k in names}  # noqa: E731
        return Prompt(render(top, pick(top_vars), name=name),
                      render(bottom, pick(bottom_vars), name=name))  # fmt: skip

    def planner(self, instruction: str, obs: Observation, feedback: str = "") -> Prompt:
        return self._render(
            "planner",
            instruction,
            {"skills": PLANNER_SKILLS},
            scene=describe_observation(obs),
            feedback=feedback.strip() or "none (first attempt)",
            instruction=instruction.strip(),
        )

    def converter(self, step: Step, index: int, obs: Observation, feedback: str = "") -> Prompt:
        return self._render(
            "converter",
            step.text,
            {"skills": skill_reference()},
            scene=describe_observation(obs),
            feedback=feedback.strip() or "none",
            number=str(index + 1),
            step=step.text.strip(),
            suggested=_call_text(step),
        )

    def evaluator(self, expected_outcome: str, obs: Observation, checked: str = "") -> Prompt:
        return self._render(
            "evaluator",
            expected_outcome,
            {},
            scene=describe_observation(obs),
            checked=checked.strip() or "nothing",
            expected_outcome=expected_outcome.strip(),
        )
