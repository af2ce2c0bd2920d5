"""What every cli/*.py shares: the one rich Console, the global flags, error rendering, and the
built-in defaults quoted in help texts."""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Annotated, NoReturn, TypeVar

import typer
from rich.console import Console
from rich.markup import escape

from pfea_cli import config as config_mod
from pfea_cli.config_toml import toml_value

console = Console()
console_err = Console(stderr=True, soft_wrap=True)  # errors stay one line

T = TypeVar("T")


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
        except UserError as exc:
            if STATE.debug:
                raise
            console_err.print(f"[red]error:[/red] {escape(str(exc))}", highlight=False)
            raise typer.Exit(2 if exc.usage else 1) from None

    return wrapper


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
        console_err.print(f"[red]error:[/red] {escape(str(exc))}", highlight=False)
        raise typer.Exit(1) from None


def fail(message: str, code: int = 1) -> NoReturn:
    console_err.print(f"[red]error:[/red] {escape(message)}", highlight=False)
    raise typer.Exit(code)


def default(section: str, key: str) -> str:
    """'default: [section] key = value' with the built-in value, for an option whose default comes
    from the config (its own default is None, so `--help` shows this instead of a sentinel)."""
    value = getattr(getattr(config_mod.Config(), section), key)
    return f"default: [{section}] {key} = {toml_value(value)}"


JsonFlag = Annotated[bool, typer.Option("--json", help="print JSON")]
SeedOption = Annotated[int, typer.Option("--seed", help="layout seed")]
GuiFlag = Annotated[bool, typer.Option("--gui", help="open the PyBullet window")]
