"""What one word adds to a description: the accumulator a phrase is read into, and one
reader per kind of word ('the' makes it definite, 'two' counts, 'red' adds a colour)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from pfea_cli.knowledge.catalog import catalog
from pfea_cli.language.frames import Ref
from pfea_cli.language.lexicon import plural_forms
from pfea_cli.language.tokens import Token

MASS_NOUNS = frozenset({"fruit", "stationery", "stationary", "stuff", "food", "candy",
                        "office supplies", "junk food", "toiletries", "alphabet"})  # fmt: skip
"""Category words that mean all of them even in the singular ('put the fruit in the box')."""
_PLURAL_GENERIC = frozenset({"things", "objects", "items", "stuff", "everything", "ones",
                             "pieces", "all of it", "it all", "all of them", "them all",
                             "the lot", "whole lot", "everything else", "all the rest",
                             "anything", "whatever"})  # fmt: skip

_ONE_THING = frozenset({"thing", "item", "object", "piece", "one"})


@dataclass
class Acc:
    """What the rules have read so far."""

    names: list[frozenset[str]] = field(default_factory=list)
    name_words: list[str] = field(default_factory=list)
    categories: list[str] = field(default_factory=list)
    colors: list[str] = field(default_factory=list)
    tags: list[str] = field(default_factory=list)
    not_tags: list[str] = field(default_factory=list)
    not_categories: list[str] = field(default_factory=list)
    not_colors: list[str] = field(default_factory=list)
    generic: bool = False
    plural: bool = False
    definite: bool = True
    rest: bool = False
    pronoun: bool = False
    quantity: str = ""
    count: int | None = None
    ordinal: int | None = None
    sides: int | None = None
    sides_range: tuple[int, int] | None = None
    symmetric: bool | None = None
    superlative: tuple[str, str] | None = None
    nearest: Ref | None = None
    letter_before: str = ""
    letter_after: str = ""
    location: str = ""
    alternatives: list[Ref] = field(default_factory=list)
    exclude: list[Ref] = field(default_factory=list)
    negate_next: bool = False
    negated: bool = False
    """The last word read was negated ('not red' ... 'or blue')."""
    one: bool = False
    """Said with 'a' / 'an'."""
    mass: bool = False
    """Plural only because of a mass noun ('the stationery'): 'the stationery item' is one."""


def letter_names() -> dict[str, str]:
    """'A' -> 'letter_a' for every letter block in the catalog."""
    return {e.letter: n for n, e in catalog().items() if e.letter}


COUNTED = frozenset({"CAT", "NAME", "COLOR", "GEN", "SIZE", "SUP", "POS"})


def _det(t: Token, acc: Acc, negate: bool) -> None:
    acc.definite = acc.definite and t.text not in ("a", "an")
    if t.text in ("a", "an"):
        acc.one = True  # 'a fruit': one of them, even of a word that is otherwise all


def _name(t: Token, acc: Acc, negate: bool) -> None:
    acc.names.append(t.value)
    acc.name_words.append(t.text)
    acc.plural = acc.plural or t.text in plural_forms()


def _letter_name(t: Token, acc: Acc, negate: bool) -> None:
    # A letter the catalog has no block for is kept, to be said to be missing.
    acc.names.append(frozenset({letter_names().get(t.value, f"letter_{t.value.lower()}")}))


def _category(t: Token, acc: Acc, negate: bool) -> None:
    (acc.not_categories if negate else acc.categories).append(t.value)
    mass = t.text in MASS_NOUNS and not acc.one  # 'the fruit' is all of it; 'a fruit' is one
    acc.mass = mass and not acc.plural and not t.text.endswith("s")
    acc.plural = acc.plural or t.text.endswith("s") or mass


def _generic(t: Token, acc: Acc, negate: bool) -> None:
    acc.generic = True
    if acc.mass and t.text in _ONE_THING:  # 'the stationery item', 'the food thing': one
        acc.plural = acc.mass = False
    acc.plural = acc.plural or t.text in _PLURAL_GENERIC
    if t.text in ("everything else", "all the rest"):  # 'the cookie and everything else edible'
        acc.rest = True


def _rest(t: Token, acc: Acc, negate: bool) -> None:
    acc.rest = True
    # 'the others', 'the rest' are several; 'the other one' is one (its noun says how many)
    acc.plural = acc.plural or t.text != "other"


def _colour(t: Token, acc: Acc, negate: bool) -> None:
    (acc.not_colors if negate else acc.colors).append(t.value)


def _tag(t: Token, acc: Acc, negate: bool) -> None:
    (acc.not_tags if negate else acc.tags).append(t.value)
    if not negate:  # 'the sweets', 'the candy': a tag said as a noun, all of them
        noun = t.text.endswith("s") and not t.text.endswith(("ss", "us", "is"))  # not 'citrus'
        mass = t.text in MASS_NOUNS and not acc.one
        acc.mass = mass and not (acc.plural or noun)
        acc.plural = acc.plural or noun or mass


def _symmetry(t: Token, acc: Acc, negate: bool) -> None:
    acc.symmetric = (not t.value) if negate else t.value


def _set(field_name: str) -> Callable[[Token, Acc, bool], None]:
    def read(t: Token, acc: Acc, negate: bool) -> None:
        setattr(acc, field_name, t.value)

    return read


def _append(field_name: str) -> Callable[[Token, Acc, bool], None]:
    def read(t: Token, acc: Acc, negate: bool) -> None:
        getattr(acc, field_name).append(t.value)

    return read


READERS: dict[str, Callable[[Token, Acc, bool], None]] = {
    "DET": _det,
    "QUANT": lambda t, acc, negate: _quantity(t, acc),
    "ORD": _set("ordinal"),
    "NAME": _name,
    "LETTER": _letter_name,
    "CAT": _category,
    "GEN": _generic,
    "REST": _rest,
    "COLOR": _colour,
    "TAG": _tag,
    "SHAPE": _tag,
    "SYM": _symmetry,
    "SUP": _set("superlative"),
    "SIZE": _set("superlative"),
    "POS": _set("superlative"),
}
"""How each kind of word adds to a description."""


def _quantity(t: Token, acc: Acc) -> None:
    t.used = True
    v = t.value
    if isinstance(v, int):
        acc.count = v
        acc.plural = v > 1
    elif v in ("all", "each"):
        acc.quantity = acc.quantity or v
        acc.plural = True
    elif v in ("some", "half", "any", "only"):
        acc.quantity = acc.quantity or v
    elif v == "none":
        acc.quantity = "none"
