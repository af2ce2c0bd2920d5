"""What 'it', 'them' and 'that one' stand for: the objects of an earlier clause or mention, the
exception just said, or a question when 'it' could be either of two things."""

from __future__ import annotations

from pfea_cli.language.context import Context
from pfea_cli.language.frames import Ref, Unclear


def kept_back(last: Ref | None) -> Ref | None:
    """What 'them' / 'it' in a leave-alone after an exception means: the exception."""
    if last is None or not last.exclude:
        return last
    if len(last.exclude) == 1:
        return last.exclude[0]  # 'every block but the blue one, leave that one alone'
    return Ref(words="them", names=tuple(n for x in last.exclude for n in x.names),
               categories=tuple(c for x in last.exclude for c in x.categories),
               plural=True)  # fmt: skip


def antecedent(ref: Ref, ctx: Context) -> Ref:
    for m in reversed(ctx.mentions):
        if not m.taken:
            m.taken = True
            return _one_meant(ref, m.ref, ctx)
    if ctx.objects is None:
        raise Unclear("Which object do you mean by 'it'?", slot="it")
    said = ctx.objects
    if not ref.plural and said.plural and len(said.exclude) == 1 and not said.exclude[0].plural:
        return said.exclude[0]  # 'all the blocks except the green one, and put it in the bowl'
    return _one_meant(ref, said, ctx)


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
