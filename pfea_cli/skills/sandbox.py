"""The AST allow-list interpreter for converter output: parse, check, then call skills directly.

Generated code is never exec'd, eval'd or compiled. It is parsed with `ast`, and only a flat
sequence of calls `vlamove.<skill>(literal, ...)` / `say("...")` is accepted, where `<skill>` is a
name in `SKILL_API` and every argument is a short string or small finite number literal of the
kind its parameter takes (`PARAMETER_KINDS`: an object phrase, a side, a sentence). Anything else
(imports, names, attribute chains, loops, lambdas, comprehensions, f-strings, subscripts, `**kw`,
dunder strings, calls nested in arguments, a number where an object is named ...) is rejected with
a one-line reason that the loop feeds back to the converter. Only after the whole program passes
are the skills called, in order, stopping at the first failure; an exception a skill raises ends
the program as that call's failed SkillResult.
"""

from __future__ import annotations

import ast
import logging
import math
import re
from dataclasses import dataclass
from typing import Any

from pfea_cli.knowledge.geometry import SIDES
from pfea_cli.messages import SkillResult
from pfea_cli.skills.api import PARAMETER_KINDS, SKILL_API

log = logging.getLogger(__name__)

MAX_CALLS = 20
"""Most skill calls one program may make (one plan step rarely needs more than three)."""
MAX_SOURCE_CHARS = 4000
"""Longer sources are refused before parsing (deeply nested input can exhaust the parser)."""
MAX_STRING_CHARS = 200
"""Longest string literal accepted: object phrases and spoken sentences are short."""
MAX_NUMBER = 1e6
"""Largest magnitude of a number literal; inf, nan and 4,000-digit integers never get through
(they break JSON output and arithmetic downstream)."""
MAX_ERROR_CHARS = 200
"""A skill's exception is cut to this many characters in its failed SkillResult."""

_MODULE = "vlamove"
_EXAMPLE = 'vlamove.pick_place("apple", "red plate")'
_SIGNATURE = re.compile(r"^(?:vlamove\.)?(\w+)\(([^)]*)\)")
_FENCE = re.compile(r"^```[ \t]*(?:python|py)?[ \t]*\n(.*?)\n?```$", re.DOTALL | re.IGNORECASE)

_WHAT = {
    ast.Import: "an import",
    ast.ImportFrom: "an import",
    ast.Assign: "an assignment",
    ast.AugAssign: "an assignment",
    ast.AnnAssign: "an assignment",
    ast.For: "a for loop",
    ast.AsyncFor: "a for loop",
    ast.While: "a while loop",
    ast.If: "an if statement",
    ast.With: "a with statement",
    ast.AsyncWith: "a with statement",
    ast.Try: "a try statement",
    ast.FunctionDef: "a function definition",
    ast.AsyncFunctionDef: "a function definition",
    ast.ClassDef: "a class definition",
    ast.Return: "a return statement",
    ast.Delete: "a del statement",
    ast.Global: "a global statement",
    ast.Nonlocal: "a nonlocal statement",
    ast.Raise: "a raise statement",
    ast.Assert: "an assert statement",
    ast.Pass: "a pass statement",
    ast.Break: "a break statement",
    ast.Continue: "a continue statement",
    ast.Match: "a match statement",
    ast.Lambda: "a lambda",
    ast.ListComp: "a comprehension",
    ast.SetComp: "a comprehension",
    ast.DictComp: "a comprehension",
    ast.GeneratorExp: "a comprehension",
    ast.NamedExpr: "an assignment expression (:=)",
    ast.JoinedStr: "an f-string",
    ast.FormattedValue: "an f-string",
    ast.Subscript: "a subscript",
    ast.Starred: "a starred argument",
    ast.Attribute: "an attribute access",
    ast.Name: "a variable name",
    ast.Call: "a call",
    ast.BinOp: "an arithmetic expression",
    ast.BoolOp: "a boolean expression",
    ast.Compare: "a comparison",
    ast.IfExp: "a conditional expression",
    ast.Await: "an await",
    ast.Yield: "a yield",
    ast.YieldFrom: "a yield",
    ast.List: "a list",
    ast.Tuple: "a tuple",
    ast.Dict: "a dict",
    ast.Set: "a set",
    ast.Constant: "a bare literal",
}


class SandboxError(ValueError):
    """Generated code is outside the allow-list; the message is the one-line reason."""

    @property
    def reason(self) -> str:
        return str(self)


@dataclass(frozen=True)
class SkillCall:
    """One checked call, arguments bound to the skill's parameters in API order."""

    skill: str
    args: tuple[str | int | float | bool, ...]
    line: int


def _parameters() -> tuple[dict[str, tuple[str, ...]], dict[str, dict[str, Any]]]:
    params: dict[str, tuple[str, ...]] = {}
    defaults: dict[str, dict[str, Any]] = {}
    for name, doc in SKILL_API.items():
        match = _SIGNATURE.match(doc)
        if match is None or match.group(1) != name:
            raise RuntimeError(f"SKILL_API[{name!r}] must start with its signature, e.g. {name}()")
        names, given = [], {}
        for p in (p.strip() for p in match.group(2).split(",") if p.strip()):
            pname, eq, default = (s.strip() for s in p.partition("="))
            names.append(pname)
            if eq:
                given[pname] = ast.literal_eval(default)
            if pname not in PARAMETER_KINDS:
                raise RuntimeError(
                    f"SKILL_API[{name!r}]: parameter {pname!r} has no PARAMETER_KINDS"
                )
        params[name], defaults[name] = tuple(names), given
    return params, defaults


PARAMETERS, DEFAULTS = _parameters()
"""Skill name -> parameter names, and -> {parameter: default} for the optional ones; read from
the signatures at the head of each SKILL_API entry (`put_near(obj, reference, side="")`)."""

_ALLOWED = ", ".join(f"vlamove.{n}" for n in PARAMETERS if n != "say") + ", say"


def strip_fences(source: str) -> str:
    """The code inside one ```python ... ``` fence, or `source` itself when it is not fenced."""
    text = source.strip()
    match = _FENCE.match(text)
    return match.group(1) if match else text


def _what(node: ast.AST) -> str:
    return _WHAT.get(type(node), f"a {type(node).__name__} node")


def _skill_name(func: ast.expr, line: int) -> str:
    if isinstance(func, ast.Name):
        if func.id == "say":
            return "say"
        raise SandboxError(f"line {line}: `{func.id}` is not a skill; allowed: {_ALLOWED}")
    if isinstance(func, ast.Attribute):
        owner = func.value
        if isinstance(owner, ast.Name) and owner.id == _MODULE:
            if func.attr in PARAMETERS:
                return func.attr
            raise SandboxError(
                f"line {line}: `vlamove.{func.attr}` is not a skill; allowed: {_ALLOWED}"
            )
        if isinstance(owner, ast.Name):
            raise SandboxError(
                f"line {line}: `{owner.id}.{func.attr}` is not a skill; allowed: {_ALLOWED}"
            )
        if isinstance(owner, ast.Attribute):
            raise SandboxError(
                f"line {line}: attribute chains are not allowed (`...{owner.attr}.{func.attr}`);"
                f" call vlamove.<skill>(...) directly"
            )
        raise SandboxError(
            f"line {line}: only vlamove.<skill>(...) and say(...) may be called, not "
            f"a method of {_what(owner)}"
        )
    raise SandboxError(f"line {line}: only vlamove.<skill>(...) and say(...) may be called")


def literal(node: ast.expr, line: int) -> str | int | float | bool:
    """The value of a literal argument (a string, a bounded finite number, True/False);
    SandboxError for anything else."""
    if (
        isinstance(node, ast.UnaryOp)
        and isinstance(node.op, (ast.USub, ast.UAdd))
        and isinstance(node.operand, ast.Constant)
        and isinstance(node.operand.value, (int, float))
        and not isinstance(node.operand.value, bool)
    ):
        number = node.operand.value
        return _number(-number if isinstance(node.op, ast.USub) else number, line)
    # (bool is an int; the parser makes no other subclasses of these)
    if not isinstance(node, ast.Constant) or not isinstance(node.value, (str, int, float)):
        if isinstance(node, ast.Constant):
            what = "None" if node.value is None else f"a {type(node.value).__name__} literal"
        else:
            what = _what(node)
        raise SandboxError(f"line {line}: arguments must be string or number literals, not {what}")
    value = node.value
    if isinstance(value, str):
        if "__" in value:
            raise SandboxError(f"line {line}: strings may not contain '__' (dunder names)")
        if len(value) > MAX_STRING_CHARS:
            raise SandboxError(
                f"line {line}: a string argument is {len(value)} characters; "
                f"at most {MAX_STRING_CHARS} are allowed"
            )
        if not value.isprintable():
            raise SandboxError(f"line {line}: strings may not contain control characters")
        return value
    return value if isinstance(value, bool) else _number(value, line)


def _number(value: int | float, line: int) -> int | float:
    # Compared, never printed: str() of a 4,000-digit int raises.
    if (isinstance(value, float) and not math.isfinite(value)) or abs(value) > MAX_NUMBER:
        raise SandboxError(
            f"line {line}: number literals must be finite and at most {MAX_NUMBER:,.0f} in size"
        )
    return value


def _kind(value: object) -> str:
    if isinstance(value, bool):
        return "a boolean"
    return "a string" if isinstance(value, str) else "a number"


def _short(text: str, limit: int = 40) -> str:
    return repr(text if len(text) <= limit else text[:limit] + "…")


def _check_kind(param: str, value: object, signature: str, line: int) -> None:
    """Each argument is what its parameter takes (PARAMETER_KINDS): a number is no object."""
    kind = PARAMETER_KINDS[param]
    where = f"line {line}: `{param}` of {signature}"
    if not isinstance(value, str):
        wanted = {"phrase": 'a string naming an object, e.g. "apple"', "side": "a string"}
        raise SandboxError(f"{where} must be {wanted.get(kind, 'a string')}, not {_kind(value)}")
    if kind == "phrase" and not value.strip():
        raise SandboxError(f'{where} must name an object, e.g. "apple"; it is empty')
    if kind == "side" and value.strip().lower() not in ("", *SIDES):
        allowed = ", ".join(f'"{s}"' for s in SIDES)
        raise SandboxError(f'{where} must be one of {allowed} or "" (any), not {_short(value)}')


def _check_call(call: ast.Call, line: int) -> SkillCall:
    skill = _skill_name(call.func, line)
    params = PARAMETERS[skill]
    shown = [f"{p}={DEFAULTS[skill][p]!r}" if p in DEFAULTS[skill] else p for p in params]
    signature = f"{'' if skill == 'say' else 'vlamove.'}{skill}({', '.join(shown)})"
    bound: dict[str, str | int | float | bool] = {}
    for i, arg in enumerate(call.args):
        if isinstance(arg, ast.Starred):
            raise SandboxError(f"line {line}: starred arguments (*args) are not allowed")
        if i >= len(params):
            raise SandboxError(f"line {line}: {skill} takes {len(params)} argument(s): {signature}")
        bound[params[i]] = literal(arg, line)
    for kw in call.keywords:
        if kw.arg is None:
            raise SandboxError(f"line {line}: keyword unpacking (**kwargs) is not allowed")
        if kw.arg not in params:
            raise SandboxError(f"line {line}: {skill} has no parameter `{kw.arg}`: {signature}")
        if kw.arg in bound:
            raise SandboxError(f"line {line}: `{kw.arg}` is given twice: {signature}")
        bound[kw.arg] = literal(kw.value, line)
    for p, default in DEFAULTS[skill].items():
        bound.setdefault(p, default)
    missing = [p for p in params if p not in bound]
    if missing:
        raise SandboxError(f"line {line}: {skill} is missing {', '.join(missing)}: {signature}")
    for p in params:
        _check_kind(p, bound[p], signature, line)
    return SkillCall(skill=skill, args=tuple(bound[p] for p in params), line=line)


def parse_program(source: str, max_calls: int = MAX_CALLS) -> tuple[SkillCall, ...]:
    """Check `source` against the allow-list; the calls it makes, or SandboxError with why not."""
    text = strip_fences(source)
    if len(text) > MAX_SOURCE_CHARS:
        raise SandboxError(
            f"program is {len(text)} characters; at most {MAX_SOURCE_CHARS} are allowed"
        )
    try:
        tree = ast.parse(text, mode="exec")
    except SyntaxError as exc:
        where = f"line {exc.lineno}: " if exc.lineno else ""
        raise SandboxError(f"{where}not valid Python ({exc.msg})") from None
    except (ValueError, RecursionError, MemoryError) as exc:
        raise SandboxError(f"not valid Python ({type(exc).__name__})") from None
    if not tree.body:
        raise SandboxError(f"program makes no calls; write one call per line, e.g. {_EXAMPLE}")
    if len(tree.body) > max_calls:
        raise SandboxError(f"program has {len(tree.body)} statements; at most {max_calls} allowed")
    calls = []
    for stmt in tree.body:
        line = stmt.lineno
        if not isinstance(stmt, ast.Expr):
            raise SandboxError(
                f"line {line}: {_what(stmt)} is not allowed; write only calls, e.g. {_EXAMPLE}"
            )
        if not isinstance(stmt.value, ast.Call):
            raise SandboxError(
                f"line {line}: {_what(stmt.value)} is not allowed; write only calls, "
                f"e.g. {_EXAMPLE}"
            )
        calls.append(_check_call(stmt.value, line))
    return tuple(calls)


def run_program(source: str, skills: Any, max_calls: int = MAX_CALLS) -> list[SkillResult]:
    """Check the whole program, then call `skills.<name>(*args)` for each call in order.

    `skills` has one method per SKILL_API name returning a SkillResult. Execution stops after
    the first result with ok=False; the results so far (that one included) are returned. A
    rejected program raises SandboxError before any skill is called. An exception a skill raises
    becomes that call's failed SkillResult (logged with its traceback), so no generated program
    can end the loop with a traceback.
    """
    calls = parse_program(source, max_calls=max_calls)
    results: list[SkillResult] = []
    for call in calls:
        method = getattr(skills, call.skill)
        try:
            result = method(*call.args)
        except Exception as exc:  # a skill bug or a device error must not end the run
            log.warning("line %d: %s raised", call.line, call.skill, exc_info=True)
            result = SkillResult(call.skill, call.args, False, _crash(call.skill, exc))
        if not isinstance(result, SkillResult):
            raise TypeError(
                f"skill {call.skill} returned {type(result).__name__}; it must return SkillResult"
            )
        log.debug("line %d: %s%r -> %s", call.line, call.skill, call.args, result.message)
        results.append(result)
        if not result.ok:
            log.info("%s failed, skipping the rest of the program: %s", call.skill, result.message)
            break
    return results


def _crash(skill: str, exc: Exception) -> str:
    """One line saying which skill broke and how (cut to MAX_ERROR_CHARS)."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    if len(text) > MAX_ERROR_CHARS:
        text = text[: MAX_ERROR_CHARS - 1] + "…"
    return f"{skill} failed unexpectedly ({type(exc).__name__}: {text})"
