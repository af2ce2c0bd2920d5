"""Reading the LLM's replies: JSON found tolerantly (fences, prose around it), then checked
field by field into a Plan, a Program or a Verdict, with every size bounded. Also the JSON
schemas the replies are asked to follow (servers that support it hold the model to them).

The planner names objects by the labels it was shown ("red plate"); steps keep labels (skills
take phrases) and goal clauses get the scene's names ("red_plate"), the form knowledge/goals.py
checks. A reply that cannot be used raises Malformed, whose message is what the model is told.
"""

from __future__ import annotations

import json
import re
from typing import Any

from pfea_cli.agent.brain import clip
from pfea_cli.agent.prompts import MOVES
from pfea_cli.knowledge import goals
from pfea_cli.knowledge.geometry import SIDES
from pfea_cli.messages import ObjectView, Observation, Plan, Program, Step, Verdict
from pfea_cli.skills.api import SKILL_API
from pfea_cli.skills.sandbox import SandboxError, parse_program, strip_fences

MAX_REPLY_CHARS = 20_000
"""Longest reply read at all; a longer one is refused unread."""
MAX_STEPS = 30
"""Longest plan accepted; the paper's longest tasks need under ten moves."""
MAX_CLAUSES = 30
MAX_TEXT = 300
"""Longest step text, message or outcome kept from a reply, characters."""
MAX_ARG = 80
LLM_PREDS = ("in", "not_in", "on", "stack", "near", "left_of", "right_of", "in_front_of", "behind")
"""The goal predicates the planner is taught (knowledge/goals.py has a few more)."""
_TARGET_KEY = {"in": "container", "not_in": "container", "on": "base", "stack": "base"}
_FENCED_JSON = re.compile(r"```[ \t]*(?:json)?[ \t]*\n?(.*?)```", re.DOTALL | re.IGNORECASE)
_FENCED_CODE = re.compile(r"```[ \t]*(?:python|py)?[ \t]*\n(.*?)```", re.DOTALL | re.IGNORECASE)


class Malformed(ValueError):
    """A reply that cannot be used; the message is what to tell the model."""


def extract_json(text: str) -> dict[str, Any]:
    """The first JSON object in `text`, which may be fenced or wrapped in prose."""
    if not text.strip():
        raise Malformed("the reply was empty")
    if len(text) > MAX_REPLY_CHARS:
        raise Malformed(f"the reply was {len(text)} characters long; keep it under "
                        f"{MAX_REPLY_CHARS}")  # fmt: skip
    candidates = [m.group(1) for m in _FENCED_JSON.finditer(text)] + [text]
    decoder = json.JSONDecoder()
    error = "no JSON object found"
    for candidate in candidates:
        for start in [i for i, ch in enumerate(candidate) if ch == "{"][:20]:
            try:
                value, _ = decoder.raw_decode(candidate, start)
            except json.JSONDecodeError as exc:
                error = f"invalid JSON ({exc.msg} at line {exc.lineno} column {exc.colno})"
                continue
            except RecursionError:
                raise Malformed("the JSON is nested too deeply") from None
            except ValueError:  # an int of thousands of digits
                raise Malformed("a number in the JSON is too long") from None
            if isinstance(value, dict):
                return value
    raise Malformed(error)


class Labels:
    """What the planner may call the scene's objects: label, name, case and 'the' aside, or a
    word that ends exactly one label ('plate' when there is one plate)."""

    def __init__(self, obs: Observation | None) -> None:
        self.objects = obs.objects if obs is not None else ()
        self._by: dict[str, ObjectView] = {}
        for v in self.objects:
            for key in (v.label, v.name, v.name.replace("_", " ")):
                self._by.setdefault(_norm(key), v)

    def find(self, phrase: str) -> ObjectView | None:
        key = _norm(phrase)
        if key in self._by:
            return self._by[key]
        ends = [v for v in self.objects if _norm(v.label).endswith(" " + key)]
        return ends[0] if len(ends) == 1 else None


def _norm(text: str) -> str:
    words = str(text).lower().replace("_", " ").split()
    if words and words[0] in ("the", "a", "an"):
        words = words[1:]
    return " ".join(words)


def _string(data: dict[str, Any], key: str, where: str = "", limit: int = MAX_TEXT) -> str:
    value = data.get(key, "")
    if value is None:
        return ""
    if not isinstance(value, str):
        raise Malformed(f'{where}"{key}" must be a string, got {type(value).__name__}')
    return clip(value.strip(), limit) if value.strip() else ""


def step_text(skill: str, args: tuple[str, ...]) -> str:
    """The step in words when the planner gave only the call."""
    a = [*args, "", ""]
    if skill == "pick_place":
        return f"Put the {a[0]} in/on the {a[1]}."
    if skill == "stack_on":
        return f"Stack the {a[0]} on the {a[1]}."
    if skill == "put_near":
        where = {"left": "left of", "right": "right of", "front": "in front of"}.get(a[2], a[2])
        return f"Put the {a[0]} {where or 'next to'} the {a[1]}."
    return f"{skill}({', '.join(args)})"


def _parse_step(i: int, raw: Any, labels: Labels) -> Step:
    if isinstance(raw, str):
        raw = {"text": raw}
    if not isinstance(raw, dict):
        raise Malformed(f'step {i} must be an object with "skill" and "args"')
    skill = _string(raw, "skill", f"step {i}: ", MAX_ARG)
    if skill.startswith("vlamove."):
        skill = skill[len("vlamove.") :]
    if skill and skill not in SKILL_API:
        raise Malformed(f'step {i}: "{clip(skill, 40)}" is not a skill; use one of '
                        f"{', '.join(MOVES)}")  # fmt: skip
    args = raw.get("args") or []
    if not isinstance(args, list) or len(args) > 4 or not all(isinstance(a, str) for a in args):
        raise Malformed(f'step {i}: "args" must be a list of object labels (strings)')
    named, views = [], []
    for a in args:
        found = labels.find(a) if a.strip().lower() not in SIDES else None
        named.append(found.label if found is not None else clip(a.strip(), MAX_ARG))
        views.append(found)
    if skill == "stack_on" and len(views) == 2 and views[1] is not None and views[1].is_container:
        skill = "pick_place"  # 'stacked' on a plate or into a box is put in/on it
    text = _string(raw, "text", f"step {i}: ") or (step_text(skill, tuple(named)) if skill else "")
    if not text:
        raise Malformed(f'step {i} has no "skill"')
    return Step(text=text, skill=skill, args=tuple(named))


def _names(value: Any, labels: Labels, where: str) -> list[str]:
    items = [value] if isinstance(value, str) else value
    if not isinstance(items, list) or not all(isinstance(x, str) for x in items):
        raise Malformed(f'{where}: "objects" must be a list of labels')
    out = []
    for item in items:
        if not item.strip():
            continue
        found = labels.find(item)
        if found is not None:
            out.append(found.name)
        elif not labels.objects or ":" in item or item.strip() == "all":
            out.append(item.strip())  # a selector (category:fruit), checked below
        else:
            raise Malformed(
                f'{where} names "{clip(item, 40)}", which is not in the scene list; use its '
                "labels, or plan no steps and say what you do not see"
            )
    return out


def parse_clause(i: int, raw: Any, labels: Labels) -> dict[str, Any]:
    """One goal check of the planner's reply as a knowledge/goals.py clause over names."""
    where = f"goal {i}"
    if not isinstance(raw, dict):
        raise Malformed(f'{where} must be an object with "pred", "objects" and "target"')
    pred = raw.get("pred")
    if pred not in LLM_PREDS:
        raise Malformed(f'{where}: "pred" must be one of {", ".join(LLM_PREDS)}')
    clause: dict[str, Any] = {"pred": pred, "objects": _names(raw.get("objects"), labels, where)}
    if not clause["objects"]:
        raise Malformed(f'{where} has no "objects"')
    key = _TARGET_KEY.get(pred, "reference")
    target = next((raw[k] for k in ("target", key) if raw.get(k)), None)
    if target:
        names = _names(target, labels, where)
        clause[key] = names[0] if len(names) == 1 else names
        views = [labels.find(n) for n in names]
        containers = [v for v in views if v is not None and v.is_container]
        if pred == "on" and containers:  # 'on the plate': in/on a container is goals' "in"
            clause = {"pred": "in", "objects": clause["objects"], "container": clause.pop(key)}
        elif pred == "in" and views and not containers and all(v is not None for v in views):
            clause = {"pred": "on", "objects": clause["objects"], "base": clause.pop(key)}
    if isinstance(raw.get("count"), int):
        clause["count"] = raw["count"]
    try:
        goals.validate(clause)
    except goals.GoalError as exc:
        raise Malformed(f"{where}: {exc}") from None
    return clause


def parse_plan(data: dict[str, Any], scene: Observation | None = None) -> Plan:
    """The planner's reply as a Plan; `scene` resolves labels (without it they are kept)."""
    labels = Labels(scene)
    raw_steps = data.get("steps")
    if not isinstance(raw_steps, list):
        raise Malformed('"steps" must be a list of {"skill", "args"} objects')
    if len(raw_steps) > MAX_STEPS:
        raise Malformed(f'"steps" has {len(raw_steps)} items; at most {MAX_STEPS} are allowed')
    steps = tuple(_parse_step(i, raw, labels) for i, raw in enumerate(raw_steps, 1))
    raw_goal = data.get("goal") or []
    if not isinstance(raw_goal, list) or len(raw_goal) > MAX_CLAUSES:
        raise Malformed(f'"goal" must be a list of at most {MAX_CLAUSES} checks')
    goal = tuple(parse_clause(i, raw, labels) for i, raw in enumerate(raw_goal, 1))
    message = _string(data, "message")
    if not steps and not message and not goal:
        raise Malformed('there are no steps and no "message"; plan steps or say why not')
    return Plan(
        steps=steps,
        expected_outcome=_string(data, "expected_outcome"),
        goal=goal,
        message="" if steps else message,
        unchecked=_string(data, "unchecked"),
    )


def parse_program_reply(text: str, index: int) -> Program:
    try:
        data = extract_json(text)
    except Malformed:
        # A bare program (fenced, or the first fenced block in prose) is usable as it stands.
        fenced = _FENCED_CODE.search(text[:MAX_REPLY_CHARS])
        source = fenced.group(1) if fenced else text[:MAX_REPLY_CHARS]
        try:
            parse_program(source)
        except SandboxError:
            raise Malformed(
                'expected JSON {"code": ..., "reply": ...}; no JSON object found'
            ) from None
        return Program(step_index=index, source=strip_fences(source).strip())
    code = data.get("code")
    if isinstance(code, list) and all(isinstance(c, str) for c in code):
        code = "\n".join(code)
    if not isinstance(code, str) or not code.strip():
        raise Malformed('"code" must be a string of vlamove calls, one per line')
    try:
        parse_program(code)
    except SandboxError as exc:
        raise Malformed(f"the code was rejected: {clip(exc.reason)}") from None
    return Program(
        step_index=index, source=strip_fences(code).strip(), reply=_string(data, "reply")
    )


def parse_verdict(data: dict[str, Any]) -> Verdict:
    complete = data.get("complete")
    if isinstance(complete, str) and complete.strip().lower() in ("true", "false"):
        complete = complete.strip().lower() == "true"
    if not isinstance(complete, bool):
        raise Malformed('"complete" must be true or false')
    reason = _string(data, "reason") or "the evaluator gave no reason"
    return Verdict(success=complete, reason=reason)


def _label_enum(obs: Observation | None, extra: tuple[str, ...] = ()) -> dict[str, Any]:
    names = [v.label for v in obs.objects] if obs is not None and obs.objects else []
    return {"type": "string", "enum": [*names, *extra]} if names else {"type": "string"}


def planner_schema(obs: Observation | None) -> dict[str, Any]:
    """The planner's reply: object arguments limited to the labels in view."""
    label = _label_enum(obs)
    step = {
        "type": "object",
        "properties": {
            "skill": {"type": "string", "enum": list(MOVES)},
            "args": {"type": "array", "items": _label_enum(obs, (*SIDES, "")), "maxItems": 3},
        },
        "required": ["skill", "args"],
    }
    clause = {
        "type": "object",
        "properties": {
            "pred": {"type": "string", "enum": list(LLM_PREDS)},
            "objects": {"type": "array", "items": label, "maxItems": 12},
            "target": _label_enum(obs, ("",)),
        },
        "required": ["pred", "objects", "target"],
    }
    return {
        "type": "object",
        "properties": {
            "steps": {"type": "array", "items": step, "maxItems": 12},
            "goal": {"type": "array", "items": clause, "maxItems": 12},
            "message": {"type": "string", "maxLength": 200},
        },
        "required": ["steps", "goal", "message"],
    }


CONVERTER_SCHEMA: dict[str, Any] = {
    "type": "object",
    "properties": {
        "code": {"type": "string", "maxLength": 600},
        "reply": {"type": "string", "maxLength": 160},
    },
    "required": ["code", "reply"],
}
EVALUATOR_SCHEMA: dict[str, Any] = {
    "type": "object",
    "properties": {
        "complete": {"type": "boolean"},
        "reason": {"type": "string", "maxLength": 300},
    },
    "required": ["complete", "reason"],
}
