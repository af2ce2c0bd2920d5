"""What pfea says while a command runs: say less, sooner.

By default one acknowledgement when the command is understood ("Putting the apple on the
plate."), a word when a step fails, a retry or a long task's halfway point, and one closing
sentence. `[tts] speak_steps` speaks the plan and every step instead (verbose). Lines the agent
tags (messages.Said) are spoken by kind; untagged lines from other handlers are spoken all
(verbose) or only the last one (the summary).
"""

from __future__ import annotations

from collections.abc import Callable

SPOKEN_KINDS = ("failed", "retry", "note", "done")
"""Kinds spoken even when not verbose; 'plan' speaks its acknowledgement, 'step' only at a
milestone."""


class Replies:
    def __init__(self, say: Callable[[str], None], verbose: bool) -> None:
        self._say = say
        self.verbose = verbose
        self.acked = ""
        """The acknowledgement already spoken for this command (said ahead of the plan)."""
        self._last_plain = ""

    def begin(self, first_reply: str = "") -> None:
        """A command starts; `first_reply`: its acknowledgement, to say right now."""
        self._last_plain = ""
        self.acked = first_reply
        if first_reply and not self.verbose:
            self._say(first_reply)

    def report(self, message: str) -> None:
        kind = getattr(message, "kind", None)
        if kind is None:  # untagged: another handler's line
            if self.verbose:
                self._say(message)
            else:
                self._last_plain = message
            return
        if self.verbose:
            self._say(message)
        elif kind == "plan":
            ack = getattr(message, "ack", "")
            if ack and ack != self.acked:
                self.acked = ack
                self._say(ack)
        elif kind in SPOKEN_KINDS or (kind == "step" and getattr(message, "milestone", False)):
            self._say(message)

    def end(self) -> None:
        """The command is over: an untagged handler's last line is its summary."""
        if self._last_plain:
            self._say(self._last_plain)
            self._last_plain = ""
