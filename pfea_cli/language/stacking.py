"""Stacks, lines and colour matching in words: 'stack the blocks from fewest to most corners',
'build a tower with the hexagon at the bottom, then the pentagon ...', 'line the letters up from
left to right', 'the bowl of the same colour'."""

from __future__ import annotations

from pfea_cli.language.clauses import dest_index
from pfea_cli.language.frames import LineUp, Place, Ref, Stack, Unclear
from pfea_cli.language.keeping import copy_tokens
from pfea_cli.language.orders import read_direction, read_order
from pfea_cli.language.phrases import parse_ref
from pfea_cli.language.tokens import Token
from pfea_cli.language.words import TABLE_WORDS, TOP_FIRST

_STACK_TEXT = frozenset({"stack", "stack up", "pile up", "pile", "tower", "stacking", "piling"})
_LINE_TEXT = frozenset({"line up", "line", "lay out", "put in a row", "row up"})
_ENDS = frozenset({"bottom", "top", "base", "foundation"})
_AS_LISTED = frozenset({"in that order", "in this order", "in the order i said",
                        "in the order i named them", "in that sequence",
                        TOP_FIRST})  # fmt: skip


def _use(toks: list[Token]) -> None:
    for t in toks:
        t.used = True


_STACK_NOUN_TEXT = frozenset({"tower", "stack", "pile", "column", "heap", "pyramid"})


_STACK_ADJ = frozenset({"little", "small", "big", "tall", "high", "neat", "nice", "single"})


def _stack_noun(toks: list[Token], k: int) -> bool:
    """'a tower', 'a stack of three blocks', 'a little tower' (the noun, after an article)."""
    t = toks[k]
    if t.kind == "STACKNOUN":
        return True
    j = k - 1
    while j >= 0 and toks[j].text in _STACK_ADJ:
        j -= 1
    return t.text in _STACK_NOUN_TEXT and j >= 0 and toks[j].kind == "DET"


def _into_stack(toks: list[Token]) -> int | None:
    """Where 'into one pile', 'in a stack', 'into a tower' starts: the arrangement said as a
    place, not an object to put things in."""
    for k, t in enumerate(toks[:-2]):
        nxt, noun = toks[k + 1], toks[k + 2]
        article = nxt.kind == "DET" or nxt.text in ("one", "a single", "single")
        if t.kind == "REL" and t.value in ("in", "on") and article and noun.text in _PILES:
            return k
    return None


_PILES = frozenset({"stack", "pile", "tower", "heap", "column"})


def is_stack_verb(verb: Token, toks: list[Token]) -> bool:
    if _into_stack(toks) is not None:
        return True  # 'put the letters in a stack', 'stack the blocks into one pile'
    if "stack" not in verb.value:
        return False
    return verb.text in _STACK_TEXT or any(_stack_noun(toks, k) for k in range(len(toks)))


def is_line_verb(verb: Token, toks: list[Token]) -> bool:
    if verb.text in _LINE_TEXT or _ordered_where_they_are(verb, toks):
        return True
    if any(t.kind == "TOGETHER" and t.text not in ("on top of each other",) for t in toks):
        return True
    has_dir = (any(t.text == "left" for t in toks) and any(t.text == "right" for t in toks)) or any(
        t.text in ("left to right", "right to left") for t in toks
    )
    return "line" in verb.value and has_dir


_PLACE_NOUNS = frozenset({"NAME", "CAT", "COLOR", "LETTER", "GEN"})


def _ordered_where_they_are(verb: Token, toks: list[Token]) -> bool:
    """'put the letters in alphabetical order', 'order the blocks by number of corners': an
    order and no place to put them (a row on the table)."""
    if "place" not in verb.value and "line" not in verb.value:
        return False
    if not any(t.kind == "ORDER" for t in toks[toks.index(verb) + 1 :]):
        return False
    for k, t in enumerate(toks):
        if t.kind == "REL":
            j = k + 1
            while j < len(toks) and toks[j].kind == "DET":
                j += 1
            if j < len(toks) and toks[j].kind not in ("ORDER", "PUNCT", "CONJ"):
                return False  # 'on the plate in order of size', 'on top of the four-sided one'
    return True


def parse_stack(toks: list[Token], verb: Token | None, previous: Ref | None) -> Stack | Place:
    """'stack X [on B] [order]', 'make a tower of X with Y at the bottom', 'stack X on Y'."""
    order = read_order(toks)
    down = [t for t in toks if t.text == TOP_FIRST]
    if order is not None and down:  # 'alphabetically from top to bottom': A on top
        _use(down)
        order = (order[0], "desc" if order[1] == "asc" else "asc")
    _use([t for t in toks if t.kind == "TOGETHER" or t.kind == "STACKNOUN"])
    _use([t for t in toks if t.text in ("up", "so", "so that", "each other", "on top")])
    body = toks[toks.index(verb) + 1 :] if verb is not None else toks
    at = _into_stack(body)
    if at is not None:
        _use(body[at : at + 3])
        body = body[:at] + body[at + 3 :]
    body = _drop_material(body)
    first, body = _starting_with(body)
    said_at = {id(t): k for k, t in enumerate(body)}
    said_end = next((k for k, t in enumerate(body) if t.text in _ENDS), -1)
    ends, body = _ends(body)
    if first is not None:
        ends.setdefault("bottom", first)
    seq = _sequence([t for t in body if said_at.get(id(t), len(said_at)) > said_end], ends)
    di = dest_index(body)
    base_toks = body[di + 1 :] if di is not None else []
    obj_toks = body[:di] if di is not None else body
    objects = parse_ref(obj_toks) if obj_toks else None
    if objects is not None and objects.pronoun:
        if previous is None and not objects.plural:  # 'stack it on the square', nothing said
            # before: not all of them ('stack them' points at what is on the table)
            raise Unclear(f"Which object do you mean by '{objects.words}'?", slot=objects.words)
        objects = previous
    said = [t for t in toks if t.text in _AS_LISTED]
    if said and objects is not None and len(objects.names) >= 2 and not seq:
        _use(said)  # 'stack the hexagon, the pentagon and the square, in that order'
        said_as = objects.name_words or tuple(min(g) for g in objects.names)  # letters: ids
        seq = tuple(Ref(words=w, names=(g,)) for g, w in zip(objects.names, said_as))
        seq = seq[::-1] if any(t.text == TOP_FIRST for t in said) else seq
    base = None
    if di is not None:
        body[di].used = True
        base = parse_ref(base_toks, pronouns=False)
        if base is not None and base.rest and not base.categories:
            base = None  # 'stack every block on top of the others': on each other
    ranked = any(r.superlative is not None for r in ends.values())  # 'the biggest at the bottom'
    if objects is None and not seq and "bottom" in ends and "top" in ends and not ranked:
        seq = (ends["bottom"], ends["top"])  # 'a tower with the bar at the bottom, X on top'
    if objects is None and not seq:
        objects = Ref(words="blocks", categories=("block", "letter"), plural=True)
    if objects is not None and not objects.plural and base is not None and not seq:
        return Place(objects, "on", (base,), text=" ".join(t.text for t in toks))
    return Stack(objects or Ref(words="", generic=True, plural=True), base, order, seq,
                 ends.get("bottom"), ends.get("top"), objects.count if objects else None,
                 " ".join(t.text for t in toks))  # fmt: skip


def _starting_with(body: list[Token]) -> tuple[Ref | None, list[Token]]:
    """'stack them starting with the one with most corners': that one at the bottom."""
    k = next((k for k, t in enumerate(body) if t.kind == "STARTW"), None)
    if k is None:
        return _named_first(body)
    end = next((j for j in range(k + 1, len(body)) if body[j].kind in ("CONJ", "PUNCT")),
               len(body))  # fmt: skip
    ref = parse_ref(body[k + 1 : end])
    if ref is None:
        return None, body
    _use(body[k:end])
    return ref, body[:k] + body[end:]


def _named_first(body: list[Token]) -> tuple[Ref | None, list[Token]]:
    """'stack the blocks on the plate, hexagon first': the one named first is the bottom."""
    for k, t in enumerate(body):
        if t.text != "first" or k == 0 or body[k - 1].kind not in ("NAME", "LETTER", "CAT"):
            continue
        start = k - 1
        while start > 0 and body[start - 1].kind in ("DET", "NAME", "LETTER", "CAT", "COLOR"):
            start -= 1
        if (
            start > 0
            and body[start - 1].kind not in ("PUNCT", "CONJ")
            and (body[start - 1].text != "with")
        ):
            continue  # 'stack the hexagon first' (the whole clause): not this
        ref = parse_ref(body[start:k])
        if ref is None or ref.plural:
            continue
        _use(body[start : k + 1])
        if start > 0:
            body[start - 1].used = True
        return ref, body[: max(0, start - 1)] + body[k + 1 :]
    return None, body


def _drop_material(body: list[Token]) -> list[Token]:
    """'a tower out of all four letters', 'a stack of three blocks', 'a pile with the cubes'."""
    for k, t in enumerate(body):
        if _stack_noun(body, k):
            t.used = True
            rest = body[k + 1 :]
            while rest and (rest[0].text in ("of", "out of", "with", "from", "using", "made of")
                            or rest[0].kind == "DET"):  # fmt: skip
                rest[0].used = True
                rest = rest[1:]
            before = [u for u in body[:k] if u.kind != "DET" and u.text not in _STACK_ADJ]
            _use([u for u in body[:k] if u.text in _STACK_ADJ])
            return before + rest
    return body


def _ends(body: list[Token]) -> tuple[dict[str, Ref], list[Token]]:
    """'X at the bottom', 'with the a on top', 'so the one with the fewest sides is on top':
    the description right before 'bottom'/'top'; those tokens leave the body."""
    ends: dict[str, Ref] = {}
    out = list(body)
    for k, t in enumerate(body):
        if t.text not in _ENDS or t.used:
            continue
        j = k - 1
        while j >= 0 and (
            body[j].kind in ("REL", "DET", "AUX", "FILLER") or body[j].text in ("is", "as")
        ):
            j -= 1  # 'X at the bottom', 'with X as the base'
        start = _shortest_description(body, j)
        if start is None:
            continue
        while start > 0 and body[j].text in ("one", "ones") and _modifies(body[start - 1]):
            start -= 1  # 'with the red one on top': 'red one', not 'one'
        while start > 0 and body[start - 1].kind in ("DET", "QUANT", "SUP"):
            start -= 1  # 'so the earliest letter is on top': 'earliest' too
        span = body[start : j + 1]
        ref = parse_ref(span)
        if ref is None:
            continue
        start -= 1
        _use(body[j + 1 : k + 1])
        ends["bottom" if t.text in ("bottom", "base", "foundation") else "top"] = ref
        out = [u for u in out if u not in span and u not in body[j + 1 : k + 1]]
        if start >= 0 and body[start].text in ("with", "so", "so that"):
            body[start].used = True
            out = [u for u in out if u is not body[start]]
    return ends, out


def _shortest_description(body: list[Token], j: int) -> int | None:
    """Start of the shortest run ending at j that describes something ('red' in 'the blocks
    red at the bottom'; 'the one with the fewest sides' in 'so the one with ... is on top')."""
    for start in range(j, -1, -1):
        if _boundary(body[start]):
            return None
        span = copy_tokens(body[start : j + 1])
        ref = parse_ref(span)
        if ref is not None and not (ref.superlative is None and _opens_superlative(body, start)):
            return start
    return None


def _modifies(t: Token) -> bool:
    return t.kind in ("COLOR", "SUP", "SIZE", "SHAPE", "LETTER") and not t.used


def _opens_superlative(body: list[Token], start: int) -> bool:
    """'... with the fewest sides': a shorter span would cut the description in half."""
    return any(t.text in ("most", "fewest", "least") for t in body[max(0, start - 3) : start])


def _boundary(t: Token) -> bool:
    return t.text in ("with", "so", "so that", "then", ",", "and") or t.kind in ("SEQ", "VERB")


def _sequence(body: list[Token], ends: dict[str, Ref]) -> tuple[Ref, ...]:
    """'... the hexagon at the bottom, then the pentagon, then the square, and the triangle on
    top' / 'red at the bottom then green then blue': the bottom-to-top order as said (`body`:
    what follows the first end said, so 'the square the pentagon and the hexagon with the
    square on top' is a list of objects, not layers)."""
    if not ends:
        return ()
    parts: list[list[Token]] = [[]]
    for t in body:
        if t.kind in ("SEQ",) or t.text in ("then", ",", "and"):
            parts.append([])
        elif t.kind not in ("VERB",) and not t.used:
            parts[-1].append(t)
    parts = parts[1:]  # before the first 'then': the objects, not a layer
    middle = [parse_ref(p) for p in parts if p and parse_ref(copy_tokens(p)) is not None]
    refs = [_layer(r) for r in middle if r is not None]
    if not refs:
        return ()
    for p in parts:
        _use(p)
    _use([t for t in body if t.kind == "SEQ" or t.text in ("then", ",", "and")])
    seq = ([ends["bottom"]] if "bottom" in ends else []) + refs
    seq += [ends["top"]] if "top" in ends else []
    return tuple(seq)


def _layer(ref: Ref) -> Ref:
    """'..., blue in the middle, red on top': 'in the middle' is the layer's place in the
    tower, not which blue thing."""
    middle = ref.superlative is not None and ref.superlative[0] == "middle"
    return ref.with_(superlative=None) if middle else ref


def parse_line(
    toks: list[Token], verb: Token, previous: Ref | None, place_before: Ref | None = None
) -> LineUp:
    """'line the letters up from left to right in alphabetical order', 'put the F and the P
    next to each other', 'line up the tools in front of the box'."""
    direction = read_direction(toks)
    order = read_order(toks)
    for k, t in enumerate(toks):
        if t.kind == "TOGETHER":
            _use([t] + [u for u in toks[max(0, k - 2) : k] if u.kind in ("REL", "DET")])
    _use([t for t in toks if t.text in ("up", "out")])
    body = [t for t in toks[toks.index(verb) + 1 :] if not t.used]
    di = dest_index(body)
    reference = None
    relation = ""
    if di is not None:
        body[di].used = True
        relation = body[di].value
        where = [t for t in body[di + 1 :] if t.kind not in ("DET", "FILLER")]
        if where and all(t.text in TABLE_WORDS for t in where):
            _use(body[di + 1 :])  # 'line up the tools on the desk': the row is on the table
            relation = ""
        else:
            reference = parse_ref(body[di + 1 :], pronouns=False)
            if reference is None and [t.text for t in body[di + 1 :]] in (["it"], ["them"]):
                # 'put the toothbrush in the box and line the snacks up in front of it'
                reference = place_before or previous
                _use(body[di + 1 :])
            if reference is None:
                raise Unclear(f"{relation.replace('_', ' ')} what? Say for example 'line up the "
                              "blocks in front of the box'")  # fmt: skip
        body = body[:di]
    objects = parse_ref(body)
    if objects is not None and objects.pronoun:
        objects = previous
    if objects is None:
        raise Unclear("line up what? Say for example 'line up the blocks'")
    return LineUp(objects, order, direction, reference, relation,
                  " ".join(t.text for t in toks))  # fmt: skip


def read_match(dest: list[Token], ref: Ref) -> Ref:
    """'the bowl of the same colour', 'a bowl that doesn't match its colour', 'bowls so that
    none of them ends up in its own colour': pair objects with containers by colour."""
    kinds = {t.kind for t in dest} | {"MATCH" for t in dest if "same" in t.text.split()}
    if kinds & {"MISMATCH"} and any("match" in t.text or "color" in t.text or t.text == "wrong"
                                    for t in dest):  # fmt: skip
        kinds.add("COLORWORD")  # 'bowls that don't match', 'a differently coloured bowl'
    texts = [t.text for t in dest]
    by_colour = any(a in ("by", "according to") and b in ("color", "colors")
                    for a, b in zip(texts, texts[1:]))  # fmt: skip
    matching = any(t.text in ("matching", "corresponding", "their own", "its own") for t in dest)
    if by_colour or (matching and "MISMATCH" not in kinds):
        kinds |= {"COLORWORD", "MATCH"}  # 'into the bowls by colour', 'in their matching bowls'
    if "COLORWORD" not in kinds or not kinds & {"MATCH", "MISMATCH"}:
        return ref
    negated = any(t.kind == "NEG" or t.text in ("none", "no") for t in dest) or _but_its_own(dest)
    mismatch = ("MISMATCH" in kinds) != negated
    for t in dest:
        if not t.used and t.kind not in ("NAME", "CAT", "COLOR"):
            t.used = True
    return ref.with_(match="different_color" if mismatch else "same_color")


def _but_its_own(dest: list[Token]) -> bool:
    """'any bowl except the one of its colour': the match is what is excepted."""
    at = next((k for k, t in enumerate(dest) if t.kind == "EXCEPT"), None)
    if at is None or any(t.kind == "MATCH" for t in dest[:at]):
        return False  # 'its matching bowl except the blue one': the exception is an object
    return any(t.kind in ("MATCH", "COLORWORD") for t in dest[at + 1 :])
