"""Instruction text -> tokens: normalised words grouped into the longest lexicon phrases.

Each token keeps its kind and meaning from the lexicon and a `used` mark the parser sets when a
rule accounts for it; whatever content is left unused at the end is what pfea did not
understand, and it says so by name.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from rapidfuzz.distance import OSA

from pfea_cli.language.lexicon import Entry, is_function, lexicon, max_phrase_words
from pfea_cli.language.normalise import COUNTED_NOUNS, PUNCT, normalise
from pfea_cli.language.words import TOP_FIRST

SENTENCE_END = frozenset({".", "?"})
_CASED = re.compile(r"[A-Za-z0-9]+(?:'[A-Za-z]+)?|[,.!?;:—–]")


@dataclass
class Token:
    text: str
    """The normalised words this token covers ('on top of', 'red plate')."""
    kind: str
    value: Any
    index: int
    """Position in the token list."""
    used: bool = False
    heard: str = ""
    """When a typo was read as a known word: what was written."""

    @property
    def function(self) -> bool:
        return is_function(self.kind)

    def is_(self, kind: str, *values: Any) -> bool:
        return self.kind == kind and (not values or self.value in values or self.text in values)


_TYPO_KINDS = frozenset({"NAME", "CAT", "TAG", "VERB", "REL", "COLOR", "SUP", "ORDER"})


@lru_cache(maxsize=1)
def _single_words() -> dict[str, str]:
    """Content words of 5+ letters, for reading typos ('strawbery', 'tothbrush')."""
    lex = lexicon()
    return {
        w: w
        for w, e in lex.items()
        if " " not in w and len(w) >= 5 and w.isalpha() and e.kind in _TYPO_KINDS
    }


@lru_cache(maxsize=1)
def _short_words() -> frozenset[str]:
    """Content words of 3-4 letters ('put', 'box', 'blue'), for 4-letter typos."""
    lex = lexicon()
    return frozenset(
        w for w, e in lex.items() if w.isalpha() and 3 <= len(w) <= 4 and e.kind in _TYPO_KINDS
    )


def _typo(word: str) -> str | None:
    """The one known word within one edit (a swap counts as one) of an unknown word."""
    if len(word) < 4 or not word.isalpha():
        return None
    if len(word) == 4:  # 'aple', 'gren', 'bleu', 'puth': one letter dropped, swapped or added
        hits = {w for w in _single_words() if len(w) == 5 and _drops_one(w, word)}
        hits |= {w for w in _short_words() if len(w) == 4 and _swaps_two(w, word)}
        hits |= {w for w in _short_words() if len(w) == 3 and _drops_one(word, w)}
        return hits.pop() if len(hits) == 1 else None
    hits = {w for w in _single_words() if abs(len(w) - len(word)) <= 1}
    hits = {w for w in hits if OSA.distance(word, w, score_cutoff=1) <= 1}
    return hits.pop() if len(hits) == 1 else None


def _swaps_two(known: str, written: str) -> bool:
    return any(
        known[:k] + known[k + 1] + known[k] + known[k + 2 :] == written
        for k in range(len(known) - 1)
    )


def _drops_one(known: str, written: str) -> bool:
    return any(known[:k] + known[k + 1 :] == written for k in range(len(known)))


def _capital_letters(text: str) -> set[int]:
    """Word positions of a capital 'A' that is not a sentence's first word ('put A in the box')."""
    out: set[int] = set()
    start = True
    for k, w in enumerate(_CASED.findall(text.replace("-", " "))):
        if w == "A" and not start:
            out.add(k)
        start = w in (".", "!", "?", ";")
    return out


def tokenize(text: str) -> list[Token]:
    words = normalise(text)
    same = len(words) == len(_CASED.findall(text.replace("-", " ")))
    capitals = _capital_letters(text) if same else set()
    lex = lexicon()
    longest = max_phrase_words()
    out: list[Token] = []
    i = 0
    while i < len(words):
        w = words[i]
        if w in (",", ".", "?"):
            out.append(Token(w, "PUNCT", w, len(out)))
            i += 1
            continue
        if i in capitals:
            out.append(Token("a", "LETTER", "A", len(out)))
            i += 1
            continue
        for n in range(min(longest, len(words) - i), 0, -1):
            phrase = " ".join(words[i : i + n])
            entry = lex.get(phrase)
            if entry is not None and not any(p in words[i : i + n] for p in PUNCT.values()):
                out.append(Token(phrase, entry.kind, entry.value, len(out)))
                i += n
                break
        else:
            out.append(_unknown(w, len(out)))
            i += 1
    _letters(out)
    _comparative_places(out)
    _same_place(out)
    _first_as_adverb(out)
    _heard_colours(out)
    _middle_adjective(out)
    _bare_counts(out)
    out = _article_a(out)
    return out


_NOUN_KINDS = frozenset({"CAT", "NAME", "COLOR", "GEN", "SIZE", "SUP", "POS", "TAG", "SHAPE"})


def _middle_adjective(toks: list[Token]) -> None:
    """'the middle block', 'the center one': the middle one of them (agent/resolve.py)."""
    for k in range(1, len(toks) - 1):
        t = toks[k]
        if (
            t.kind == "LOC"
            and t.text in ("middle", "center")
            and toks[k - 1].kind == "DET"
            and (toks[k + 1].kind in ("NAME", "CAT", "GEN"))
        ):
            toks[k] = Token(t.text, "SUP", ("middle", "min"), t.index)


def _bare_counts(toks: list[Token]) -> None:
    """'the one with four' (and no noun after it, nor one said before: see _elided_counts):
    a count of nothing, which parsing asks about instead of reading it as 'four objects'."""
    for k in range(1, len(toks)):
        t, prev = toks[k], toks[k - 1]
        nxt = toks[k + 1] if k + 1 < len(toks) else None
        if t.kind == "QUANT" and isinstance(t.value, int) and prev.text in ("with", "has",
                                                                            "having"):  # fmt: skip
            if nxt is None or (nxt.text not in COUNTED_NOUNS and nxt.kind not in _NOUN_KINDS):
                toks[k] = Token(t.text, "BARECOUNT", t.value, t.index)


def _article_a(toks: list[Token]) -> list[Token]:
    """'put a block in a bowl': 'a' is the article, not the letter A (which is 'the a block',
    'letter A block' or a capital A)."""
    out: list[Token] = []
    lex = lexicon()
    for t in toks:
        prev = out[-1] if out else None
        if (
            t.kind == "NAME"
            and t.text == "a block"
            and not t.heard
            and (prev is None or prev.kind not in ("DET", "LETTER"))
        ):
            entry = lex["block"]
            out += [
                Token("a", "DET", "a", t.index),
                Token("block", entry.kind, entry.value, t.index),
            ]
            continue
        out.append(t)
    for k, t in enumerate(out):
        t.index = k
    return out


_HOMOPHONES = {"read": "red", "blew": "blue"}


def _heard_colours(toks: list[Token]) -> None:
    """'the read bowl', 'the blew block': a colour heard as a word that sounds the same."""
    for k in range(1, len(toks) - 1):
        t = toks[k]
        if (
            t.text in _HOMOPHONES
            and toks[k - 1].kind == "DET"
            and (toks[k + 1].kind in ("NAME", "CAT", "GEN"))
        ):
            c = _HOMOPHONES[t.text]
            toks[k] = Token(c, "COLOR", c, t.index, heard=t.text)


def _first_as_adverb(toks: list[Token]) -> None:
    """'put the apple first, then the pear', 'okay so first I want ...': 'first' says when,
    not which (it stays an ordinal before a noun: 'the first letter')."""
    for k in range(len(toks)):
        t = toks[k]
        if t.kind not in ("ORD", "ORDER") or t.text not in ("first", "last"):
            continue
        prev = toks[k - 1] if k else None
        nxt = toks[k + 1] if k + 1 < len(toks) else None
        said_when = (
            prev is not None
            and prev.kind in ("NAME", "LETTER", "CAT")
            and (nxt is None or nxt.kind in ("CONJ", "PUNCT", "THEN", "SEQ", "REL"))
        )
        opens = (prev is None or prev.kind in ("FILLER", "PUNCT", "CONJ", "SEQ")) and (
            nxt is None or nxt.kind in ("PUNCT", "VERB", "AUX", "FILLER", "DET")
        )  # 'okay so first I want ...', 'and last the green block goes ...'
        if said_when or opens:
            toks[k] = Token(t.text, "FILLER", t.text, t.index)


def _same_place(toks: list[Token]) -> None:
    """'in the same place', 'on the same one': after a relation word, 'the same' describes the
    place (the one used before), it does not repeat an action."""
    for k in range(1, len(toks)):
        t = toks[k]
        if t.kind == "VERB" and t.text in ("the same", "same") and toks[k - 1].kind == "REL":
            toks[k] = Token(t.text, "DET", "the", t.index)
            nxt = toks[k + 1] if k + 1 < len(toks) else None
            if nxt is not None and nxt.kind == "VERB" and nxt.text in ("place", "spot"):
                toks[k + 1] = Token(nxt.text, "GEN", nxt.text, nxt.index)


def _comparative_places(toks: list[Token]) -> None:
    """'move the cup closer to the plate': with no other place in its clause, 'closer to' is
    where it goes ('the block closer to the box' picks one when a place follows)."""
    for k, t in enumerate(toks):
        if t.kind != "NEAREST" or t.text not in ("closer to", "nearer to"):
            continue
        rest = toks[k + 1 :]
        end = next((j for j, u in enumerate(rest) if u.kind in ("CONJ", "PUNCT", "THEN")),
                   len(rest))  # fmt: skip
        if not any(u.kind == "REL" for u in rest[:end]):
            toks[k] = Token(t.text, "REL", "near", t.index)


def _unknown(word: str, index: int) -> Token:
    if len(word) == 1 and word.isalpha() and word not in ("a", "i"):
        return Token(word, "LETTER", word.upper(), index)
    fixed = _typo(word)
    if fixed is not None:
        entry: Entry = lexicon()[fixed]
        return Token(fixed, entry.kind, entry.value, index, heard=word)
    return Token(word, "WORD", word, index)


_AS_ORDERED = frozenset({"in that order", "in this order", TOP_FIRST})
_ARRANGEMENT_NOUNS = frozenset({"stack", "pile", "tower", "row", "line", "heap", "column"})
_LETTER_NEIGHBOURS = frozenset({"REL", "PUNCT", "CONJ", "EXCEPT", "VERB", "QUESTION", "SEQ"})


def _letters(tokens: list[Token]) -> None:
    """'the a', 'on the a', 'A and H': an 'a' that cannot be an article is the letter A."""
    for k, t in enumerate(tokens):
        if t.text != "a" or t.kind != "DET":
            continue
        before = tokens[k - 1] if k else None
        after = tokens[k + 1] if k + 1 < len(tokens) else None
        after_the = before is not None and before.is_("DET", "the")
        ends = after is None or after.kind in _LETTER_NEIGHBOURS or after.text in ("on top",)
        if after is not None and after.text in _ARRANGEMENT_NOUNS:
            continue  # 'in a stack', 'into a row': a verb that is also the noun after 'a'
        listed = any(u is not None and u.kind == "LETTER" for u in (before, after))  # 'a f h'
        ends = ends or (after is not None and after.text in _AS_ORDERED)  # 'p h f a in that order'
        if after_the or listed or (ends and before is not None and before.kind != "VERB"):
            tokens[k] = Token("a", "LETTER", "A", k)


def find_nouns(text: str) -> list[tuple[str, str, str]]:
    """The object phrases of `text`, in order: ('name', catalog name, words), ('category',
    category, words) or ('all', '', words) -- for the no-planner baseline's one-pass reading."""
    out: list[tuple[str, str, str]] = []
    for t in tokenize(text):
        if t.kind == "NAME":
            out.append(("name", sorted(t.value)[0], t.text))
        elif t.kind == "CAT":
            out.append(("category", t.value, t.text))
        elif t.kind == "GEN" and t.text != "one":
            out.append(("all", "", t.text))
    return out
