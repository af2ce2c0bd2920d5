"""Instruction -> Command: every content word accounted for, or an Unclear that names the words.

    tokens (tokens.py) -> sentences and clauses (clauses.py) -> one action per clause
    (place / stack / line up / keep / pick; actions.py) -> pronouns, 'the rest', 'do the same
    with', 'X too' resolved against the clauses before (here).

The invariant: a plan never drops or substitutes something the user said. A content token no
rule used is an error the user hears ("I don't understand 'zorble'").
"""

from __future__ import annotations

from pfea_cli.language import actions
from pfea_cli.language.clauses import Piece, pieces, sentences
from pfea_cli.language.context import Context
from pfea_cli.language.frames import Action, Command, Keep, Place, Ref, Unclear
from pfea_cli.language.tokens import Token, tokenize
from pfea_cli.language.words import CORRECTION

CAN_DO = "I can put things in, on or next to others, stack them, or line them up"
_CORRECTIONS = frozenset(CORRECTION)


def parse(text: str) -> Command:
    toks = tokenize(text)
    if not any(not t.function for t in toks):
        raise Unclear("I didn't catch an instruction; say for example 'put the apple on the plate'")
    ctx = Context(any_will_do=any(t.kind == "CHOICE" for t in toks))
    out: list[Action] = []
    _discourse_openers(toks)
    for sentence in _corrections_joined(sentences(toks)):
        for clause in merge(pieces(sentence)):
            out += actions.parse_clause(clause, ctx)
    out = _finish(out, ctx)
    _check_leftovers(toks)
    notes = tuple(f"I read '{t.heard}' as '{t.text}'" for t in toks if t.heard)
    return Command(tuple(out), notes=notes)


_OPENERS = frozenset({"right", "okay", "ok", "alright", "so", "well", "now", "good", "great"})


def _discourse_openers(toks: list[Token]) -> None:
    """'Right, put the apple ...': a word that opens a sentence before a comma is no content."""
    for k, t in enumerate(toks[:-1]):
        first = k == 0 or toks[k - 1].is_("PUNCT", ".", "?")
        if first and t.text in _OPENERS and toks[k + 1].is_("PUNCT", ","):
            t.used = True
            toks[k + 1].used = True


def _corrections_joined(said: list[list[Token]]) -> list[list[Token]]:
    """'Put the apple on the plate. Sorry, the pear.': a sentence that opens with a correction
    corrects the one before it."""
    out: list[list[Token]] = []
    for sentence in said:
        first = next((t for t in sentence if t.kind != "PUNCT"), None)
        if out and first is not None and (first.kind == "CORR" or first.text in _CORRECTIONS):
            out[-1] = out[-1] + [Token(",", "PUNCT", ",", -1, used=True)] + sentence
        else:
            out.append(sentence)
    return out


def merge(ps: list[Piece]) -> list[list[Token]]:
    """Join the pieces that belong to one clause (lists, exclusions, corrections, the rest of
    a stack's order); the separators a clause keeps are marked used but stay in its tokens."""
    groups: list[list[Token]] = []
    info: list[Piece] = []
    glue_next = False
    for p in ps:
        joined = groups and (glue_next or _joins(p, info[-1], groups[-1]))
        glue_next = _only_correction(p)
        if joined:
            groups[-1] += _sep_token(p) + p.tokens
            info[-1] = Piece(groups[-1], info[-1].sep)
        else:
            groups.append(list(p.tokens))
            info.append(p)
    return groups


def _sep_token(p: Piece) -> list[Token]:
    if not p.sep:
        return []
    text = {"and": "and", ",": ",", "then": "then"}[p.sep]
    kind = {"and": "CONJ", ",": "PUNCT", "then": "SEQ"}[p.sep]
    return [Token(text, kind, text, -1, used=True)]


def _first_content(p: Piece) -> Token | None:
    return next((t for t in p.tokens if not t.function or t.kind == "CHOICE"), None)


def _only_correction(p: Piece) -> bool:
    said = [t for t in p.tokens if t.kind != "PUNCT"]
    return bool(said) and all(t.text in _CORRECTIONS or t.kind == "CORR" for t in said)


def _joins(p: Piece, prev: Piece, prev_tokens: list[Token]) -> bool:
    """Does piece `p` continue the clause before it?"""
    head = _first_content(p)
    opener = next((t for t in p.tokens if t.kind != "PUNCT"), None)
    if opener is not None and (opener.kind == "CORR" or opener.text in _CORRECTIONS):
        return True  # ', sorry, I meant the sponge': corrects the clause before
    stay = any(t.kind == "KEEPV" and t.value == "stay" for t in p.tokens)
    if stay and p.sep == "and" and prev.bare and not prev.any_verb:
        return True  # 'the cup | and the banana stay where they are': one subject
    if _only_order(p):
        return True  # 'stack the letters, in alphabetical order': how, not a new command
    if p.verb is not None or any(t.kind == "KEEPV" for t in p.tokens):
        return False
    if p.any_verb:  # 'the sponge and the soap put away in the box': the subject goes on
        return prev.bare and prev.verb is None
    if head is None or head.kind in ("EXCEPT", "CHOICE", "MATCH", "MISMATCH"):
        return True
    if head.text in _CORRECTIONS or _only_correction(p):
        return True
    if head.kind == "QUANT" and head.value == "each" and len(p.content()) <= 2:
        return True  # ', two each'
    each = any(t.is_("QUANT", "each") for t in p.tokens)
    if each and not p.has_dest and prev.has_dest and len(p.content()) <= 4:
        return True  # ', two on each'
    prev_is_stack = actions.is_stack_clause(prev_tokens)
    if p.has_dest:  # 'put the apple | and the pear on the plate': the list goes on
        return not prev.has_dest
    if actions.is_between_open(prev_tokens) or prev_is_stack:
        return True
    if p.sep == "then" or actions.says_too(p.tokens):
        return False
    if _in_exception(prev_tokens) or (not p.has_dest and _in_correction(prev_tokens)):
        return True  # '... except for the banana and the apple', ', I mean the lemon and the pear'
    return not prev.has_dest or actions.is_keep_clause(prev_tokens)


def _only_order(p: Piece) -> bool:
    said = [t for t in p.tokens if t.kind not in ("PUNCT", "DET", "FILLER")]
    return any(t.kind == "ORDER" for t in said) and all(
        t.kind in ("ORDER", "REL") or t.text == "order" for t in said
    )


def _in_correction(toks: list[Token]) -> bool:
    """The clause so far ends in what a correction says instead ('..., I mean the lemon')."""
    last = next((k for k in range(len(toks) - 1, -1, -1)
                 if toks[k].kind == "CORR" or toks[k].text in _CORRECTIONS), None)  # fmt: skip
    return last is not None and not any(t.kind in ("REL", "VERB") for t in toks[last + 1 :])


def _in_exception(toks: list[Token]) -> bool:
    """The clause so far ends in an exception list ('except for the banana')."""
    last = next((k for k in range(len(toks) - 1, -1, -1) if toks[k].kind == "EXCEPT"), None)
    return last is not None and not any(t.kind in ("REL", "VERB") for t in toks[last + 1 :])


def _finish(out: list[Action], ctx: Context) -> list[Action]:
    """Mentions ('the clip and the eraser, put them in the box') that no pronoun took are an
    error; everything else is already an action."""
    for m in ctx.mentions:
        if not m.taken:
            said = m.ref.words.removeprefix("the ")
            raise Unclear(f"what should I do with the {said}? Say for example 'put the {said} in "
                          "the box'")  # fmt: skip
    if not out:
        raise Unclear(f"I don't know what to do; {CAN_DO}")
    return [a for a in out if not (isinstance(a, Keep) and not a.objects.describes_anything)]


_WITH_IT = frozenset({"with", "along with", "together with", "and", "plus", "beside", "by"})


def _check_leftovers(toks: list[Token]) -> None:
    # '... in the box with it': a thing said as a pronoun that no clause took (not the 'it' of
    # 'i'd appreciate it if ...')
    it = next((t for k, t in enumerate(toks) if t.text in ("it", "them") and not t.used
               and k and toks[k - 1].text in _WITH_IT), None)  # fmt: skip
    if it is not None:
        raise Unclear(f"Which object do you mean by '{it.text}'?", (it.text,), slot=it.text)
    left = [t for t in toks if not t.used and not t.function and t.kind not in ("NEG",)]
    left = [t for t in left if not (t.kind == "QUANT" and t.value == "only")]
    if not left:
        return
    words = tuple(t.text for t in left)
    unknown = [t.text for t in left if t.kind == "WORD"]
    said = ", ".join(f"'{w}'" for w in (unknown or words))
    if unknown:
        raise Unclear(f"I don't know the word {said}; {CAN_DO}", words)
    raise Unclear(f"I don't understand {said} in that; {CAN_DO}", words)


def objects_of(a: Action) -> Ref:
    return a.objects


def is_place(a: Action) -> bool:
    return isinstance(a, Place)
