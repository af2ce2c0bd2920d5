"""What is not a command pfea can carry out, refused by its own words: questions ('what's the
weather'), actions pfea cannot do ('wash the cup', 'fill the bowl with water') and verbs it
does not know ('swap the apple and the pear')."""

from __future__ import annotations

from pfea_cli.language.frames import Unclear
from pfea_cli.language.tokens import Token
from pfea_cli.language.words import UNSUPPORTED_VERBS


def _use(toks: list[Token]) -> None:
    for t in toks:
        t.used = True


def non_command(toks: list[Token]) -> None:
    head = next((t for t in toks if not t.function and t.kind != "NEG"), None)
    if head is None:
        return
    if head.kind == "QUESTION":
        _use(toks)
        raise Unclear("I can't answer questions; I can move things: say for example "
                      "'put the apple on the plate'")  # fmt: skip
    if head.kind == "UNSUP" or (head.kind == "TAG" and head.text in UNSUPPORTED_VERBS):
        _use(toks)
        said = " ".join(t.text for t in toks[toks.index(head) :] if t.kind != "PUNCT")
        said = said if len(said) <= 60 else said[:57] + "..."
        raise Unclear(f"I can't {said}; I can put things in, on or next to others, "
                      "stack them, or line them up", (head.text,))  # fmt: skip


def unknown_verb(toks: list[Token]) -> None:
    """'swap the apple and the pear', 'bin the banana': a clause that opens with a word used as
    a verb pfea doesn't know is refused by that word, not read as a list of objects."""
    content = [k for k, t in enumerate(toks) if not t.function]
    if len(content) < 2:
        return
    first = toks[content[0]]
    after = toks[content[0] + 1 : content[1] + 1]
    article = bool(after) and after[0].kind == "DET"
    if first.kind == "WORD" or (first.kind in ("NAME", "CAT") and article):
        _use(toks)
        raise Unclear(f"I don't know how to {first.text} things; I can put them in, on or next "
                      "to others, stack them, or line them up", (first.text,))  # fmt: skip
