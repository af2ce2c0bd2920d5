"""What an instruction means, before it meets the scene: descriptions of objects (Ref) and the
actions asked for (Place, Stack, LineUp, Keep, Pick). The parser builds these; the rules brain
grounds them in what the camera sees (agent/resolve.py) and plans them (agent/rules_plan.py)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace


@dataclass(frozen=True)
class Ref:
    """A description of one or more objects, as said ('the two red fruits except the apple')."""

    words: str = ""
    """The phrase as said, for messages."""
    names: tuple[frozenset[str], ...] = ()
    """Each object named explicitly: the catalog names the phrase can mean ('hammer' may be
    the hammer or the claw hammer)."""
    name_words: tuple[str, ...] = ()
    """The words that said each name ('red block'), parallel to `names`."""
    categories: tuple[str, ...] = ()
    generic: bool = False
    """'things', 'everything', 'the yellow one'."""
    colors: tuple[str, ...] = ()
    tags: tuple[str, ...] = ()
    not_tags: tuple[str, ...] = ()
    not_categories: tuple[str, ...] = ()
    not_colors: tuple[str, ...] = ()
    """'the block that isn't red or blue'."""
    symmetric: bool | None = None
    sides: int | None = None
    sides_range: tuple[int, int] | None = None
    """'with more than four sides': (5, 99); 'at most four corners': (0, 4)."""
    letter_before: str = ""
    letter_after: str = ""
    superlative: tuple[str, str] | None = None
    """(quantity, 'max'|'min'): size, height, length, left, right, front, sides."""
    nearest: Ref | None = None
    """'the fruit nearest the soap': the one closest to this reference."""
    count: int | None = None
    quantity: str = ""
    """'all' | 'each' | 'any' | 'some' | 'half' | 'only' | ''."""
    plural: bool = False
    definite: bool = True
    rest: bool = False
    """'the rest', 'the others', 'everything else', 'the other fruit'."""
    pronoun: bool = False
    """'it', 'them': the objects of an earlier clause."""
    ordinal: int | None = None
    """'the third one'."""
    exclude: tuple[Ref, ...] = ()
    choice: bool = False
    """'either A or B', 'A or B, whichever': any one of them will do."""
    alternatives: tuple[Ref, ...] = ()
    """For `choice`: the alternatives."""
    location: str = ""
    """'on the table': where the objects are said to be (only the table is understood)."""
    match: str = ""
    """Destination only: 'same_color' | 'different_color' ('the bowl of its own colour')."""
    parts: tuple[Ref, ...] = ()
    """'the sour fruit and the round ones', 'the savoury snack and the toothbrush': descriptions
    joined by 'and', each read on its own; the objects are all that they mean."""

    def named(self) -> set[str]:
        return {n for group in self.names for n in group} | {
            n for p in self.parts for n in p.named()
        }

    def with_(self, **changes: object) -> Ref:
        return replace(self, **changes)  # type: ignore[arg-type]

    @property
    def describes_anything(self) -> bool:
        return bool(
            self.names or self.categories or self.generic or self.colors or self.tags
            or self.not_tags or self.not_categories or self.not_colors or self.rest or self.pronoun
            or self.symmetric is not None or self.sides is not None or self.superlative
            or self.sides_range or self.nearest or self.letter_before or self.letter_after
            or self.alternatives or self.parts
        )  # fmt: skip


@dataclass(frozen=True)
class Place:
    """Put `objects` somewhere: in/on a container or object, or next to one."""

    objects: Ref
    relation: str
    """'in' | 'on' | 'near' | 'left_of' | 'right_of' | 'in_front_of' | 'behind' | 'between'."""
    dest: tuple[Ref, ...] = ()
    """One destination; two for 'between'; several alternatives for a choice."""
    location: str = ""
    """A place that is no object ('floor', 'fridge'): only to be refused by name."""
    per_dest: int | None = None
    """'two fruits on each plate', 'one block in each bowl'."""
    spread: bool = False
    """'divide / share X between A and B': every destination gets some."""
    tidy: bool = False
    """'tidy / organize / put away X': with no destination said, where such things belong."""
    text: str = ""
    order: tuple[str, str] | None = None
    """'... in the box in alphabetical order': the order of the moves (key, asc | desc)."""


@dataclass(frozen=True)
class Stack:
    objects: Ref
    base: Ref | None = None
    order: tuple[str, str] | None = None
    """('letter' | 'sides' | 'size', 'asc' | 'desc'): bottom to top."""
    sequence: tuple[Ref, ...] = ()
    """Explicit bottom-to-top order ('the hexagon at the bottom, then the pentagon ...')."""
    bottom: Ref | None = None
    top: Ref | None = None
    count: int | None = None
    """'a stack of three blocks'."""
    text: str = ""


@dataclass(frozen=True)
class LineUp:
    """'line the letters up from left to right in alphabetical order'."""

    objects: Ref
    order: tuple[str, str] | None = None
    direction: str = "right"
    """Each next object goes to this side of the one before ('right': left to right)."""
    reference: Ref | None = None
    relation: str = ""
    """'line up the tools in front of the box': all of them `relation` the reference."""
    text: str = ""


@dataclass(frozen=True)
class Keep:
    """'don't touch the cup', 'leave the rest where they are': these must not move."""

    objects: Ref
    text: str = ""
    negated: tuple[str, Ref] | None = None
    """'do not put the banana ON THE PLATE': the relation and the words of the place, for
    'just the other fruits' after it."""


@dataclass(frozen=True)
class Pick:
    """'pick up the apple' with no destination (yet): a later 'put it ...' says where."""

    objects: Ref
    text: str = ""


Action = Place | Stack | LineUp | Keep | Pick


@dataclass(frozen=True)
class Command:
    actions: tuple[Action, ...]
    exclusive: bool = False
    """'... and nothing else', 'just the fruit': everything not moved must stay put."""
    notes: tuple[str, ...] = field(default=())
    """What was read generously (typos taken as words), to say back."""


def describe(x: object) -> str:
    """A compact reading of a frame: only the fields that say something."""
    from dataclasses import fields, is_dataclass

    if isinstance(x, Ref):
        parts = [f"{f.name}={_short(getattr(x, f.name))}" for f in fields(x)
                 if f.name != "words" and getattr(x, f.name) not in ((), None, "", False)
                 and not (f.name == "definite" and x.definite)]  # fmt: skip
        return "Ref(" + ", ".join(parts) + ")"
    if is_dataclass(x):
        parts = [
            f"{f.name}={describe(getattr(x, f.name))}"
            for f in fields(x)
            if f.name != "text" and getattr(x, f.name) not in ((), None, "", False)
        ]
        return f"{type(x).__name__}(" + ", ".join(parts) + ")"
    if isinstance(x, tuple):
        return "(" + ", ".join(describe(v) for v in x) + ")"
    return repr(x)


def _short(v: object) -> str:
    if isinstance(v, tuple) and v and isinstance(v[0], frozenset):
        return "[" + ", ".join("|".join(sorted(g)) for g in v) + "]"
    return describe(v)


class Unclear(ValueError):
    """The instruction is not understood; the message names the words and what pfea can do."""

    def __init__(self, message: str, words: tuple[str, ...] = (), slot: str | None = None) -> None:
        super().__init__(message)
        self.words = words
        self.slot = slot
        """When the message is a question: the words its answer replaces ('it'), or '' when
        the answer completes the instruction ('where should I put it?' - 'in the box')."""
