"""What a sentence's earlier clauses leave for the later ones: the last verb, objects and
destination ('... and put it in the box'), and the objects mentioned ('it', 'them')."""

from __future__ import annotations

from dataclasses import dataclass, field

from pfea_cli.language.frames import Action, Ref
from pfea_cli.language.tokens import Token


@dataclass
class Mention:
    ref: Ref
    taken: bool = False


@dataclass
class Context:
    verb_kind: str = ""
    objects: Ref | None = None
    dest: tuple[Ref, ...] = ()
    relation: str = ""
    last: Action | None = None
    mentions: list[Mention] = field(default_factory=list)
    any_will_do: bool = False
    """'whichever', 'either', 'doesn't matter which' was said: of 'X or Y', one will do."""


def use(toks: list[Token]) -> None:
    """Mark tokens as read, so they are not reported as words pfea ignored."""
    for t in toks:
        t.used = True
