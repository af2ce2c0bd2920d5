"""Two readings that rewrite or constrain a clause: leave-alone ('don't touch the cup', 'leave
the rest where they are') and self-corrections ('put the soap in the box, sorry, I meant the
sponge' / '..., no, on the hexagon')."""

from __future__ import annotations

from pfea_cli.language.clauses import dest_index
from pfea_cli.language.frames import Keep, Ref, Unclear
from pfea_cli.language.phrases import parse_ref
from pfea_cli.language.tokens import Token
from pfea_cli.language.words import CORRECTION, KEEP_VERBS, TABLE_WORDS


def _use(toks: list[Token]) -> None:
    for t in toks:
        t.used = True


def negated_keep(toks: list[Token]) -> Keep | None:
    """'don't touch the cup', 'do not move the blocks', 'never put the gum in the box'."""
    for k, t in enumerate(toks[:-1]):
        negation = t.kind == "NEG" and t.text not in ("no", "not", "nothing", "none")
        if not negation and t.text != "without":
            continue
        kinds = ("VERB", "WORD", "KEEPV")
        verb = next((u for u in toks[k + 1 : k + 3] if u.kind in kinds), None)
        if verb is None or not (verb.text in KEEP_VERBS or verb.kind == "VERB"):
            continue
        rest = toks[toks.index(verb) + 1 :]
        di = dest_index(rest)
        ref = parse_ref(rest[:di] if di is not None else rest)
        if ref is None:
            return None
        _use([t, verb])
        if di is not None:
            _use(rest[di:])  # 'don't put the gum in the box': it stays where it is
        return Keep(ref, " ".join(u.text for u in toks), negated=_negated_place(verb, rest, di))
    return None


def _negated_place(verb: Token, rest: list[Token], di: int | None) -> tuple[str, Ref] | None:
    """'do not put the banana on the plate': the move that was not wanted (relation, where),
    for a following 'just the other fruits'."""
    if verb.kind != "VERB" or di is None:
        return None
    where = parse_ref(copy_tokens(rest[di + 1 :]), pronouns=False)
    return None if where is None else (str(rest[di].value), where)


def stays(toks: list[Token]) -> Keep | None:
    """'the pear stays put', 'the cup should stay where it is' (the object before the word),
    'keep your hands off the pear', 'avoid the cup' (the object after it)."""
    at = next((k for k, t in enumerate(toks) if t.kind == "KEEPV" and t.value in ("stay", "off")),
              None)  # fmt: skip
    if at is None or any(t.kind == "VERB" for t in toks[:at]):
        return None
    word = toks[at]
    said = toks[:at] if word.value == "stay" else toks[at + 1 :]
    if said and said[0].is_("EXCEPT", "but"):  # '..., but the pear stays where it is'
        said[0].used = True
        said = said[1:]
    ref = parse_ref([t for t in said if t.kind != "AUX"])
    if ref is None:
        return None
    _use([word] + [t for t in toks if t.kind in ("KEEPW", "REL", "LOC", "DET", "FILLER", "AUX")
                   and not t.used])  # fmt: skip
    return Keep(ref, " ".join(t.text for t in toks))


def but_stays(toks: list[Token]) -> int | None:
    """Where '..., but the pear stays where it is' starts inside one clause with a verb."""
    for k, t in enumerate(toks):
        said = any(u.kind in ("VERB", "NAME", "CAT", "LETTER") for u in toks[:k])
        if k and t.is_("EXCEPT", "but") and said:  # '..., and the pliers too but X stays'
            rest = toks[k + 1 :]
            if not any(u.kind == "VERB" for u in rest) and stays(copy_tokens(toks[k:])):
                return k
    return None


def keeps(toks: list[Token]) -> bool:
    """'leave X', 'leave X alone / where it is / on the table', not 'leave X on the plate'."""
    di = dest_index(toks)
    if di is None:
        return True
    after = [t for t in toks[di + 1 :] if t.kind not in ("DET",)]
    return bool(after) and (after[0].text in TABLE_WORDS or after[0].text in ("it", "there"))


def keep(toks: list[Token], verb: Token) -> Keep:
    rest = toks[toks.index(verb) + 1 :]
    stop = next((k for k, t in enumerate(rest) if t.kind in ("KEEPW", "REL")), len(rest))
    ref = parse_ref(rest[:stop])
    if ref is None:
        raise Unclear("leave what where it is? Say for example 'leave the cup where it is'")
    _use([t for t in rest[stop:] if t.kind in ("KEEPW", "REL", "LOC", "DET", "FILLER")])
    return Keep(ref, " ".join(t.text for t in toks))


def corrected(toks: list[Token]) -> list[Token]:
    """'put the soap in the box, sorry, I meant the sponge' / '..., no, on the hexagon':
    what follows the correction replaces the object or the destination it matches."""
    marks = [k for k, t in enumerate(toks) if t.text in CORRECTION and k > 0]
    if not marks:
        return toks
    k = marks[0]
    j = k
    while j < len(toks) and (toks[j].text in CORRECTION or toks[j].kind == "PUNCT"):
        j += 1
    left, right = toks[:k], toks[j:]
    if right and any(t.kind == "VERB" for t in right) and any(t.kind == "VERB" for t in left):
        # '... in the box, actually put it on the plate': the whole clause is said again
        _use(toks[:j])
        return _with_antecedent(left, right)
    if not right or parse_ref(copy_tokens(right)) is None and right[0].kind != "REL":
        return toks
    _use(toks[k:j])
    di = dest_index(left)
    if right[0].kind == "REL":
        out = (left[:di] if di is not None else left) + right
    elif di is not None and _container_words(right):
        out = left[: di + 1] + right
    else:
        verb = next((n for n, t in enumerate(left) if t.kind == "VERB"), -1)
        tail = left[di:] if di is not None else []
        out = left[: verb + 1] + right + tail
    _use([t for t in left if t not in out])
    return out


def _with_antecedent(left: list[Token], right: list[Token]) -> list[Token]:
    """The corrected clause, its 'it' / 'them' standing for the first clause's objects."""
    pronoun = next((t for t in right if t.text in ("it", "them") and not t.used), None)
    if pronoun is None:
        return right
    verb = next((n for n, t in enumerate(left) if t.kind == "VERB"), -1)
    di = dest_index(left)
    objects = left[verb + 1 : di] if di is not None else left[verb + 1 :]
    k = right.index(pronoun)
    pronoun.used = True
    return right[:k] + copy_tokens(objects) + right[k + 1 :]


def copy_tokens(toks: list[Token]) -> list[Token]:
    return [Token(t.text, t.kind, t.value, t.index) for t in toks]


def _container_words(toks: list[Token]) -> bool:
    from pfea_cli.knowledge.catalog import catalog

    for t in toks:
        if t.kind == "NAME":
            return all(catalog()[n].container for n in t.value)
        if t.kind == "CAT":
            return t.value in ("bowl", "plate", "box")
    return False
