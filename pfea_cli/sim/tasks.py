"""Tasks as data: scene, instruction, prompted flag, goal, and a scripted oracle.

The paper suite lives in tasks.toml; users load their own with the same format
(`pfea tasks --file my.toml`, `pfea bench --tasks my.toml`).
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from pfea_cli.knowledge.goals import PREDICATES
from pfea_cli.sim.scenes import SceneError, get_scene

TASKS_PATH = Path(__file__).with_name("tasks.toml")
REAL_TASKS_PATH = Path(__file__).with_name("tasks_real.toml")
SUITES = ("paper", "real")
_FIELDS = {"id", "scene", "instruction", "prompted", "type", "goal", "oracle", "paper", "replace"}
_CLAUSE_FIELDS = {"pred", "objects", "container", "base", "except", "match", "order", "containers"}


class TaskError(ValueError):
    pass


@dataclass(frozen=True)
class Task:
    id: str
    scene: int
    instruction: str
    prompted: bool
    goal: tuple[dict[str, Any], ...]
    type: str = ""
    oracle: tuple[tuple[str, ...], ...] = ()
    paper: dict[str, float] = field(default_factory=dict)
    replace: dict[str, str] = field(default_factory=dict)


def _task_lines(text: str) -> list[int]:
    """Per [[task]] table, in order: the line of its `id = ...` (else of its header)."""
    out: list[int] = []
    for i, line in enumerate(text.splitlines(), 1):
        stripped = line.strip()
        if stripped == "[[task]]":
            out.append(-i)  # header; replaced by the id line when one follows
        elif out and out[-1] < 0 and re.match(r"id\s*=", stripped):
            out[-1] = i
        elif stripped.startswith("[") and out and out[-1] < 0:
            out[-1] = -out[-1]
    return [abs(n) for n in out]


def parse_tasks(text: str, source: str = "<tasks>") -> list[Task]:
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise TaskError(f"{source}: {exc}") from None
    raw_tasks = data.get("task")
    if not isinstance(raw_tasks, list) or not raw_tasks:
        raise TaskError(f"{source}: no [[task]] tables found")
    tasks, seen = [], set()
    lines = _task_lines(text)
    for n, raw in enumerate(raw_tasks, 1):
        tid = str(raw.get("id", f"task{n}"))
        where = f"{source}:{lines[n - 1] if n <= len(lines) else '?'}: task '{tid}'"
        unknown = set(raw) - _FIELDS
        if unknown:
            raise TaskError(
                f"{where}: unknown field(s) {sorted(unknown)}; known: {sorted(_FIELDS)}"
            )
        for key in ("scene", "instruction", "goal"):
            if key not in raw:
                raise TaskError(f"{where}: missing '{key}'")
        if tid in seen:
            raise TaskError(f"{where}: duplicate id")
        seen.add(tid)
        try:
            get_scene(int(raw["scene"]))
        except (SceneError, ValueError) as exc:
            raise TaskError(f"{where}: {exc}") from None
        goal = raw["goal"]
        if not isinstance(goal, list) or not goal:
            raise TaskError(f"{where}: 'goal' must be a non-empty list of clauses")
        for clause in goal:
            if not isinstance(clause, dict) or clause.get("pred") not in PREDICATES:
                raise TaskError(
                    f"{where}: goal clause {clause!r} needs pred = one of {', '.join(PREDICATES)}"
                )
            bad = set(clause) - _CLAUSE_FIELDS
            if bad:
                raise TaskError(f"{where}: goal clause has unknown field(s) {sorted(bad)}")
        tasks.append(
            Task(
                id=tid,
                scene=int(raw["scene"]),
                instruction=str(raw["instruction"]),
                prompted=bool(raw.get("prompted", False)),
                goal=tuple(goal),
                type=str(raw.get("type", "")),
                oracle=tuple(tuple(map(str, call)) for call in raw.get("oracle", [])),
                paper=dict(raw.get("paper", {})),
                replace=dict(raw.get("replace", {})),
            )
        )
    return tasks


def load_tasks(path: str | Path) -> list[Task]:
    p = Path(path)
    if not p.is_file():
        raise TaskError(f"task file {p} not found")
    return parse_tasks(p.read_text(encoding="utf-8"), str(p))


@lru_cache(maxsize=1)
def paper_tasks() -> tuple[Task, ...]:
    return tuple(parse_tasks(TASKS_PATH.read_text(encoding="utf-8"), str(TASKS_PATH)))


@lru_cache(maxsize=1)
def real_tasks() -> tuple[Task, ...]:
    """The paper's four real-world tasks (Table "real_data") on the simulated desk, scene 11."""
    return tuple(parse_tasks(REAL_TASKS_PATH.read_text(encoding="utf-8"), str(REAL_TASKS_PATH)))


def suite_tasks(suite: str) -> tuple[Task, ...]:
    if suite == "paper":
        return paper_tasks()
    if suite == "real":
        return real_tasks()
    raise TaskError(f"unknown suite '{suite}'; known: {', '.join(SUITES)}")


def get_task(tid: str) -> Task:
    for t in (*paper_tasks(), *real_tasks()):
        if t.id == tid:
            return t
    raise TaskError(f"no task '{tid}'; see `pfea tasks`")


def find_task(instruction: str, scene: int) -> Task | None:
    """The paper task with this exact instruction in this scene (case and spaces ignored)."""
    key = " ".join(instruction.lower().split()).rstrip(".")
    for t in (*paper_tasks(), *real_tasks()):
        if t.scene == scene and " ".join(t.instruction.lower().split()) == key and not t.replace:
            return t
    return None
