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
    _comparative(toks)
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


_MORE = frozenset({"more", "fewer", "less"})
_COUNTED = frozenset({"sides", "corners", "edges", "points", "vertices"})
_ORDERING = frozenset({"bottom", "top", "stack", "pile", "tower", "order", "first", "last"})


def _comparative(toks: list[Token]) -> None:
    """'put the red one on the one with more corners': more than which? Among several shapes
    that is no one object (as 'the most corners' is); ask. 'More corners than the square' and
    'stack them with more sides at the bottom' (an order) are read as said."""
    texts = [t.text for t in toks]
    if "than" in texts or any(w in _ORDERING for w in texts):
        return
    for a, b in zip(toks, toks[1:]):
        if a.text in _MORE and b.text in _COUNTED:
            _use(toks)
            raise Unclear(f"{a.text.capitalize()} {b.text} than which one? Say for example "
                          f"'the one with the {'most' if a.text == 'more' else 'fewest'} "
                          f"{b.text}'", slot="")  # fmt: skip
