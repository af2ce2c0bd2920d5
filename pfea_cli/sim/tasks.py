"""Tasks as data: scene, instruction, prompted flag, goal, and a scripted oracle.

The paper suite lives in tasks.toml; users load their own with the same format
(`pfea tasks --file my.toml`, `pfea bench --tasks my.toml,more.toml` or `--tasks DIR`). Issue 12's
corpus (tests/corpus/{tuned,heldout}) adds `expect` ("refuse" / "ask": the task must NOT be
carried out; goal = []), `expect_words` and `tags`.
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from pfea_cli.knowledge.goals import PREDICATES, GoalError, validate
from pfea_cli.sim.scenes import SceneError, get_scene

TASKS_PATH = Path(__file__).with_name("tasks.toml")
REAL_TASKS_PATH = Path(__file__).with_name("tasks_real.toml")
CORPUS_DIR = Path(__file__).resolve().parents[2] / "tests" / "corpus"
"""Issue 12's instruction corpus: one folder per part (tuned/, heldout/), one TOML per scene."""
CORPUS_PARTS = ("tuned", "heldout")
"""The corpus's parts in report order (other part folders follow, by name)."""
SUITES = ("paper", "real", "corpus")
EXPECTS = ("refuse", "ask")
_FIELDS = {"id", "scene", "instruction", "prompted", "type", "goal", "oracle", "paper", "replace",
           "expect", "expect_words", "tags"}  # fmt: skip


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
    expect: str = ""
    """'refuse' or 'ask': the instruction must not be carried out (nothing moves, no success
    reported, and the reply names `expect_words`); '' for a task with a goal."""
    expect_words: tuple[str, ...] = ()
    """Words the reply (or the question asked) must contain, case-insensitive."""
    tags: tuple[str, ...] = ()
    part: str = ""
    """The corpus part the task came from ('tuned', 'heldout'); '' for a suite or a file."""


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


def parse_tasks(text: str, source: str = "<tasks>", part: str = "") -> list[Task]:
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
        if tid in seen:
            raise TaskError(f"{where}: duplicate id")
        seen.add(tid)
        tasks.append(_task(raw, tid, where, part))
    return tasks


def _task(raw: dict[str, Any], tid: str, where: str, part: str) -> Task:
    unknown = set(raw) - _FIELDS
    if unknown:
        raise TaskError(f"{where}: unknown field(s) {sorted(unknown)}; known: {sorted(_FIELDS)}")
    for key in ("scene", "instruction", "goal"):
        if key not in raw:
            raise TaskError(f"{where}: missing '{key}'")
    try:
        get_scene(int(raw["scene"]))
    except (SceneError, ValueError) as exc:
        raise TaskError(f"{where}: {exc}") from None
    expect = raw.get("expect", "")
    if expect not in ("", *EXPECTS):
        raise TaskError(f"{where}: expect must be one of {', '.join(EXPECTS)}, not {expect!r}")
    goal = raw["goal"]
    if not isinstance(goal, list) or (not goal and not expect):
        raise TaskError(f"{where}: 'goal' must be a non-empty list of clauses "
                        "(an empty list only with expect = \"refuse\" or \"ask\")")  # fmt: skip
    if goal and expect:
        raise TaskError(f"{where}: a task with expect = {expect!r} must have goal = [] "
                        "(nothing may move)")  # fmt: skip
    for clause in goal:
        if not isinstance(clause, dict) or clause.get("pred") not in PREDICATES:
            raise TaskError(
                f"{where}: goal clause {clause!r} needs pred = one of {', '.join(PREDICATES)}"
            )
        try:
            validate(clause)
        except GoalError as exc:
            raise TaskError(f"{where}: goal clause {clause!r}: {exc}") from None
    words, tags = _strings(raw, "expect_words", where), _strings(raw, "tags", where)
    if words and not expect:
        raise TaskError(f'{where}: expect_words needs expect = "refuse" or "ask"')
    return Task(
        id=tid,
        scene=int(raw["scene"]),
        instruction=str(raw["instruction"]),
        prompted=bool(raw.get("prompted", False)),
        goal=tuple(goal),
        type=str(raw.get("type", "")),
        oracle=tuple(tuple(map(str, call)) for call in raw.get("oracle", [])),
        paper=dict(raw.get("paper", {})),
        replace=dict(raw.get("replace", {})),
        expect=expect,
        expect_words=words,
        tags=tags,
        part=part,
    )


def _strings(raw: dict[str, Any], key: str, where: str) -> tuple[str, ...]:
    value = raw.get(key, [])
    if not isinstance(value, list) or not all(isinstance(v, str) and v for v in value):
        raise TaskError(f"{where}: {key} must be a list of words, not {value!r}")
    return tuple(value)


def load_tasks(path: str | Path, part: str = "") -> list[Task]:
    """One task file; or a folder: its *.toml files, or else one part per subfolder (a corpus)."""
    p = Path(path)
    if p.is_dir():
        return load_task_dir(p)
    if not p.is_file():
        raise TaskError(f"task file {p} not found")
    return parse_tasks(p.read_text(encoding="utf-8"), str(p), part)


def load_task_dir(folder: Path) -> list[Task]:
    files = sorted(folder.glob("*.toml"))
    if files:
        return _unique([t for f in files for t in load_tasks(f, folder.name)], str(folder))
    parts = sorted(
        (d for d in folder.iterdir() if d.is_dir() and any(d.glob("*.toml"))),
        key=lambda d: (list(CORPUS_PARTS).index(d.name) if d.name in CORPUS_PARTS else 99, d.name),
    )
    if not parts:
        raise TaskError(f"{folder} holds no task files (*.toml), nor folders of them")
    return _unique([t for d in parts for t in load_task_dir(d)], str(folder))


def load_task_paths(paths: str) -> list[Task]:
    """`--tasks`: comma-separated task files and folders."""
    chosen = [s.strip() for s in paths.split(",") if s.strip()]
    return _unique([t for s in chosen for t in load_tasks(s)], paths)


def _unique(tasks: list[Task], where: str) -> list[Task]:
    seen: set[str] = set()
    for t in tasks:
        if t.id in seen:
            raise TaskError(f"{where}: task id '{t.id}' appears twice")
        seen.add(t.id)
    return tasks


@lru_cache(maxsize=1)
def corpus_tasks() -> tuple[Task, ...]:
    """Issue 12's corpus, both parts (Task.part says which); only where the repository is."""
    if not CORPUS_DIR.is_dir():
        raise TaskError(f"the corpus folder {CORPUS_DIR} is not here (it ships with the "
                        "repository, not the package); pass --tasks DIR")  # fmt: skip
    return tuple(load_task_dir(CORPUS_DIR))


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
    if suite == "corpus":
        return corpus_tasks()
    raise TaskError(f"unknown suite '{suite}'; known: {', '.join(SUITES)}")


def get_task(tid: str) -> Task:
    for t in (*paper_tasks(), *real_tasks()):
        if t.id == tid:
            return t
    for t in corpus_tasks() if CORPUS_DIR.is_dir() else ():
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
