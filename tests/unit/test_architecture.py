"""The guard that keeps the house standing: every import of ours points down the layer list,
no import circle spans two folders, modules and functions stay small."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "pfea_cli"

LAYERS: tuple[tuple[str, ...], ...] = (
    ("messages",),
    ("knowledge",),
    ("config", "config_check", "config_sim", "config_voice", "config_toml", "resources"),
    ("language",),
    ("audio",),
    ("speech",),
    ("perception",),
    ("robots",),
    ("sim",),
    ("skills",),
    ("agent",),
    ("rigs",),
    ("emulator",),
    ("bench",),
    ("daemon",),
    ("doctor",),
    ("cli",),
)
"""Bottom first. A module may import its own room and any room on a lower floor."""

MAX_MODULE_LINES = 400
MAX_FUNCTION_LINES = 60
DATA_TABLES: set[str] = set()
"""Modules that are mostly data tables (exempt from the size limits)."""


def _floor(room: str) -> int:
    for i, rooms in enumerate(LAYERS):
        if room in rooms:
            return i
    raise AssertionError(f"room '{room}' is on no floor: add it to LAYERS in {__file__}")


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(("pfea_cli", *parts))] = path
    return out


def _imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    deps: set[str] = set()
    is_pkg = path.name == "__init__.py"
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            deps |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".")
                keep = len(base) - node.level + (1 if is_pkg else 0)
                parent = ".".join(base[:keep] + ([node.module] if node.module else []))
            else:
                parent = node.module or ""
            for alias in node.names:
                full = f"{parent}.{alias.name}"
                deps.add(full if full in modules else parent)
    return {d for d in deps if d.startswith("pfea_cli.") and d != name}


def _room(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    return {name: _imports(name, path, modules) for name, path in modules.items()}


def test_every_import_points_down() -> None:
    up = []
    for name, deps in _graph().items():
        if name == "pfea_cli":
            continue
        here = _floor(_room(name))
        for dep in deps:
            if _floor(_room(dep)) > here:
                up.append(f"{name} -> {dep}")
    assert not up, "imports that run back up:\n" + "\n".join(sorted(up))


def test_no_circle_spans_two_rooms() -> None:
    rooms: dict[str, set[str]] = {}
    for name, deps in _graph().items():
        rooms.setdefault(_room(name), set()).update(
            _room(d) for d in deps if _room(d) != _room(name)
        )
    for room in rooms:
        seen, todo = set(), list(rooms[room])
        while todo:
            r = todo.pop()
            assert r != room, f"an import circle runs through the rooms '{room}' and '{r}'"
            if r not in seen:
                seen.add(r)
                todo += rooms.get(r, ())


def test_modules_and_functions_are_small() -> None:
    big = []
    for name, path in _modules().items():
        if name in DATA_TABLES:
            continue
        text = path.read_text()
        if len(text.splitlines()) > MAX_MODULE_LINES:
            big.append(f"{name}: {len(text.splitlines())} lines")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                length = node.end_lineno - node.lineno + 1  # type: ignore[operator]
                if length > MAX_FUNCTION_LINES:
                    big.append(f"{name}.{node.name}: {length} lines")
    assert not big, "too big:\n" + "\n".join(sorted(big))


def test_no_private_names_cross_modules() -> None:
    found = []
    for name, path in _modules().items():
        for node in ast.walk(ast.parse(path.read_text())):
            if (
                isinstance(node, ast.ImportFrom)
                and node.module
                and node.module.startswith("pfea_cli")
            ):
                for alias in node.names:
                    if alias.name.startswith("_"):
                        found.append(f"{name} imports {node.module}.{alias.name}")
    assert not found, "\n".join(found)
