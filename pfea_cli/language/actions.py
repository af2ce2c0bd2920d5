"""One clause -> actions: what verb, which objects, where to ('put X in Y', 'X goes in Y',
'don't touch X', 'do the same with Y', 'pick up X' ... 'put it in Y'). Stacks and lines are read
in language/stacking.py."""

from __future__ import annotations

from dataclasses import replace

from pfea_cli.language import keeping, refusals, stacking
from pfea_cli.language.clauses import IN_IT, dest_index
from pfea_cli.language.context import Context, Mention, use
from pfea_cli.language.destinations import destination, pile_top, place_of_it, side_of_table
from pfea_cli.language.frames import Action, Keep, LineUp, Pick, Place, Ref, Stack, Unclear
from pfea_cli.language.orders import read_order
from pfea_cli.language.phrases import parse_ref
from pfea_cli.language.pronouns import kept_back, meant, one_of_fronted
from pfea_cli.language.tokens import Token
from pfea_cli.language.words import BESIDE_RELATIONS, TABLE_WORDS

_TIDY = frozenset({"tidy", "tidy up", "tidy away", "put away", "clean up", "clear", "clear up",
                   "get rid of", "throw away", "throw out", "clear away", "put aside",
                   "organize", "sort", "sort out", "pack", "pack away", "store", "stow",
                   "collect", "gather"})  # fmt: skip
_SUBJECT_VERBS = frozenset({"goes", "go", "belongs", "belong"})
_REPEAT = frozenset({"do the same", "the same", "same", "same goes", "same thing", "likewise"})
_TOO = frozenset({"too", "as well", "also", "again"})
_PILED = frozenset({"on top of each other", "on top of one another", "one on top of the other",
                    "one on top of another", "on each other", "on top of the others",
                    "on top of the other ones"})  # fmt: skip
"""'put the blocks on top of each other': a stack, whatever the verb."""


def is_stack_clause(toks: list[Token]) -> bool:
    verb = next((t for t in toks if t.kind == "VERB"), None)
    return verb is not None and stacking.is_stack_verb(verb, toks)


def is_between_open(toks: list[Token]) -> bool:
    """'between the plate' (its 'and the box' still to come)."""
    rels = [t for t in toks if t.kind == "REL"]
    return (
        bool(rels)
        and rels[-1].value == "between"
        and not any(t.kind == "CONJ" for t in toks[toks.index(rels[-1]) :])
    )


def is_keep_clause(toks: list[Token]) -> bool:
    verb = next((t for t in toks if t.kind == "VERB"), None)
    return verb is not None and verb.text in ("leave", "keep") and dest_index(toks) is None


def says_too(toks: list[Token]) -> bool:
    return any(t.text in _TOO for t in toks) or _repeat_marker(toks) is not None


def _repeat_marker(toks: list[Token]) -> int | None:
    """'do the same with', 'same for', 'the same goes for', 'likewise', 'so does'."""
    for k, t in enumerate(toks):
        nxt = toks[k + 1].text if k + 1 < len(toks) else ""
        prev = toks[k - 1].text if k else ""
        if t.text in ("do the same", "same goes", "likewise"):
            return k
        if t.text in ("the same", "same", "same thing") and (
            nxt in ("with", "for", "to", "goes") or prev in ("do", "and", "then") or k == 0
        ):
            return k
        if t.text == "so" and nxt in ("does", "do"):
            return k
    return None


def parse_clause(toks: list[Token], ctx: Context) -> list[Action]:
    lead = next((t for t in toks if not t.function), None)
    if lead is not None and lead.text == "but" and any(t.kind == "VERB" for t in toks):
        lead.used = True  # '..., but leave the cup where it is'
    if lead is not None and lead.text in _FIRST and lead is toks[0] and len(toks) > 1:
        if toks[1].kind in ("DET", "NAME", "CAT", "VERB", "LETTER", "COLOR"):
            lead.used = True  # 'first the banana on the plate, then ...'
    toks = keeping.corrected(toks)
    refusals.non_command(toks)
    chain = _on_chain(toks)
    if chain is not None:  # 'put the triangle on top of the square on top of the hexagon'
        return parse_clause(chain[0], ctx) + parse_clause(chain[1], ctx)
    but = keeping.but_stays(toks)
    if but is not None:  # 'put the banana on the plate but the pear remains where it is'
        return parse_clause(toks[:but], ctx) + parse_clause(toks[but:], ctx)
    keep = keeping.negated_keep(toks) or keeping.stays(toks)
    if keep is not None:
        if keep.objects.pronoun:  # 'everything except the blocks, don't touch them'
            said = kept_back(ctx.objects, toks)
            if said is None:
                raise Unclear("Which objects do you mean by 'them'?", slot="them")
            keep = Keep(said, keep.text, keep.negated)
        return _done(ctx, keep)
    verb = next((t for t in toks if t.kind == "VERB"), None)
    rep = _repeat_marker(toks)
    if rep is not None and (verb is None or toks.index(verb) >= rep or "repeat" in verb.value):
        return _repeat(toks, rep, ctx)
    if verb is None:
        return _verbless(toks, ctx)
    verb.used = True
    if verb.text in ("leave", "keep") and keeping.keeps(toks):
        kept = keeping.keep(toks, verb)
        if kept.objects.pronoun and ctx.objects is not None:  # '... but the blue one, leave
            kept = Keep(kept_back(ctx.objects, toks, True) or kept.objects, kept.text)  # that'
        return _done(ctx, kept)
    if stacking.is_stack_verb(verb, toks) or any(t.text in _PILED for t in toks):
        return _done(ctx, stacking.parse_stack(toks, verb, ctx.objects))
    if stacking.is_line_verb(verb, toks):
        return _done(ctx, stacking.parse_line(toks, verb, ctx.objects, (ctx.dest or (None,))[0]))
    place = _place(toks, verb, ctx)
    if isinstance(place, Place) and place.dest:
        order = read_order(toks)  # 'put the letters in the box in alphabetical order'
        if order is not None:
            place = replace(place, order=order)
    return _done(ctx, place)


def _on_chain(toks: list[Token]) -> tuple[list[Token], list[Token]] | None:
    """'put X on (top of) Y on (top of) Z': Y on Z first, then X on Y (both clauses keep the
    verb). None unless the clause is exactly verb, X, on, Y, on, Z."""
    verb = next((k for k, t in enumerate(toks) if t.kind == "VERB"), None)
    ons = [k for k, t in enumerate(toks) if t.kind == "REL" and t.value == "on"]
    if verb is None or len(ons) != 2 or not verb < ons[0] < ons[1]:
        return None
    first, middle, last = toks[verb + 1 : ons[0]], toks[ons[0] + 1 : ons[1]], toks[ons[1] + 1 :]
    parts = [keeping.copy_tokens(p) for p in (first, middle, last)]
    named = all(any(t.kind in ("NAME", "CAT", "LETTER") for t in p) for p in parts)
    if not named or any(t.kind in ("PUNCT", "CONJ", "QUANT") for p in parts for t in p):
        return None  # 'on the plate on the left' is one place; ', two on each plate'
    refs = [parse_ref(p, pronouns=False) for p in parts]
    if any(r is None for r in refs) or refs[1] is None or refs[1].plural:
        return None
    v, on1, on2 = toks[verb], toks[ons[0]], toks[ons[1]]
    use([v, on1, on2, *first, *middle, *last])
    lower = keeping.copy_tokens([v, *middle, on2, *last])
    upper = keeping.copy_tokens([v, *first, on1, *middle])
    return lower, upper


def _done(ctx: Context, action: Action) -> list[Action]:
    ctx.last = action
    if isinstance(action, Keep) and action.negated is not None:
        ctx.relation, where = action.negated  # 'don't put X on the plate, put the pear there'
        ctx.dest = (where,)
    if not isinstance(action, Keep):
        ctx.objects = action.objects
    if isinstance(action, Place):
        ctx.dest, ctx.relation, ctx.verb_kind = action.dest or ctx.dest, action.relation, "place"
    elif isinstance(action, Stack):
        ctx.verb_kind = "stack"
        ctx.dest = (action.base,) if action.base else ctx.dest
    elif isinstance(action, Pick):
        ctx.verb_kind = ctx.verb_kind or "place"
    return [action]


def _repeat(toks: list[Token], at: int, ctx: Context) -> list[Action]:
    """'then do the same with the banana', 'so does the wrench', 'same for the blue one'."""
    if ctx.last is None:
        raise Unclear("do the same as what? Say the whole instruction")
    use(toks[: at + 1] + [t for t in toks if t.text in ("does", "do", "with", "for", "to")])
    ref = parse_ref([t for t in toks[at + 1 :] if not t.used])
    if ref is None:
        raise Unclear("do the same with what?")
    return _done(ctx, _with_objects(ctx.last, ref))


def _with_objects(action: Action, ref: Ref) -> Action:
    if isinstance(action, Keep):
        return Keep(ref, action.text)
    if isinstance(action, Place):
        return replace(action, objects=ref, dest=_analogous_dest(action, ref))
    return replace(action, objects=ref)


def _colors_of(ref: Ref) -> set[str]:
    from pfea_cli.knowledge.catalog import catalog

    out = set(ref.colors)
    for group in ref.names:
        colours = {catalog()[n].color for n in group if n in catalog()}
        if len(colours) == 1:
            out |= colours
    return out


def _analogous_dest(action: Place, ref: Ref) -> tuple[Ref, ...]:
    """'put the green block in the green bowl, then do the same for the blue one': the same
    kind of move, so the colour the object and its destination shared changes in both."""
    from pfea_cli.language.lexicon import lexicon

    if len(action.dest) != 1 or not ref.colors or ref.names:
        return action.dest
    dest = action.dest[0]
    shared = _colors_of(action.objects) & _colors_of(dest)
    if not shared or not dest.name_words:
        return action.dest
    head = dest.name_words[-1].split()[-1]
    entry = lexicon().get(head)
    if entry is None or entry.kind != "NAME":
        return action.dest
    new = Ref(words=f"the {ref.colors[0]} {head}", names=(entry.value,), name_words=(head,),
              colors=ref.colors)  # fmt: skip
    return (new,)


def _verbless(toks: list[Token], ctx: Context) -> list[Action]:
    """'and the blocks in the box', 'then the cookie', 'the hammer goes in the box' (the verb
    after its subject is read in _place), or a bare mention ('the clip and the eraser, ...')."""
    refusals.unknown_verb(toks)
    di = dest_index(toks)
    if di is not None or (toks and toks[-1].text in IN_IT):  # '..., and the triangle on it'
        if ctx.verb_kind == "stack":
            return _done(ctx, stacking.parse_stack(toks, None, ctx.objects))
        return _done(ctx, _place(toks, None, ctx))
    ref = parse_ref(toks)
    if ref is None:
        return []
    if isinstance(ctx.last, Keep) and ctx.last.negated is not None:
        relation, where = ctx.last.negated  # 'don't put the banana on the plate, just the pear'
        use([t for t in toks if t.kind == "QUANT" and t.value == "only"])
        return _done(ctx, Place(ref, relation, (where,), text=" ".join(t.text for t in toks)))
    if ctx.last is not None and not isinstance(ctx.last, Keep):
        use([t for t in toks if t.text in _TOO])  # 'X on the hexagon, then the square': a pile
        top = pile_top(ctx, "on") if isinstance(ctx.last, Place) else ()
        return _done(ctx, Place(ref, "on", top) if top else _with_objects(ctx.last, ref))
    ctx.mentions.append(Mention(ref))
    return []


_PARTICLES = frozenset({"out", "away", "up", "down", "back", "off"})


def _place(toks: list[Token], verb: Token | None, ctx: Context) -> Action:
    di = dest_index(toks)
    start = toks.index(verb) + 1 if verb is not None else 0
    obj_toks = toks[start:di] if di is not None else toks[start:]
    before = [t for t in toks[: max(0, start - 1)] if not t.function]
    fronted = verb is not None and before and not [t for t in obj_toks if not t.function]
    if fronted:  # 'everything except the soap goes on the white plate'
        obj_toks, it = toks[: start - 1], [t for t in obj_toks if t.text in _ONE_OF]
    while (  # 'share the fruit out between ...' (but 'the thing at the back' is a place)
        len(obj_toks) > 1 and obj_toks[-1].text in _PARTICLES and obj_toks[-2].kind != "DET"
    ):
        obj_toks[-1].used = True
        obj_toks = obj_toks[:-1]
    if verb is not None and "split" in verb.value:
        ctx.verb_kind = "split"
    elif verb is not None and verb.text in _TIDY:
        ctx.verb_kind = "tidy"
    elif verb is not None and "pick" in verb.value and "place" not in verb.value:
        ctx.verb_kind = "pick"
    elif verb is not None and verb.text in ("take", "get", "grab"):
        ctx.verb_kind = "pick"
    if verb is not None and verb.text in _TIDY and _is_table(obj_toks):
        use(obj_toks)  # 'clear the table': everything on it
        objects = Ref(words="everything", generic=True, plural=True, location="table")
        if di is None:
            return Place(objects, "in", (), tidy=True, text=" ".join(t.text for t in toks))
    else:
        ends_in_it = di is None and obj_toks and obj_toks[-1].text in IN_IT
        inside = obj_toks[-1] if ends_in_it else None
        obj_toks = obj_toks[:-1] if inside is not None else obj_toks
        obj_toks, alternatives = _alternative_dest(obj_toks, di, toks)
        objects = _objects(obj_toks, ctx, verb)
        objects = one_of_fronted(objects, ctx) if fronted and it else objects
        _not_it_too(objects, obj_toks, toks, ctx)
        if objects.alternatives and ctx.any_will_do:
            objects = objects.with_(choice=True)  # 'the apple or the pear, whichever'
        relation = "in" if inside is not None and inside.text.startswith("in") else "on"
        nearest = (objects.nearest,) if objects.nearest else ()
        anchor = pile_top(ctx, relation) or (place_of_it(ctx) if inside else ()) or nearest
        if inside is not None and anchor:  # 'put the fruit furthest from the plate on it'
            inside.used = True
            return Place(objects, relation, anchor, text=" ".join(t.text for t in toks))
        if alternatives is not None:
            return Place(objects, "in", alternatives, text=" ".join(t.text for t in toks))
    after_verb = toks[start:] if verb is not None else obj_toks[-1:]
    there = next((t for t in after_verb if t.text in ("there", "over there")), None)
    if di is None and there is not None and ctx.dest and ctx.relation:
        there.used = True  # 'don't put the banana on the plate, put the pear there'
        return Place(objects, ctx.relation, ctx.dest, text=" ".join(t.text for t in toks))
    if di is None:
        return _no_dest(objects, verb, toks)
    rel = toks[di]
    rel.used = True
    place = destination(objects, rel, toks[di + 1 :], ctx)
    if _by_colour(toks) and isinstance(place, Place) and place.dest:
        place = replace(place, dest=(place.dest[0].with_(match="same_color"),) + place.dest[1:])
    return place


_ONE_OF = frozenset({"it", "that", "this", "that one", "this one"})


def _not_it_too(objects: Ref, obj_toks: list[Token], toks: list[Token], ctx: Context) -> None:
    """'put the eraser in the box. then put it in there too': 'too' says another thing, 'it'
    the one just moved; ask which."""
    last = ctx.last
    if not isinstance(last, Place) or last.objects is not objects:
        return
    if not any(t.text == "it" for t in obj_toks):
        return
    said = objects.words.removeprefix("the ")
    if says_too(toks):
        raise Unclear(f"Which object do you mean by 'it'? I have just moved the {said}", slot="it")
    beside = last.relation in BESIDE_RELATIONS or last.relation in ("on", "between")
    one = not objects.plural or len(objects.names) == 1  # 'the pliers'
    if beside and last.dest and all(d.names for d in last.dest) and one:
        # 'put the eraser next to the marker (on the notebook) and put it in the box': moving
        # the eraser again would undo the first move, so 'it' may be the marker
        others = " or the ".join(d.words.removeprefix("the ") for d in last.dest)
        raise Unclear(f"Which do you mean by 'it': the {said} or the {others}?", slot="it")


_FIRST = frozenset({"first", "firstly", "first of all", "to start", "to begin with", "start with"})


def _by_colour(toks: list[Token]) -> bool:
    """'sort the blocks by colour into the bowls': a colour match, wherever it is said."""
    for a, b in zip(toks, toks[1:]):
        if a.text in ("by", "according to") and b.kind == "COLORWORD":
            use([a, b])
            return True
    return False


def _is_table(toks: list[Token]) -> bool:
    content = [t for t in toks if not t.function]
    return len(content) == 1 and content[0].text in TABLE_WORDS


def _alternative_dest(
    obj_toks: list[Token], di: int | None, toks: list[Token]
) -> tuple[list[Token], tuple[Ref, ...] | None]:
    """'put the apple on the plate or in the box': two destinations, either will do."""
    if di is None or not obj_toks or not obj_toks[-1].is_("CONJ", "or"):
        return obj_toks, None
    rel = next((k for k in range(len(obj_toks) - 1, -1, -1) if obj_toks[k].kind == "REL"), None)
    if rel is None:
        return obj_toks, None
    first = parse_ref(obj_toks[rel + 1 : -1], pronouns=False)
    second = parse_ref(toks[di + 1 :], pronouns=False)
    if first is None or second is None:
        return obj_toks, None
    use([obj_toks[rel], obj_toks[-1], toks[di]])
    return obj_toks[:rel], (first, second)


def _objects(obj_toks: list[Token], ctx: Context, verb: Token | None) -> Ref:
    ref = parse_ref(obj_toks)
    unknown = [t.text for t in obj_toks if t.kind == "WORD"]
    if ref is None and unknown:
        use(obj_toks)
        said = " ".join(unknown)
        raise Unclear(f"I don't know what '{said}' is; I can see and move the objects on the "
                      "table (say 'what do you see' to hear them)", tuple(unknown))  # fmt: skip
    if ref is None:
        if ctx.objects is not None and verb is None:
            return ctx.objects
        what = "it" if verb is None else f"{verb.text}"
        raise Unclear(f"what should I {what}? Say which objects, e.g. 'the apple'")
    ref = meant(ref, ctx)
    if ref.ordinal is not None and ref.generic and not ref.categories and ctx.objects:
        # 'two blocks on the plate and the third one in the box': the one left of those
        ref = ref.with_(categories=ctx.objects.categories, rest=True)
    before = ctx.objects
    if (
        ref.rest
        and not (ref.categories or ref.names or ref.tags)
        and before is not None
        and (before.count or before.quantity in ("some", "half") or ref.count)
        and (before.categories or before.tags)
    ):
        # 'two fruits on the red plate and the rest on the white one': the rest of the fruit
        ref = ref.with_(categories=before.categories, tags=before.tags)
    return ref


_FETCH = frozenset({"get", "fetch", "bring", "take", "grab", "hold", "lift", "getting"})


def _no_dest(objects: Ref, verb: Token | None, toks: list[Token]) -> Action:
    fetch = verb is not None and verb.text in _FETCH
    if verb is not None and ("pick" in verb.value or fetch) and verb.text not in _TIDY:
        return Pick(objects, " ".join(t.text for t in toks))
    side = side_of_table(toks)
    if side:  # 'put the apple on the left': of what?
        raise Unclear(f"{side.capitalize()} of what? Say for example 'to the {side} of the plate'",
                      slot="")  # fmt: skip
    tidy = verb is None or verb.text in _TIDY or any(t.text in ("away", "tidy") for t in toks)
    return Place(objects, "in", (), tidy=tidy, text=" ".join(t.text for t in toks))


def is_line(a: Action) -> bool:
    return isinstance(a, LineUp)
