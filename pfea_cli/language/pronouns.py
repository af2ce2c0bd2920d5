"""What 'it', 'them' and 'that one' stand for: the objects of an earlier clause or mention, the
exception just said, or a question when 'it' could be either of two things."""

from __future__ import annotations

from pfea_cli.language.context import Context
from pfea_cli.language.frames import Place, Ref, Unclear
from pfea_cli.language.tokens import Token
from pfea_cli.language.words import BESIDE_RELATIONS


def kept_back(last: Ref | None, toks: list[Token], there: bool = False) -> Ref | None:
    """What 'them' / 'it' in a leave-alone after an exception means: the exception. Of what
    was just moved, 'but leave it alone' takes the move back (ask); 'and leave it (there)'
    is where it was put (`there`: the pronoun stays unread, nothing more to do)."""
    if last is not None and not last.exclude and any(t.text in _UNDO for t in toks):
        it = "them where they are" if last.plural or len(last.names) > 1 else "it where it is"
        raise Unclear(f"Should I move {last.words}, or leave {it}?", slot="it")
    if last is None or not last.exclude:
        return None if there else last
    if len(last.exclude) == 1:
        return last.exclude[0]  # 'every block but the blue one, leave that one alone'
    return Ref(words="them", names=tuple(n for x in last.exclude for n in x.names),
               categories=tuple(c for x in last.exclude for c in x.categories),
               plural=True)  # fmt: skip


_UNDO = frozenset({"but", "out", "alone"})


def meant(ref: Ref, ctx: Context) -> Ref:
    """`ref` with its pronouns read: 'it', 'one of them' (one of what was said), 'everything
    except it'."""
    if any(x.pronoun for x in ref.exclude):
        ref = ref.with_(exclude=tuple(antecedent(x, ctx) if x.pronoun else x for x in ref.exclude))
    if not ref.pronoun:
        return ref
    said = antecedent(ref, ctx)
    if ref.count is not None and said.count is None:  # 'take X and Y and put one of them ...'
        said = said.with_(count=ref.count, plural=ref.count > 1)
    return said


def antecedent(ref: Ref, ctx: Context) -> Ref:
    for m in reversed(ctx.mentions):
        if not m.taken:
            m.taken = True
            return _one_meant(ref, m.ref, ctx)
    if ctx.objects is None:
        raise Unclear("Which object do you mean by 'it'?", slot="it")
    said = ctx.objects
    if ref.plural and not said.plural:
        return _with_reference(said, ctx)
    if not ref.plural and said.plural and len(said.exclude) == 1 and not said.exclude[0].plural:
        return said.exclude[0]  # 'all the blocks except the green one, and put it in the bowl'
    return _one_meant(ref, said, ctx)


def one_of_fronted(said: Ref, ctx: Context) -> Ref:
    """'the stapler and the clip, put it in the box': 'it' of the things said before the verb."""
    return _one_meant(Ref(words="it", pronoun=True), said, ctx)


def _with_reference(said: Ref, ctx: Context) -> Ref:
    """'put the eraser next to the marker and then put them in the box': 'them' of one thing
    is it and the thing it was put by (or on)."""
    last = ctx.last
    if not isinstance(last, Place) or last.objects is not said or said.plural:
        return said
    if last.relation not in _BY or not last.dest or not all(d.names for d in last.dest):
        return said
    refs = (said, *last.dest)
    return Ref(
        words=" and ".join(r.words for r in refs),
        names=tuple(n for r in refs for n in r.names),
        name_words=tuple(w for r in refs for w in r.name_words),
        plural=True,
        definite=True,
    )


_BY = BESIDE_RELATIONS | {"on", "between"}


def _one_meant(ref: Ref, said: Ref, ctx: Context) -> Ref:
    """'take the stapler and the tape and put it in the box': 'it' of two things said by name
    (or of 'the clip or the eraser') is one of them or both; ask which."""
    if (
        ref.plural
        or not (len(said.names) > 1 or said.alternatives)
        or said.choice
        or ctx.any_will_do
    ):
        return said
    if said.alternatives:
        both = " or ".join(a.words for a in said.alternatives)
        raise Unclear(f"Which one do you mean: {both}?", slot="it")
    both = " and ".join(f"the {w}" for w in said.name_words) if said.name_words else said.words
    raise Unclear(f"Do you mean {both} together, or just one of them?", slot="it")
