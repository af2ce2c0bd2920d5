"""What the daemon hands commands to: the agent session, or anything that handles text."""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any, Protocol

Ask = Callable[[str], "str | None"]


class CommandHandler(Protocol):
    def handle(self, text: str, report: Callable[[str], None], ask: Ask | None = None) -> bool:
        """Carry out one instruction; call report(one-line message) for each step and the
        summary; call ask(question) for an answer (None: none came, cancel without moving);
        return whether it succeeded. Handlers without `ask` are called without it."""

    def stop(self) -> None:
        """Halt the current motion now (called from another thread)."""


def takes_ask(handler: Any) -> bool:
    """Whether `handler.handle` accepts the `ask` callback (older handlers do not)."""
    try:
        params = inspect.signature(handler.handle).parameters
    except (TypeError, ValueError):
        return False
    return "ask" in params or any(p.kind is p.VAR_KEYWORD for p in params.values())


def takes_prepared(handler: Any) -> bool:
    """Whether `handler.handle` accepts a plan made ahead (`prepared`, from its prepare())."""
    try:
        params = inspect.signature(handler.handle).parameters
    except (TypeError, ValueError):
        return False
    return "prepared" in params and callable(getattr(handler, "prepare", None))
