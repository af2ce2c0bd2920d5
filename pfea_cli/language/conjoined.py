"""Descriptions joined by 'and' that are read one by one: 'the citrus fruit and the pear',
'the sour fruit and the round ones' (read as one description, the citrus said of the pear
found nothing, and 'sour and round' found no fruit)."""

from __future__ import annotations

from collections.abc import Callable

from pfea_cli.language.frames import Ref
from pfea_cli.language.tokens import Token

_HEADS = frozenset({"NAME", "CAT", "GEN", "LETTER", "TAG"})
_MODIFIERS = frozenset({"TAG", "COLOR", "SUP", "SIZE"})


def parts(given: list[Token], toks: list[Token], parse: Callable[[list[Token]], Ref | None],
          exclude: list[Ref]) -> Ref | None:  # fmt: skip
    """A Ref of `parts` when each piece between 'and's has its own head and one is modified
    ('the red and blue blocks' share their noun: None, read as one description). `toks`: the
    description's unread tokens; `given`: all it was given (the clause may have read its
    'and's already)."""
    if any(t.is_("CONJ", "or") for t in toks) or not toks:
        return None
    first, last = given.index(toks[0]), given.index(toks[-1])
    span = [t for t in given[first : last + 1] if t in toks or _joins(t)]
    pieces: list[list[Token]] = [[]]
    for t in span:
        if _joins(t):
            pieces.append([])
        else:
            pieces[-1].append(t)
    pieces = [p for p in pieces if p]
    heads = [[t for t in p if t.kind in _HEADS] for p in pieces]
    if len(pieces) < 2 or not all(heads):
        return None
    modified = any(
        t.kind in _MODIFIERS and t is not h[-1] for p, h in zip(pieces, heads) for t in p
    )
    if not modified:
        return None
    refs = [parse(p) for p in pieces]
    if any(r is None for r in refs):
        return None
    for t in span:
        if _joins(t):
            t.used = True
    said = " ".join(t.text for t in toks if t.kind != "PUNCT").strip()
    return Ref(words=said, parts=tuple(r for r in refs if r is not None), plural=True,
               exclude=tuple(exclude))  # fmt: skip


def _joins(t: Token) -> bool:
    return t.is_("CONJ", "and") or t.is_("PUNCT", ",")
