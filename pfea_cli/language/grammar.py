"""The rules brain's language side: an instruction -> a list of Intents (no scene knowledge).

Deliberately small and explicit: verbs, quantifiers, exceptions, attributes, orderings and
clause splitting over the catalog's vocabulary. What it cannot parse it reports, it never guesses.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import lru_cache

from pfea_cli.knowledge.catalog import CATEGORY_WORDS, catalog

POLITE = re.compile(
    r"\b(please|kindly|could you|can you|would you|will you|i want you to|i'd like you to|"
    r"i would like you to|go ahead and|now|then|robot|pfea)\b"
)
STACK_VERBS = ("stack", "pile", "build a tower", "tower", "put on top of each other")
PLACE_VERBS = (
    "put",
    "place",
    "move",
    "drop",
    "pack",
    "store",
    "tidy up",
    "tidy",
    "organize",
    "organise",
    "sort",
    "clean up",
    "clear",
    "get",
    "bring",
    "transfer",
    "throw",
    "load",
    "set",
    "lay",
    "goes",
    "go",
    "pick up",
    "take",
    "stow",
)
PREPS = ("on top of", "inside of", "inside", "into", "onto", "in to", "on to", "in", "on", "to")
EXCEPT = (
    r"(?:except for|except|excluding|but not|other than|apart from|besides|but|not including|without|"
    r"leave|leaving|keep|keeping|not)"
)
NUMBERS = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "a pair of": 2}
LOCATIONS = re.compile(
    r"\b(on|from|off|at|across) (the )?(desk|table|tabletop|workspace|floor|mat)\b"
)
ORDER = re.compile(
    r"(?:in |by |from )?(?P<dir>reverse alphabetical|alphabetical|ascending|descending|increasing|decreasing|"
    r"most to fewest|fewest to most|least to most|most to least|largest to smallest|smallest to largest)"
    r"(?: order)?(?: (?:based on|according to|by|of|in) (?:the )?(?:number of )?(?P<attr>corners|sides|vertices|edges|size))?"
)
ORDER_ATTR = re.compile(
    r"(?:based on|according to|by|in order of) (?:the )?(?:number of )?(corners|sides|vertices|edges)"
)
SUPERLATIVE = re.compile(
    r"(?:with|that has|having) the (most|fewest|least|largest number of|smallest number of) (sides|corners|vertices|edges)"
)
MATCH_SAME = re.compile(
    r"\b(that|which)? ?(matches|match|matching|of the same|same|with the same|of its|its own)\b.*?(colou?r)?"
)
MATCH_DIFF = re.compile(
    r"\b(non-matching|nonmatching|not matching|different|another|other|wrong|mismatched|a different)\b[^,]*?colou?r"
)


class ParseError(ValueError):
    """The instruction could not be understood; the message says what to say instead."""


@dataclass(frozen=True)
class Selector:
    """Which movable objects a phrase means."""

    names: tuple[str, ...] = ()
    """Catalog names mentioned explicitly."""
    categories: tuple[str, ...] = ()
    everything: bool = False
    colors: tuple[str, ...] = ()
    symmetric: bool | None = None
    superlative: tuple[str, str] | None = None
    """('most'|'fewest', 'sides')."""
    exclude_names: tuple[str, ...] = ()
    exclude_categories: tuple[str, ...] = ()
    count: int | None = None
    words: str = ""
    """The phrase as said, for messages."""


@dataclass(frozen=True)
class Intent:
    kind: str
    """'place' or 'stack'."""
    objects: Selector
    dest: str = ""
    """Destination phrase as said ('' = infer, or for stacks: no base)."""
    match: str = ""
    """'' | 'same_color' | 'different_color': pair each object with a container by colour."""
    split_with_next: bool = False
    """'some of X into A and the rest into B'."""
    rest: bool = False
    order: tuple[str, str] | None = None
    """('letter'|'sides'|'size', 'asc'|'desc') for stacks."""
    extra: dict[str, str] = field(default_factory=dict)


@lru_cache(maxsize=1)
def vocabulary() -> dict[str, tuple[str, str]]:
    """Phrase -> ('name', catalog name) | ('category', category) | ('all', '')."""
    vocab: dict[str, tuple[str, str]] = {}
    for cat, words in CATEGORY_WORDS.items():
        for w in words:
            vocab[w] = ("category", cat)
    for w in (
        "object",
        "objects",
        "item",
        "items",
        "thing",
        "things",
        "everything",
        "all of it",
        "stuff",
        "everything else",
        "all objects",
        "all items",
        "shape",
        "shapes",
    ):
        vocab[w] = ("all", "")
    for name, e in catalog().items():
        phrases = {e.label.lower(), name.replace("_", " "), *(a.lower() for a in e.aliases)}
        if e.letter:
            phrases |= {
                f"letter {e.letter.lower()}",
                f"{e.letter.lower()} block",
                f"the letter {e.letter.lower()}",
            }
        for ph in phrases:
            if len(ph) == 1:
                continue  # bare letters are handled by 'letter x' phrases only
            vocab[ph] = ("name", name)
            if not ph.endswith("s"):
                vocab[ph + "s"] = ("name", name)
                vocab[ph + "es"] = ("name", name)
    return vocab


def clean(text: str) -> str:
    s = text.lower().replace("’", "'").replace("colour", "color")
    s = re.sub(r"[^\w\s',-]", " ", s).replace(",", " , ")
    s = POLITE.sub(" ", s)
    return re.sub(r"\s+", " ", s).strip()


def find_nouns(phrase: str) -> list[tuple[str, str, str]]:
    """Greedy longest-match of vocabulary phrases: [(kind, value, words)]."""
    vocab = vocabulary()
    tokens = phrase.split()
    out, i = [], 0
    while i < len(tokens):
        for n in range(min(5, len(tokens) - i), 0, -1):
            words = " ".join(tokens[i : i + n])
            if words in vocab:
                out.append((*vocab[words], words))
                i += n
                break
        else:
            i += 1
    return out


def _selector(phrase: str) -> Selector:
    phrase = LOCATIONS.sub(" ", phrase)
    exclude_names: list[str] = []
    exclude_cats: list[str] = []
    m = re.search(rf"\b{EXCEPT}\b (.*)$", phrase)
    if m and not re.search(r"\bbut\b (?:also|then)", phrase):
        for kind, value, _ in find_nouns(m.group(1)):
            (exclude_names if kind == "name" else exclude_cats).append(value)
        phrase = phrase[: m.start()]
    nouns = find_nouns(phrase)
    colors = tuple(c for c in re.findall(r"\b(\w+)\b", phrase) if c in _colors())
    symmetric = None
    if re.search(r"\b(asymmetric|non-symmetric|unsymmetric|not symmetric)", phrase):
        symmetric = False
    elif re.search(r"\bsymmetric|symmetrical\b", phrase):
        symmetric = True
    sup = SUPERLATIVE.search(phrase)
    superlative = None
    if sup:
        superlative = (
            "most" if sup.group(1) in ("most", "largest number of") else "fewest",
            "sides",
        )
    count = next((v for k, v in NUMBERS.items() if re.search(rf"\b{k}\b", phrase)), None)
    digits = re.search(r"\b(\d+)\b", phrase)
    if digits:
        count = int(digits.group(1))
    return Selector(
        names=tuple(v for k, v, _ in nouns if k == "name"),
        categories=tuple(v for k, v, _ in nouns if k == "category"),
        everything=any(k == "all" for k, _, _ in nouns)
        or bool(re.search(r"\beverything\b", phrase)),
        colors=colors,
        symmetric=symmetric,
        superlative=superlative,
        exclude_names=tuple(exclude_names),
        exclude_categories=tuple(exclude_cats),
        count=count,
        words=phrase.strip(),
    )


@lru_cache(maxsize=1)
def _colors() -> frozenset[str]:
    return frozenset(e.color for e in catalog().values())


def _split_dest(body: str) -> tuple[str, str]:
    """'the fruits into the red plate' -> ('the fruits', 'the red plate'); last preposition wins."""
    best = None
    for prep in PREPS:
        for m in re.finditer(rf"\b{prep}\b ", body):
            tail = body[m.end() :]
            if LOCATIONS.match(f"on {tail}") and re.match(
                r"(the )?(desk|table|tabletop|workspace|floor|mat)\b", tail
            ):
                continue
            if best is None or m.start() > best[0]:
                best = (m.start(), m.end())
    if best is None:
        return body, ""
    return body[: best[0]].strip(), body[best[1] :].strip()


def _order(text: str) -> tuple[tuple[str, str] | None, str]:
    m = ORDER.search(text)
    if not m:
        return None, text
    d = m.group("dir")
    attr = m.group("attr") or ""
    rest = text[: m.start()] + " " + text[m.end() :]
    if not attr:
        a2 = ORDER_ATTR.search(rest)
        if a2:
            attr = a2.group(1)
            rest = rest[: a2.start()] + " " + rest[a2.end() :]
    if "alphabetical" in d:
        return ("letter", "desc" if "reverse" in d else "asc"), rest
    key = "size" if (attr == "size" or "largest" in d or "smallest" in d) else "sides"
    desc = d in (
        "descending",
        "decreasing",
        "most to fewest",
        "most to least",
        "largest to smallest",
    )
    return (key, "desc" if desc else "asc"), rest


def _clauses(text: str) -> list[str]:
    """Split on 'and'/'then'/',' only where the right side carries its own destination or verb."""
    pieces = re.split(r"(\b(?:and then|and also|and|then|also)\b|,)", text)
    out: list[str] = []
    sep = ""
    for i, piece in enumerate(pieces):
        if i % 2:
            sep = piece
            continue
        part = piece.strip(" ,")
        if not part:
            continue
        has_dest = bool(_split_dest(part)[1]) or any(
            re.match(rf"{v}\b", part) for v in PLACE_VERBS + STACK_VERBS
        )
        joined = f"{out[-1]} {sep} {part}" if out else part
        if out and not has_dest:
            out[-1] = joined
        elif out and not _split_dest(out[-1])[1] and not any(v in out[-1] for v in STACK_VERBS):
            out[-1] = joined  # 'the apple and the pear into the bowl'
        else:
            out.append(part)
    return out


def parse(instruction: str) -> list[Intent]:
    text = clean(instruction)
    if not text:
        raise ParseError(
            "I didn't catch an instruction; say for example 'put the apple on the plate'"
        )
    intents: list[Intent] = []
    verb_kind = ""
    for clause in _clauses(text):
        kind = "stack" if any(re.search(rf"\b{v}\b", clause) for v in STACK_VERBS) else ""
        if not kind and any(re.search(rf"\b{v}\b", clause) for v in PLACE_VERBS):
            kind = "place"
        kind = kind or verb_kind
        if not kind and _split_dest(clause)[1] and find_nouns(_split_dest(clause)[0]):
            kind = "place"  # 'fruits on the plate and blocks in the box'
        if not kind:
            raise ParseError(
                f"I don't know what to do with '{instruction.strip()}'; say e.g. 'put the fruits on the plate'"
            )
        verb_kind = kind
        order, clause = _order(clause)
        verb = re.search(rf"\b({'|'.join(map(re.escape, STACK_VERBS + PLACE_VERBS))})\b", clause)
        if verb and verb.group(1) in ("go", "goes") and find_nouns(clause[: verb.start()]):
            # Subject first: 'everything but the stapler goes in the box'.
            body = f"{clause[: verb.start()]} {clause[verb.end() :]}".strip()
        else:
            body = clause[verb.end() :].strip() if verb else clause
        body = re.sub(
            r"\b(sequentially|one by one|one on top of (?:the )?other|on top of each other|up|away|neatly|together)\b",
            " ",
            body,
        )
        body = re.sub(r"\s+", " ", body).strip()
        obj_phrase, dest = _split_dest(body)
        exc = re.search(rf"\b{EXCEPT}\b .*$", dest)
        if exc:  # 'into the box, excluding the chewing gum'
            obj_phrase, dest = f"{obj_phrase} {exc.group(0)}", dest[: exc.start()].strip()
        obj_phrase, dest = obj_phrase.replace(",", " ").strip(), dest.replace(",", " ").strip()
        obj_phrase, dest = re.sub(r"\s+", " ", obj_phrase), re.sub(r"\s+", " ", dest)
        match = ""
        if dest and MATCH_DIFF.search(dest):
            match = "different_color"
        elif dest and re.search(
            r"\b(match|matches|matching|same colou?r|its colou?r|their colou?r)\b", dest
        ):
            match = "same_color"
        if match:
            dest = re.sub(r"\b(that|which|with|of|a|an|the)\b.*$", "", dest).strip() or dest
            dest = (
                "bowl" if "bowl" in body else (find_nouns(dest)[0][2] if find_nouns(dest) else dest)
            )
        rest = bool(re.match(r"(the )?(rest|remaining|others|remainder|other ones)\b", obj_phrase))
        sel = _selector(obj_phrase) if not rest else Selector(words=obj_phrase)
        split = bool(re.match(r"(some|half|a few|part) (of )?", obj_phrase))
        if (
            kind == "place"
            and not sel.names
            and not sel.categories
            and not sel.everything
            and not rest
        ):
            raise ParseError(f"which objects do you mean by '{obj_phrase or clause}'?")
        intents.append(Intent(kind, sel, dest, match, split, rest, order))
    return intents
