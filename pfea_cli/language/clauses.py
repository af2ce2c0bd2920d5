"""Splitting an instruction into clauses: sentences, then 'and' / ',' / 'then' where the next
part carries its own verb or destination ('put the apple on the plate and the pear in the box'),
but not inside a list ('the apple, the orange and the pear on the plate')."""

from __future__ import annotations

from dataclasses import dataclass, field

from pfea_cli.language.tokens import SENTENCE_END, Token
from pfea_cli.language.words import BESIDE_RELATIONS

_GERUND_KEEP = frozenset({"touching", "moving", "disturbing", "bumping", "knocking"})
_DEST_HEADS = frozenset({"NAME", "CAT", "GEN", "COLOR", "LOC", "LETTER", "REST"})
_DEST_ADJECTIVES = frozenset(
    {"MATCH", "MISMATCH", "COLOR", "SIZE", "SUP", "POS", "SHAPE", "TAG", "COLORWORD"}
)
"""Words before a destination's noun ('their matching bowls', 'the big red plate')."""


@dataclass
class Piece:
    tokens: list[Token]
    sep: str = ""
    """What came before it: '' (start), '.', ',', 'and', 'then'."""
    after_sentence: bool = False
    sub: list[Piece] = field(default_factory=list)

    def content(self) -> list[Token]:
        return [t for t in self.tokens if not t.function]

    @property
    def verb(self) -> Token | None:
        """The verb the piece starts with (after fillers, 'but', 'please', a negation)."""
        for t in self.tokens:
            if t.kind in ("VERB", "UNSUP", "QUESTION"):
                return t
            if not t.function and t.kind not in ("NEG", "CORR") and t.text != "but":
                return None
        return None

    @property
    def any_verb(self) -> bool:
        """A verb anywhere: 'everything goes into the box' is a clause of its own."""
        return any(t.kind == "VERB" for t in self.tokens)

    @property
    def has_dest(self) -> bool:
        ends_in_it = bool(self.tokens) and self.tokens[-1].text in IN_IT  # '... in it'
        return ends_in_it or dest_index(self.tokens) is not None

    @property
    def bare(self) -> bool:
        return self.verb is None and not self.has_dest


IN_IT = frozenset({"in it", "on it", "in them", "on them", "into it", "onto it"})
"""A destination said as a pronoun ('the fruit nearest the plate on it')."""


def _per_each(toks: list[Token], k: int) -> bool:
    """'..., two on each' / 'one in each': a count per destination, not a destination."""
    prev = toks[k - 1] if k else None
    nxt = toks[k + 1] if k + 1 < len(toks) else None
    rest = [u for u in toks[k + 2 :] if not u.function]
    return bool(
        prev is not None and prev.kind == "QUANT" and isinstance(prev.value, int)
        and nxt is not None and nxt.is_("QUANT", "each") and len(rest) <= 1
        and all(u.kind in ("CAT", "GEN", "NAME") for u in rest)
    )  # fmt: skip


def _only_place(rest: list[Token]) -> bool:
    """'the middle', 'the corner': where among others (not the floor or the fridge)."""
    wheres = ("middle", "center", "centre", "corner")
    return bool(rest) and all(u.kind in ("DET", "LOC") for u in rest) and rest[-1].text in wheres


def dest_index(toks: list[Token]) -> int | None:
    """Index of the relation that opens the destination: the last spatial relation followed by
    something that can be a destination ('in the box', 'on it', 'next to the cup')."""
    for k in range(len(toks) - 1, -1, -1):
        t = toks[k]
        if t.kind != "REL" or _per_each(toks, k):
            continue
        if toks[-1].text in IN_IT and t.value in BESIDE_RELATIONS and k > 0:
            return None  # 'put the fruit right next to the plate on it': a description
        if k > 0 and toks[k - 1].kind in ("NAME", "CAT") and _only_place(toks[k + 1 :]):
            continue  # 'in the bowl in the middle': which bowl, not where in it
        after = [
            u
            for u in toks[k + 1 :]
            if not u.function or u.text in ("it", "them", "there", "that") or u.kind == "CORR"
        ]
        if not after:
            if t.value == "in" and k > 0:  # 'put the wrench in too': in what was said before
                return k
            continue
        head = next(
            (u for u in after if u.kind not in _DEST_ADJECTIVES and "same" not in u.text.split()),
            after[0],
        )
        if head.kind in _DEST_HEADS:
            return k
        if head.kind in ("QUANT", "SUP", "SIZE", "POS") and any(
            u.kind in _DEST_HEADS for u in after[after.index(head) + 1 :]
        ):  # 'on the left plate' - but 'on the left' alone is no object
            return k
        if head.text in ("it", "them", "there", "one", "that"):
            return k
        if (
            head.kind == "SUP" and head is after[-1] and t.value in ("in", "on")
            and head.value[0] in ("size", "height", "length", "sides")
        ):  # fmt: skip
            return k  # 'put the smallest on the biggest'
    return None


def sentences(tokens: list[Token]) -> list[list[Token]]:
    out: list[list[Token]] = [[]]
    for t in tokens:
        if t.kind == "PUNCT" and t.text in SENTENCE_END:
            t.used = True
            out.append([])
        else:
            out[-1].append(t)
    return [s for s in out if any(not t.function for t in s)]


def pieces(sentence: list[Token]) -> list[Piece]:
    """Cut at ',', 'and' and sequence words; each piece remembers what separated it."""
    out = [Piece([])]
    for k, t in enumerate(sentence):
        sep = _separator(t, sentence[k + 1] if k + 1 < len(sentence) else None)
        if not sep and _run_on(sentence, k, out[-1].tokens):
            out.append(Piece([t], "and"))  # 'grab the spanner put it in the box'
            continue
        if sep == "without" and out[-1].tokens:  # the word stays: it is the negation
            out.append(Piece([t], "and"))
        elif sep and out[-1].tokens:
            t.used = True
            out.append(Piece([], sep))
        elif sep:
            t.used = True
            out[-1].sep = out[-1].sep or sep
        else:
            out[-1].tokens.append(t)
    return [
        p for p in out if any((not t.function or t.kind == "CORR") and not t.used for t in p.tokens)
    ]


_NOUNS = frozenset({"NAME", "CAT", "LETTER"})
_OBJECT_START = frozenset({"DET", "NAME", "CAT", "LETTER", "QUANT"})


def _run_on(sentence: list[Token], k: int, piece: list[Token]) -> bool:
    """A second command verb right after the first one's object, with no 'and' between
    ('grab the spanner put it in the box')."""
    t = sentence[k]
    if t.kind != "VERB" or k == 0 or k + 1 >= len(sentence):
        return False
    prev, nxt = sentence[k - 1], sentence[k + 1]
    opens = nxt.kind in _OBJECT_START or nxt.text in ("it", "them", "that", "those")
    return prev.kind in _NOUNS and opens and any(u.kind == "VERB" for u in piece)


def _separator(t: Token, nxt: Token | None = None) -> str:
    if t.kind == "PUNCT" and t.text == ",":
        return ","
    if t.text == "but" and nxt is not None and nxt.kind in ("VERB", "NEG", "FILLER"):
        return "and"  # '... in the box but leave the A where it is'
    if t.text == "without" and nxt is not None and nxt.text in _GERUND_KEEP:
        return "without"  # '... on the plate without touching the cup'
    if t.kind == "CONJ" and t.text == "and":
        return "and"
    if t.kind == "SEQ":
        return "then"
    return ""
