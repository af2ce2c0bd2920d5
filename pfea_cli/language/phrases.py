"""Descriptions of objects: a run of tokens -> a Ref ('the two red fruits except the apple',
'the thing you brush your teeth with', 'the block with the most sides', 'the F and the P').
Every token a rule reads is marked used; the clause parser reports whatever content is left.
"""

from __future__ import annotations

from pfea_cli.knowledge.catalog import catalog
from pfea_cli.language import conjoined
from pfea_cli.language.descriptors import COUNTED, READERS, Acc
from pfea_cli.language.frames import Ref, Unclear
from pfea_cli.language.lexicon import lexicon
from pfea_cli.language.tokens import Token
from pfea_cli.language.words import BESIDE_RELATIONS

_SIDES_WORDS = frozenset({"sides", "side", "corners", "corner", "vertices", "edges"})
_NOMINAL = frozenset({"NAME", "CAT", "GEN", "REST", "LETTER", "COLOR", "TAG", "SYM"})


def parse_ref(toks: list[Token], pronouns: bool = True) -> Ref | None:
    """The description these tokens give (or None when they name nothing): coordination,
    alternatives ('X or Y'), exclusions ('except Z'), a reference ('nearest / left of Y')."""
    several, given = _coordinated(toks), toks
    toks = [t for t in toks if not t.used]  # read by another rule already
    if not toks:
        return None
    cut = next((k for k, t in enumerate(toks) if t.kind == "EXCEPT" and k > 0), None)
    acc = Acc()
    if cut is not None:
        for ex in _split_list(toks[cut + 1 :]):
            ref = parse_ref(ex)  # 'except it' is always a pronoun
            if ref is not None:
                acc.exclude.append(ref)
        toks[cut].used = True
        toks = toks[:cut]
    alts = _split_or(toks)
    if len(alts) > 1:
        refs = [r for r in (parse_ref(a, pronouns) for a in alts) if r is not None]
        refs = _share_head(refs)
        if len(refs) > 1:
            free = any(t.text == "either" for t in toks)  # 'either A or B': any will do
            return Ref(words=_words(toks), choice=free, alternatives=tuple(refs),
                       exclude=tuple(acc.exclude))  # fmt: skip
    if several and (joined := conjoined.parts(given, toks, lambda p: parse_ref(p), acc.exclude)):
        return joined
    _read(toks, acc, pronouns)
    if not _names_anything(acc):
        return None
    ref = _ref(acc, toks)
    return ref.with_(plural=True) if several else ref


def _share_head(refs: list[Ref]) -> list[Ref]:
    """'the green or the blue bowl': an alternative said without its noun takes the last one's."""
    last = refs[-1] if refs else None
    if last is None or not (last.names or last.categories):
        return refs
    head: dict[str, object] = {"categories": last.categories}
    if last.name_words:
        word = last.name_words[-1].split()[-1]
        entry = lexicon().get(word)
        if entry is not None and entry.kind == "NAME":
            head = {"names": (entry.value,), "name_words": (word,)}
        elif entry is not None and entry.kind == "CAT":
            head = {"categories": (entry.value,)}
    out = []
    for r in refs:
        bare = not (r.names or r.categories or r.generic) and (r.colors or r.superlative)
        out.append(r.with_(**head) if bare else r)
    return out


_NEGATABLE = frozenset({"COLOR", "TAG", "CAT", "SYM", "SHAPE", "DET", "AUX", "GLUE"})


def _split_or(toks: list[Token]) -> list[list[Token]]:
    """'the apple or the pear': alternatives; not after a negation ('isn't red or blue')."""
    parts: list[list[Token]] = [[]]
    negated = False
    for t in toks:
        negated = t.kind == "NEG" or (negated and (t.kind in _NEGATABLE or t.is_("CONJ", "or")))
        if t.is_("CONJ", "or") and negated:
            parts[-1].append(t)
        elif t.is_("CONJ", "or"):
            t.used = True
            parts.append([])
        elif t.text == "either":
            t.used = True
        else:
            parts[-1].append(t)
    return [p for p in parts if p]


def _split_list(toks: list[Token]) -> list[list[Token]]:
    parts: list[list[Token]] = [[]]
    for t in toks:
        if t.is_("CONJ", "and", "or") or t.is_("PUNCT", ","):
            t.used = True
            parts.append([])
        else:
            parts[-1].append(t)
    return [p for p in parts if p]


def _words(toks: list[Token]) -> str:
    return " ".join(t.text for t in toks if t.kind != "PUNCT").strip()


def _names_anything(acc: Acc) -> bool:
    return bool(
        acc.names or acc.categories or acc.generic or acc.colors or acc.tags or acc.rest
        or acc.pronoun or acc.not_tags or acc.not_categories or acc.not_colors
        or acc.symmetric is not None
        or acc.sides is not None or acc.sides_range or acc.superlative or acc.letter_before
        or acc.letter_after
    )  # fmt: skip


def _coordinated(toks: list[Token]) -> bool:
    """'the red one and the green one': two heads joined by 'and' are several objects."""
    heads = [t for t in toks if t.kind in ("NAME", "CAT", "GEN", "LETTER", "REST")]
    return len(heads) > 1 and any(t.is_("CONJ", "and") or t.is_("PUNCT", ",") for t in toks)


def _apposition(acc: Acc) -> None:
    """'the letters F and P': the category word is the kind of those named, not all of it."""
    if not acc.names or not acc.categories:
        return
    cats = set(acc.categories)
    entries = catalog()

    def typed(group: frozenset[str]) -> bool:
        return any(n in entries and entries[n].category in cats for n in group) or any(
            n.startswith("letter_") and "letter" in cats for n in group
        )

    if all(typed(g) for g in acc.names):
        acc.categories = []
        acc.plural = acc.plural or len(acc.names) > 1


def _shared_head(acc: Acc) -> None:
    """'the red and blue blocks': with other colours said, 'blue block' is a colour and a kind."""
    if not acc.colors or not acc.names:
        return
    lex = lexicon()
    keep: list[tuple[frozenset[str], str]] = []
    for group, words in zip(acc.names, acc.name_words):
        parts = words.split()
        colour = lex.get(parts[0]) if len(parts) == 2 else None
        noun = lex.get(parts[1]) if len(parts) == 2 else None
        if colour and colour.kind == "COLOR" and noun and noun.kind == "CAT":
            acc.colors.append(colour.value)
            acc.categories.append(noun.value)
            acc.plural = True
        else:
            keep.append((group, words))
    acc.names = [g for g, _ in keep]
    acc.name_words = [w for _, w in keep]


def _ref(acc: Acc, toks: list[Token]) -> Ref:
    _shared_head(acc)
    _apposition(acc)
    return Ref(
        words=_words(toks),
        names=tuple(acc.names),
        name_words=tuple(acc.name_words),
        categories=tuple(dict.fromkeys(acc.categories)),
        generic=acc.generic,
        colors=tuple(dict.fromkeys(acc.colors)),
        tags=tuple(acc.tags),
        not_tags=tuple(acc.not_tags),
        not_categories=tuple(acc.not_categories),
        not_colors=tuple(acc.not_colors),
        symmetric=acc.symmetric,
        sides=acc.sides,
        sides_range=acc.sides_range,
        letter_before=acc.letter_before,
        letter_after=acc.letter_after,
        superlative=acc.superlative,
        nearest=acc.nearest,
        count=acc.count,
        quantity=acc.quantity,
        plural=acc.plural or len(acc.names) > 1 or acc.count not in (None, 1),
        definite=acc.definite,
        rest=acc.rest,
        pronoun=acc.pronoun,
        ordinal=acc.ordinal,
        exclude=tuple(acc.exclude),
        location=acc.location,
    )


def _read(toks: list[Token], acc: Acc, pronouns: bool) -> None:
    k = 0
    while k < len(toks):
        k = _step(toks, k, acc, pronouns)
    _relative_glue(toks, acc)
    _alphabet_position(toks, acc)


def _alphabet_position(toks: list[Token], acc: Acc) -> None:
    """'the first letter of the alphabet', 'the last letter': first or last alphabetically."""
    said = next((t for t in toks if t.text in ("first", "last") and not t.used), None)
    ordinal = acc.ordinal if acc.ordinal in (1, -1) else None
    if said is not None and any("alphabet" in t.text for t in toks):
        ordinal = 1 if said.text == "first" else -1
        said.used = True
    if ordinal is None or "letter" not in acc.categories:
        return
    acc.superlative = ("letter", "min" if ordinal == 1 else "max")
    acc.ordinal = None
    for t in toks:
        if t.text in ("of", "the alphabet", "alphabet", "in the alphabet") or t.kind == "DET":
            t.used = True


def _step(toks: list[Token], k: int, acc: Acc, pronouns: bool) -> int:
    """Read the token at k (and what belongs to it); the index after it."""
    t = toks[k]
    nxt = toks[k + 1] if k + 1 < len(toks) else None
    kind = t.kind
    by = kind == "REL" and t.value in BESIDE_RELATIONS and k > 0  # 'the one left of X'
    if (by or kind in ("NEAREST", "FARTHEST")) and k + 1 < len(toks):
        ref = parse_ref(toks[k + 1 :], pronouns)
        if ref is not None:
            t.used = True
            acc.nearest = ref
            if kind == "FARTHEST" or (by and t.value != "near"):
                acc.superlative = ("far", "max") if kind == "FARTHEST" else ("side", t.value)
            return len(toks)
    bounded = _side_bounds(toks, k)
    if bounded is not None:  # 'with more than four sides', 'at least five corners'
        n, lo, hi = bounded
        return _mark(acc, k, n, toks, sides_range=(lo, hi))
    if kind == "QUANT" and nxt is not None and nxt.is_("ORDER", "sided"):
        return _mark(acc, k, 2, toks, sides=t.value)
    if (
        kind == "QUANT"
        and isinstance(t.value, int)
        and nxt is not None
        and nxt.text in _SIDES_WORDS
    ):
        return _mark(acc, k, 2, toks, sides=t.value)  # 'the block with four sides / corners'

    ahead = next((u for u in toks[k + 1 :] if u.kind not in ("DET", "AUX", "GLUE")), None)
    if (
        kind in ("NEG", "EXCEPT")
        and ahead is not None
        and ahead.kind in ("TAG", "CAT", "SYM", "COLOR")
    ):
        t.used = True
        acc.negate_next = True
        return k + 1
    if kind == "ORDER" and t.text in ("most", "fewest", "least", "more", "fewer"):
        return _superlative_sides(toks, k, acc)
    if kind == "REL" and t.value == "before" and nxt is not None and nxt.kind == "LETTER":
        return _mark(acc, k, 2, toks, letter_before=nxt.value)
    if t.text in ("after",) and nxt is not None and nxt.kind == "LETTER":
        return _mark(acc, k, 2, toks, letter_after=nxt.value)
    if kind == "REL" and t.value in ("on", "in", "out_of") and nxt is not None:
        return _location(toks, k, acc)
    return _word(t, toks, k, acc, pronouns)


_MORE = frozenset({"more", "over", "above"})
_FEWER = frozenset({"fewer", "less", "under", "below"})


def _side_bounds(toks: list[Token], k: int) -> tuple[int, int, int] | None:
    """(tokens read, low, high): 'more than four sides', 'fewer than five', 'at least five'."""
    words = [t.text for t in toks[k : k + 4]]
    if len(words) >= 4 and words[1] == "than" and (words[0] in _MORE or words[0] in _FEWER):
        lead = 2
    elif len(words) >= 3 and words[0] in ("over", "under"):
        lead = 1
    elif len(words) >= 4 and words[:2] in (["at", "least"], ["at", "most"]):
        lead = 2
    else:
        return None
    if k + lead + 1 >= len(toks):
        return None
    num, noun = toks[k + lead], toks[k + lead + 1]
    if num.kind != "QUANT" or not isinstance(num.value, int):
        return None
    if noun.text not in _SIDES_WORDS:
        return None
    n = num.value
    if words[0] in _MORE:
        return lead + 2, n + 1, 99
    if words[0] in _FEWER:
        return lead + 2, 0, n - 1
    return (lead + 2, n, 99) if words[1] == "least" else (lead + 2, 0, n)


def _mark(acc: Acc, k: int, n: int, toks: list[Token], **set_: object) -> int:
    for t in toks[k : k + n]:
        t.used = True
    for key, value in set_.items():
        setattr(acc, key, value)
    return k + n


def _superlative_sides(toks: list[Token], k: int, acc: Acc) -> int:
    """'with the most sides', 'the one with the fewest corners', 'most corners'."""
    t = toks[k]
    rest = toks[k + 1 : k + 4]
    which = next((r for r in rest if r.text in _SIDES_WORDS), None)
    if which is None and t.text not in ("most", "fewest", "least"):
        return k + 1
    t.used = True
    if which is not None:
        which.used = True
        for r in rest[: rest.index(which)]:
            if r.text in ("number of", "the number of") or r.kind == "DET":
                r.used = True
    direction = "max" if t.text in ("most", "more") else "min"
    acc.superlative = ("sides", direction)
    return k + 1


def _location(toks: list[Token], k: int, acc: Acc) -> int:
    """'on the table', 'from the desk' inside a description: where the objects lie."""
    j = k + 1
    while j < len(toks) and toks[j].kind == "DET":
        j += 1
    if j < len(toks) and toks[j].kind == "LOC" and toks[j].text in ("table", "desk", "tabletop"):
        for t in toks[k : j + 1]:
            t.used = True
        acc.location = "table"
        return j + 1
    middle = j < len(toks) and toks[j].kind == "LOC" and toks[j].text in ("middle", "center")
    if (
        middle
        and toks[k].value in ("in", "on")
        and (j + 1 == len(toks) or toks[j + 1].text != "of")
    ):
        for t in toks[k : j + 1]:  # 'the fruit in the middle': of them, left to right
            t.used = True
        acc.superlative = ("middle", "min")
        return j + 1
    from_side = toks[k].value == "out_of" and acc.ordinal is not None  # 'second from the left'
    if (
        j < len(toks)
        and toks[j].kind in ("POS", "SUP")
        and (toks[k].value in ("on", "in") or from_side)
    ):
        for t in toks[k : j + 1]:  # 'the one on the left', 'the thing on the right'
            t.used = True
        acc.superlative = toks[j].value
        return j + 1
    return k + 1


def _word(t: Token, toks: list[Token], k: int, acc: Acc, pronouns: bool) -> int:
    negate = acc.negate_next
    if t.is_("CONJ", "or", "nor") and acc.negated:
        acc.negate_next = True  # 'not red or blue', 'neither red nor blue': both negated
    elif t.kind not in ("DET", "AUX", "GLUE"):
        acc.negate_next = False
    if t.kind in READERS and t.kind not in ("DET", "QUANT"):
        acc.negated = negate
    nxt = toks[k + 1] if k + 1 < len(toks) else None
    if t.kind == "BARECOUNT":  # 'the one with four': four of what is not said (tokens.py)
        raise Unclear(f"'with {t.text}' what? Say for example 'the one with {t.text} corners'",
                      slot="")  # fmt: skip
    if t.kind == "GEN" and t.text == "one" and nxt is not None and nxt.kind in COUNTED:
        t.used = True  # 'one block', 'one red one'
        acc.count = 1
    elif t.kind in READERS:
        t.used = True
        READERS[t.kind](t, acc, negate)
    elif t.text in ("it", "them", "they", "those", "these") and pronouns:
        if t.kind in ("FILLER", "AUX"):
            t.used = True
            acc.pronoun = True
            acc.plural = t.text != "it"
    elif t.kind == "CONJ" or (t.kind == "PUNCT" and t.text == ","):
        t.used = True
    return k + 1


def _relative_glue(toks: list[Token], acc: Acc) -> None:
    """'the things you use in the bathroom': inside a description that reads a tag or a
    letter test, the relative clause's glue ('you use in the') is accounted for."""
    if not (acc.tags or acc.not_tags or acc.letter_before or acc.letter_after
            or acc.not_categories or acc.not_colors or acc.symmetric is not None
            or acc.sides is not None):  # fmt: skip
        return
    for t in toks:
        if not t.used and t.kind in ("REL", "NEG", "GLUE", "AUX", "UNSUP"):
            t.used = True
        if not t.used and t.kind == "CAT" and t.text in ("alphabet",):
            t.used = True


def nominal(t: Token) -> bool:
    """Can start or head a description."""
    return t.kind in _NOMINAL or (t.kind == "QUANT") or t.text in ("it", "them", "they")
