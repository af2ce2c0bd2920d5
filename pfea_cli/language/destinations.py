"""Where objects go: the relation word and the words after it ('in the box', 'on each plate',
'between the stapler and the box', 'on the left' of nothing at all), read into a Place."""

from __future__ import annotations

from pfea_cli.knowledge.catalog import catalog
from pfea_cli.language import keeping, stacking
from pfea_cli.language.context import Context, use
from pfea_cli.language.frames import Action, Pick, Place, Ref, Unclear
from pfea_cli.language.phrases import parse_ref
from pfea_cli.language.pronouns import meant
from pfea_cli.language.tokens import Token
from pfea_cli.language.words import BESIDE_RELATIONS, DOABLE_RELATIONS, TABLE_WORDS

_RELATION_WORDS = {"under": "under", "above": "on top of", "against": "against",
                   "away_from": "away from", "before": "before"}  # fmt: skip


def side_of_table(toks: list[Token]) -> str:
    """'on the left', 'on the right side', 'to the left' at the end of a clause with no
    destination: a side of the table, which pfea cannot aim at without a reference."""
    content = [t for t in toks if not t.function]
    tail = content[-2:] if content and content[-1].text == "side" else content[-1:]
    if tail and tail[0].kind == "POS" and tail[0].text in ("left", "right", "front", "back"):
        for t in toks[toks.index(tail[0]) - 2 :]:
            t.used = True
        return tail[0].text
    return ""


_LOCS = frozenset({"side", "edge", "corner", "middle", "center", "centre"})


def destination(objects: Ref, rel: Token, dest: list[Token], ctx: Context) -> Action:
    """Where `objects` go: `rel` and the tokens after it."""
    relation = rel.value
    if ctx.verb_kind == "split" and relation in ("above", "on", "in"):
        relation = "between"  # 'spread the fruits over the two plates'
    text = " ".join(t.text for t in dest)
    if relation not in DOABLE_RELATIONS and relation != "out_of":
        use(dest)
        words = _RELATION_WORDS.get(relation, rel.text)
        raise Unclear(f"I can't put things {words} something; {_can_do()}", (rel.text,))
    per_dest, spread, dest = _distribution(dest, objects)
    loc = next((t for t in dest if t.kind == "LOC"), None)
    named = any(t.kind in ("CAT", "NAME") for t in dest[: dest.index(loc)]) if loc else False
    if loc is not None and loc.text in _LOCS and not named:  # ('the bowl in the middle': one)
        pos = next((t.text for t in dest if t.kind == "POS"), "")
        use(dest)  # 'on the right side', 'in the middle': of the table, with nothing to aim at
        where = f"{pos.capitalize()} of what?" if pos else f"The {loc.text} of what?"
        raise Unclear(f"{where} Say for example 'next to the plate'", slot="")
    if loc is not None and loc.text in TABLE_WORDS and ctx.verb_kind in ("tidy", "pick"):
        use(dest)  # 'organize the tools on the desk': where they are, not where they go
        if ctx.verb_kind == "pick":
            return Pick(objects.with_(location="table"), text)
        return Place(objects.with_(location="table"), "in", (), tidy=True, text=text)
    if loc is not None and parse_ref(keeping.copy_tokens(dest)) is None:
        use(dest)
        return Place(objects, relation, (), location=loc.text, text=text)
    apart = [t for t in dest if t.text in ("different", "separate", "two different")]
    if apart:  # 'put the lemon and the strawberry on different plates'
        use(apart)
        spread = True
        per_dest = per_dest or 1
    refs = _earlier_place(dest, ctx) or _dest_refs(
        dest, relation, ctx, objects, top="top" in rel.text
    )
    moved = [r for r in refs if r.exclude and not _among_places(r)]  # 'every letter in the box
    # except H': the exception is of the objects
    if moved:
        objects = objects.with_(
            exclude=objects.exclude + tuple(x for r in moved for x in r.exclude)
        )
        objects = meant(objects, ctx)  # 'put everything in the box except it'
        refs = tuple(r.with_(exclude=()) for r in refs)
    if relation == "between" and (len(refs) == 1 and refs[0].plural or objects.plural):
        spread = True  # 'split the blocks between the plate and the box'
    return Place(objects, relation, refs, per_dest=per_dest, spread=spread, text=text)


def _among_places(r: Ref) -> bool:
    """'in any bowl except the green one', 'in a bowl other than the red bowl': the exception is
    one of the places (a thing of the destination's kind, or 'the X one' after 'any'/'a')."""
    kinds = set(r.categories)
    names = {n for group in r.names for n in group}
    if not (kinds or names):
        return False
    loose = not r.definite or r.quantity == "any"

    def of_this_kind(x: Ref) -> bool:
        if x.names:
            return all(group <= names for group in x.names)
        if x.categories:
            return set(x.categories) <= kinds
        return loose  # 'the green one'

    return all(of_this_kind(x) for x in r.exclude)


def _can_do() -> str:
    return "I can put them in, on, next to, left or right of, in front of or behind something"


def _distribution(dest: list[Token], objects: Ref) -> tuple[int | None, bool, list[Token]]:
    """'on each plate' / ', two each' / 'one in each bowl': how many per destination."""
    per: int | None = None
    each = False
    out: list[Token] = []
    for k, t in enumerate(dest):
        if t.kind == "QUANT" and t.value == "each":
            t.used = True
            each = True
            prev = dest[k - 1] if k else None
            if prev is not None and prev.kind == "REL" and k >= 2:  # 'two on each'
                prev.used = True
                if out and out[-1] is prev:
                    out.pop()
                prev = dest[k - 2]
            if prev is not None and prev.kind == "QUANT" and isinstance(prev.value, int):
                per = prev.value
                prev.used = True
                if out and out[-1] is prev:
                    out.pop()
            elif objects.quantity in ("half", "some"):
                per = None  # 'half the fruit on each plate': shared out evenly
            else:
                per = objects.count or 1
            continue
        out.append(t)
    return per, each, out


_SAME = frozenset({"the same", "same", "that", "this"})
_SIDES = frozenset({"left_of", "right_of", "in_front_of", "behind"})
_PLACE_WORDS = frozenset({"one", "place", "spot", "the same", "same"})


def _earlier_place(dest: list[Token], ctx: Context) -> tuple[Ref, ...]:
    """'... and the orange on the same one / in the same place / on that plate too': where
    the clause before put things (its category, when one is said, must fit)."""
    words = [t for t in dest if t.kind not in ("FILLER",)]
    if not ctx.dest or not words or words[0].text not in _SAME:
        return ()
    rest = words[1:]
    if len(rest) > 1 or (not rest and words[0].text in ("that", "this")):
        return ()  # 'on top of that': the object just put there (pile_top)
    if rest and rest[0].text not in _PLACE_WORDS:
        said = parse_ref(keeping.copy_tokens(rest), pronouns=False)
        before = {n for r in ctx.dest for n in r.named()}
        if said is None or not before or not before <= {n for n in said.named()}:
            return ()
    use(dest)
    return ctx.dest


def _dest_refs(
    dest: list[Token], relation: str, ctx: Context, objects: Ref, top: bool = False
) -> tuple[Ref, ...]:
    if not [t for t in dest if not t.function] or all(
        t.text in ("it", "there", "them") or t.function for t in dest
    ):
        use(dest)
        if any(t.text in ("it", "that", "this") for t in dest) and pile_top(ctx, relation, top):
            return pile_top(ctx, relation, top)
        if not ctx.dest and objects.nearest is not None and objects.nearest.describes_anything:
            return (objects.nearest,)  # 'move the block nearest the green bowl into it'
        if not ctx.dest:
            raise Unclear("put it where? Name the place, e.g. 'in the box'")
        chain = ctx.objects is not None and not ctx.objects.plural and ctx.objects.named()
        if relation in _SIDES and relation == ctx.relation and chain and ctx.objects is not None:
            # 'the eraser to the left of the marker and the clip to the left of that': a row,
            # so 'that' is the eraser (two things cannot both be just left of the marker)
            return (ctx.objects,)
        _it_by(ctx, relation)
        return ctx.dest
    if relation == "between":
        two = _between_pair(dest)
        if two:
            return two
    ref = parse_ref(dest, pronouns=False)
    if ref is None:
        raise Unclear(f"I don't see where '{' '.join(t.text for t in dest)}' is")
    ref = stacking.read_match(dest, ref)
    if relation == "between":
        return ref.alternatives or _split_between(ref)
    return (ref,)


def _between_pair(dest: list[Token]) -> tuple[Ref, ...]:
    """'between the stapler and the box', 'between the red plate and the bowl': the two
    descriptions either side of the 'and', each read on its own."""
    cuts = [k for k, t in enumerate(dest) if t.is_("CONJ", "and")]
    if len(cuts) != 1:
        return ()
    k = cuts[0]
    first = parse_ref(keeping.copy_tokens(dest[:k]), pronouns=False)
    second = parse_ref(keeping.copy_tokens(dest[k + 1 :]), pronouns=False)
    if first is None or second is None or first.plural or second.plural:
        return ()
    first, second = parse_ref(dest[:k], pronouns=False), parse_ref(dest[k + 1 :], pronouns=False)
    assert first is not None and second is not None
    dest[k].used = True
    return (first, second)


def place_of_it(ctx: Context) -> tuple[Ref, ...]:
    """'..., then the banana on it': the place the clause before put things (asked when 'it'
    could be the thing put there, too)."""
    _it_by(ctx, "on")
    return ctx.dest[:1]


def _it_by(ctx: Context, relation: str) -> None:
    """'put the marker next to the eraser and then put the clip on it': 'it' is the marker or
    the eraser (after 'on the plate' or 'in the box' it is the place; 'left of the plate and
    the apple right of it', a row, is the plate too); ask which."""
    said, where = ctx.objects, ctx.dest
    if relation in _BY or ctx.relation not in _BY or said is None or said.plural:
        return
    if not said.named() or not where or not all(r.named() and not r.plural for r in where):
        return
    others = " or ".join(r.words for r in where)
    raise Unclear(f"Which do you mean by 'it': {said.words} or {others}?", slot="it")


_BY = BESIDE_RELATIONS | {"between"}


def pile_top(ctx: Context, relation: str, top: bool = False) -> tuple[Ref, ...]:
    """'put the pentagon on the hexagon, then the square on it / on top of that': after one
    object was put on another that holds nothing (a block, a letter), 'it' is the one just put
    there, the top of the pile. After 'on the plate' it stays the plate. 'On top of it' after
    a block put in the box is that block."""
    last = ctx.objects
    if relation != "on" or last is None or last.plural or not ctx.dest:
        return ()
    entries = catalog()
    if top and ctx.relation == "in":
        moved = last.named()
        if moved and all(n in entries and entries[n].supports for n in moved):
            return (last,)
        return ()
    if ctx.relation != "on":
        return ()
    under = {n for r in ctx.dest for n in r.named()}
    if not under or any(n in entries and (entries[n].container or entries[n].fixture)
                        for n in under):  # fmt: skip
        return ()
    return (last,)


def _split_between(ref: Ref) -> tuple[Ref, ...]:
    """'between the stapler and the box' -> the stapler, the box."""
    if len(ref.names) >= 2 and not ref.categories:
        return tuple(Ref(words=ref.words, names=(n,)) for n in ref.names)
    return (ref,)
