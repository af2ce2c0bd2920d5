"""A Config as TOML text that config.load() reads back equal, with each field's docstring as its
comment: what `pfea config --dump` prints and what config.toml is generated from."""

from __future__ import annotations

import ast
import dataclasses
import inspect
import json
import math
from pathlib import Path
from typing import Any

from pfea_cli import config as config_mod

CONFIG_HEADER = """\
# pfea configuration. Every setting is listed with its default; a file passed with --config or
# $PFEA_CONFIG may set any subset, and an unknown section or key is an error that names it.
# The defaults live in pfea_cli/config*.py; this file is generated from it with
#   pfea config --dump --comments --defaults > config.toml
# and tests/test_config.py keeps the two equal.
"""


def field_docs(source: str | Path | None = None) -> dict[str, dict[str, str]]:
    """Field docstrings of every class in config*.py: {class name: {field: docstring}}.

    Python keeps no attribute docstrings at runtime, so they are read from the source's AST: a
    string statement right after an annotated assignment documents that field.
    """
    here = Path(config_mod.__file__)
    # config.py and the modules it takes settings from (config_view.py, ...).
    paths = [Path(source)] if source else [here, *sorted(here.parent.glob("config_*.py"))]
    body = [n for p in paths for n in ast.parse(p.read_text(encoding="utf-8")).body]
    docs: dict[str, dict[str, str]] = {}
    for node in body:
        if not isinstance(node, ast.ClassDef):
            continue
        fields: dict[str, str] = {}
        for stmt, nxt in zip(node.body, node.body[1:], strict=False):
            if (
                isinstance(stmt, ast.AnnAssign)
                and isinstance(stmt.target, ast.Name)
                and isinstance(nxt, ast.Expr)
                and isinstance(nxt.value, ast.Constant)
                and isinstance(nxt.value.value, str)
            ):
                fields[stmt.target.id] = inspect.cleandoc(nxt.value.value)
        docs[node.name] = fields
    return docs


def toml_value(value: Any) -> str:
    """One TOML value (the config only holds bools, numbers, strings and tuples of them)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)  # shortest text that reads back as the same float
    if isinstance(value, str):
        # JSON's escapes are valid in TOML basic strings; TOML also forbids a raw DEL.
        return json.dumps(value, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {toml_value(v)}" for k, v in value.items()) + " }"
    raise ValueError(f"cannot write {value!r} ({type(value).__name__}) as TOML")


def _comment(text: str) -> list[str]:
    return [f"# {line}".rstrip() for line in text.splitlines()]


def config_toml(cfg: config_mod.Config, comments: bool = False) -> str:
    """`cfg` as a TOML document that config.load() reads back equal; with `comments`, each key
    is preceded by its field's docstring and the file by a header."""
    docs = field_docs() if comments else {}
    lines = [CONFIG_HEADER.rstrip("\n")] if comments else []
    scalars: list[tuple[str, Any]] = []
    sections: list[tuple[str, Any]] = []
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        (sections if dataclasses.is_dataclass(value) else scalars).append((f.name, value))
    for name, value in scalars:
        if comments and name in docs.get(type(cfg).__name__, {}):
            lines += _comment(docs[type(cfg).__name__][name])
        lines.append(f"{name} = {toml_value(value)}")
    for name, section in sections:
        if lines:
            lines.append("")
        lines.append(f"[{name}]")
        section_docs = docs.get(type(section).__name__, {})
        for f in dataclasses.fields(section):
            if comments and f.name in section_docs:
                lines += _comment(section_docs[f.name])
            lines.append(f"{f.name} = {toml_value(getattr(section, f.name))}")
    return "\n".join(lines) + "\n"
