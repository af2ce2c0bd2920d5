"""Orderings said in words: 'in alphabetical order', 'from fewest to most corners', 'by size',
'biggest first', 'from left to right'. Each reader marks the tokens it used."""

from __future__ import annotations

from pfea_cli.language.tokens import Token

_SIDES = frozenset({"sides", "side", "corners", "corner", "vertices", "edges"})
_ENDS = {
    "fewest": ("sides", "min"), "least": ("sides", "min"), "fewer": ("sides", "min"),
    "most": ("sides", "max"), "more": ("sides", "max"),
    "smallest": ("size", "min"), "littlest": ("size", "min"), "tiniest": ("size", "min"),
    "small": ("size", "min"), "biggest": ("size", "max"), "largest": ("size", "max"),
    "big": ("size", "max"), "large": ("size", "max"), "tallest": ("size", "max"),
    "shortest": ("size", "min"), "a": ("letter", "min"), "z": ("letter", "max"),
}  # fmt: skip
"""Words that can end a 'from ... to ...' range, with the key they order by."""


def _use(*toks: Token) -> None:
    for t in toks:
        t.used = True


def read_order(toks: list[Token]) -> tuple[str, str] | None:
    """('letter' | 'sides' | 'size' | 'auto', 'asc' | 'desc') or None. 'asc': the first
    (bottom of a stack, left end of a line) has the least."""
    before = [t.used for t in toks]
    found = _read_order(toks)
    if found is None:  # nothing was an order: what the readers marked is not theirs
        for t, used in zip(toks, before):
            t.used = used
    if found is not None:  # 'in alphabetical order', 'by size': the preposition goes with it
        for k, t in enumerate(toks[:-1]):
            if t.text in ("in", "by", "according to", "based on") and toks[k + 1].used:
                t.used = True
    return found


def _read_order(toks: list[Token]) -> tuple[str, str] | None:
    texts = [t.text for t in toks]
    key = _key(toks)
    if any(w in texts for w in ("alphabetical", "alphabetically", "alphabetic")):
        _use(*(t for t in toks if t.text in ("alphabetical", "alphabetically", "alphabetic")))
        return ("letter", "desc" if _reverse(toks) else "asc")
    for word, direction in (("ascending", "asc"), ("increasing", "asc"),
                            ("descending", "desc"), ("decreasing", "desc")):  # fmt: skip
        if word in texts:
            _use(toks[texts.index(word)])
            _use(*(t for t in toks if t.text == "order"))
            return (key or "auto", direction)
    found = _range(toks) or _first(toks)
    if found is not None:
        _glue(toks)
        return found
    if key is not None and _by(toks):
        return (key, "asc")
    if any(t.text in ("reverse", "reversed", "backwards") for t in toks):
        _reverse(toks)  # 'in reverse order', 'backwards': the usual order, turned round
        return ("auto", "desc")
    return None


def _glue(toks: list[Token]) -> None:
    for t in toks:
        if t.text in _GLUE:
            t.used = True


_GLUE = frozenset({"ordered by", "sorted by", "based on", "according to", "in order of",
                   "order", "number of", "the number of", "by", "in order"})  # fmt: skip


def _reverse(toks: list[Token]) -> bool:
    rev = [t for t in toks if t.text in ("reverse", "reversed", "backwards")]
    _use(*rev, *(t for t in toks if t.text == "order"))
    return bool(rev)


def _key(toks: list[Token]) -> str | None:
    """'of sides', 'by the number of corners', 'by size': what the order is by."""
    for k, t in enumerate(toks):
        if t.text in _SIDES and not (k and toks[k - 1].kind in ("QUANT", "BARECOUNT")):
            said = ("number of", "the number of", "their", "its", "the")
            _use(t, *(u for u in toks[max(0, k - 3) : k] if u.text in said))
            return "sides"
        if t.text == "size" or t.text == "height":
            _use(t)
            return "size"
    return None


def _by(toks: list[Token]) -> bool:
    by = [t for t in toks if t.text in ("by", "according to", "based on", "in order of", "of",
                                        "ordered by", "sorted by")]  # fmt: skip
    _use(*by, *(t for t in toks if t.text == "order"))
    return bool(by) or any(t.text == "order" for t in toks)


def _letter_range(toks: list[Token]) -> tuple[str, str] | None:
    """'from A to P', 'A to P': alphabetical, in the direction said."""
    for k, t in enumerate(toks[:-2]):
        b = toks[k + 2]
        if t.kind == "LETTER" and toks[k + 1].text in ("to", "up to") and b.kind == "LETTER":
            _use(t, toks[k + 1], b)
            if k > 0 and toks[k - 1].text == "from":
                _use(toks[k - 1])
            return ("letter", "asc" if str(t.value) <= str(b.value) else "desc")
    return None


def _span_range(toks: list[Token]) -> tuple[str, str] | None:
    """'from the one with the most sides to the one with the fewest': the ends are phrases."""
    texts = [t.text for t in toks]
    if "from" not in texts or "to" not in texts[texts.index("from") :]:
        return None
    f = texts.index("from")
    m = f + texts[f:].index("to")
    first = next((t for t in toks[f + 1 : m] if t.text in _ENDS), None)
    last = next((t for t in toks[m + 1 :] if t.text in _ENDS), None)
    if first is None or last is None or _ENDS[first.text][1] == _ENDS[last.text][1]:
        return None
    _use(toks[f], toks[m], first, last)
    words = ("the", "one", "ones", "with", "that", "has", "have", "at", "on", "bottom", "top")
    for t in toks[f + 1 :]:
        if t.text in words or t.text in _SIDES:
            t.used = True
    key = _key(toks) or _ENDS[first.text][0]
    return (key, "asc" if _ENDS[first.text][1] == "min" else "desc")


def _range(toks: list[Token]) -> tuple[str, str] | None:
    """'from fewest to most corners', 'smallest to biggest', 'from a to z'."""
    found = _letter_range(toks) or _span_range(toks)
    if found is not None:
        return found
    for k, t in enumerate(toks[:-2]):
        a = t if t.text in _ENDS or t.kind == "LETTER" else None
        if a is None or toks[k + 1].text not in ("to", "up to"):
            continue
        b = toks[k + 2]
        ka = _ENDS.get(a.text.lower(), ("letter", "min") if a.value == "A" else None)
        kb = _ENDS.get(b.text.lower(), ("letter", "max") if b.kind == "LETTER" else None)
        if ka is None or kb is None:
            continue
        _use(a, toks[k + 1], b)
        if k > 0 and toks[k - 1].text == "from":
            _use(toks[k - 1])
        key = ka[0] if ka[0] != "sides" or _key(toks) is None else "sides"
        key = _key(toks) or key
        return (key, "asc" if ka[1] == "min" else "desc")
    return None


def _first(toks: list[Token]) -> tuple[str, str] | None:
    """'fewest sides first', 'biggest first', 'the largest at the start'."""
    for k, t in enumerate(toks):
        if t.text != "first" or k == 0:
            continue
        for j in range(k - 1, max(-1, k - 4), -1):
            word = toks[j].text
            if word in _ENDS and word not in ("a", "z"):
                key, end = _ENDS[word]
                _use(t, toks[j])
                key = _key(toks) or key
                return (key, "asc" if end == "min" else "desc")
    return None


def read_direction(toks: list[Token]) -> str:
    """'from left to right' -> 'right' (each next one to the right), 'right to left' -> 'left';
    '' when none is said."""
    texts = [t.text for t in toks]
    for k, t in enumerate(toks):
        if t.text in ("left to right", "right to left"):
            _use(t)
            if k > 0 and texts[k - 1] == "from":
                _use(toks[k - 1])
            return "right" if t.text == "left to right" else "left"
    for k in range(len(texts) - 2):
        a, mid, b = texts[k : k + 3]
        if mid == "to" and {a, b} == {"left", "right"}:
            _use(*toks[k : k + 3])
            if k > 0 and texts[k - 1] == "from":
                _use(toks[k - 1])
            return "right" if a == "left" else "left"
    return ""
