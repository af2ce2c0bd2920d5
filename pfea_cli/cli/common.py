"""What every cli/*.py shares: the one rich Console, the global flags, error rendering, strict
JSON output, and the built-in defaults quoted in help texts.

Text from users, ASR, an LLM, files or devices is data, never markup: it goes through `plain()`
before Rich sees it, and the consoles do not turn `:name:` into emoji.
"""

from __future__ import annotations

import functools
import json
import logging
import math
import re
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Annotated, Any, NoReturn, TypeVar

import typer
from rich.console import Console
from rich.markup import escape

from pfea_cli import config as config_mod
from pfea_cli.config_toml import toml_value

console = Console(emoji=False)
console_err = Console(stderr=True, soft_wrap=True, emoji=False)  # errors stay one line
log = logging.getLogger(__name__)

T = TypeVar("T")

_CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f-\x9f]")
MAX_JSON_INT = 2**63
"""Larger integers are written as strings (strict parsers and JavaScript lose them)."""


def plain(text: object) -> str:
    """`text` as Rich shows it literally: markup escaped ('[red]' stays '[red]'), terminal
    control characters (escape sequences, bells) made visible as '\\x1b'."""
    return escape(_CONTROL.sub(lambda m: f"\\x{ord(m.group()):02x}", str(text)))


def json_safe(value: Any) -> Any:
    """`value` with what strict JSON cannot hold replaced: inf/nan -> null, huge ints -> str."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= MAX_JSON_INT:
        return (
            str(value) if value.bit_length() <= 13000 else hex(value)
        )  # str() stops at 4300 digits
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value


def strict_json(value: Any, **kwargs: Any) -> str:
    """RFC 8259 JSON text (never NaN / Infinity, which strict parsers reject)."""
    return json.dumps(json_safe(value), allow_nan=False, **kwargs)


def print_json(value: Any) -> None:
    """Print `value` as strict JSON on stdout (pretty and coloured on a terminal)."""
    text = strict_json(value)
    if console.is_terminal:
        console.print_json(text)
    else:
        typer.echo(text)


class UserError(Exception):
    """An error a user can fix: printed as one line (exit 1, or 2 for usage errors)."""

    def __init__(self, message: str, usage: bool = False) -> None:
        super().__init__(message)
        self.usage = usage


def guard(fn: Callable[..., T]) -> Callable[..., T]:
    """Wrap a command: a UserError becomes one red line and exit code 1 (2 for usage errors)."""

    @functools.wraps(fn)
    def wrapper(*args: object, **kwargs: object) -> T:
        try:
            return fn(*args, **kwargs)
        except (UserError, config_mod.ConfigError) as exc:  # (a flag out of its range)
            if STATE.debug:
                raise
            console_err.print(f"[red]error:[/red] {plain(exc)}", highlight=False)
            raise typer.Exit(2 if getattr(exc, "usage", True) else 1) from None
        except (typer.Exit, typer.Abort, typer.exceptions.TyperException):
            raise  # exit codes and usage errors typer renders itself
        except Exception as exc:  # the last line of defence: one line, never a traceback
            if STATE.debug:
                raise
            log.debug("unexpected error", exc_info=True)
            console_err.print(f"[red]error:[/red] {plain(_internal(exc))}", highlight=False)
            raise typer.Exit(1) from None

    return wrapper


def _internal(exc: Exception) -> str:
    text = " ".join(str(exc).split())
    text = text if len(text) <= 200 else text[:199] + "…"
    return (
        f"internal error ({type(exc).__name__}: {text}); rerun with --debug for the traceback "
        f"and report it"
    )


@dataclass
class _State:
    config_path: str | None = None
    debug: bool = False


STATE = _State()


def load_config() -> config_mod.Config:
    try:
        return config_mod.load(STATE.config_path)
    except config_mod.ConfigError as exc:
        raise UserError(str(exc), usage=True) from None


@contextmanager
def user_errors(*kinds: type[BaseException]) -> Iterator[None]:
    """Turn expected exceptions into one-line errors (tracebacks only with --debug)."""
    try:
        yield
    except kinds as exc:
        if STATE.debug:
            raise
        console_err.print(f"[red]error:[/red] {plain(exc)}", highlight=False)
        raise typer.Exit(1) from None


def fail(message: str, code: int = 1) -> NoReturn:
    console_err.print(f"[red]error:[/red] {plain(message)}", highlight=False)
    raise typer.Exit(code)


def default(section: str, key: str) -> str:
    """'default: [section] key = value' with the built-in value, for an option whose default comes
    from the config (its own default is None, so `--help` shows this instead of a sentinel)."""
    value = getattr(getattr(config_mod.Config(), section), key)
    return f"default: [{section}] {key} = {toml_value(value)}"


JsonFlag = Annotated[bool, typer.Option("--json", help="print JSON")]
SeedOption = Annotated[int, typer.Option("--seed", help="layout seed")]
GuiFlag = Annotated[bool, typer.Option("--gui", help="open the PyBullet window")]
