"""What words mean to pfea: the catalog's object phrases plus the closed classes of English a
tabletop command uses (language/words.py), each phrase with its kind and meaning.

Every entry has a kind; the parser (language/parser.py) must account for every token whose kind
is not a function word, so a word missing here is a word pfea says it does not understand.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from pfea_cli.knowledge.catalog import catalog, tag_phrases
from pfea_cli.language.words import (
    ASIDE_WORDS,
    AUX,
    CHOICE_WORDS,
    COLOR_WORDS,
    CONJUNCTIONS,
    CORRECTION,
    DETERMINERS,
    EXCEPT,
    FARTHEST,
    FILLERS,
    FUNCTION_KINDS,
    GENERIC,
    GLUE,
    HANDS_OFF,
    KEEP_WORDS,
    LOCATIONS,
    MATCH_WORDS,
    MISMATCH_WORDS,
    NEAREST,
    NEGATIONS,
    NOTHING_ELSE,
    NUMBER_WORDS,
    ORDER_WORDS,
    ORDINALS,
    POSITION_ADJ,
    QUANTIFIERS,
    QUESTION_WORDS,
    RELATIONS,
    REST,
    SEQUENCE,
    SHAPE_WORDS,
    SIZE_ADJ,
    STACK_NOUNS,
    STARTING_WITH,
    STAY_WORDS,
    SUPERLATIVES,
    SYMMETRY,
    TOGETHER_WORDS,
    TOUCH_WORDS,
    UNSUPPORTED_VERBS,
    VERBS,
)


@dataclass(frozen=True)
class Entry:
    kind: str
    """NAME, CAT, GEN, COLOR, TAG, SUP, SIZE, POS, SHAPE, NUM, QUANT, DET, VERB, REL, LOC,
    CONJ, NEG, EXCEPT, REST, FILLER, AUX, ORDER, UNSUP, QUESTION, NEAREST, LETTER."""
    value: Any = None


def _verb_forms(verb: str) -> tuple[str, ...]:
    """'put' -> 'putting'; 'place' -> 'placing', 'placed'; 'pick up' -> 'picking up', 'picked
    up': the forms 'would you mind putting ...' and 'I'd like the apple placed ...' use."""
    first, _, rest = verb.partition(" ")
    tail = f" {rest}" if rest else ""
    if first in ("put", "set", "get", "cut"):
        return (first + first[-1] + "ing" + tail,)
    if first.endswith("e") and first not in ("see",):
        return (first[:-1] + "ing" + tail, first + "d" + tail)
    if (
        len(first) >= 3
        and first[-1] in "pgtb"
        and first[-2] in "aeiou"
        and first[-3] not in "aeiou"
    ):
        return (first + first[-1] + "ing" + tail, first + first[-1] + "ed" + tail)
    if first in ("go", "goes", "take", "make", "build", "hold", "bring", "throw", "lay", "give"):
        return ()
    return (first + "ing" + tail, first + "ed" + tail)


def _plural(word: str) -> tuple[str, ...]:
    if word.endswith(("s", "x", "ch", "sh")):
        return (word + "es",)
    if word.endswith("y") and word[-2:-1] not in "aeiou":
        return (word[:-1] + "ies",)
    if word.endswith("f"):
        return (word + "s", word[:-1] + "ves")
    return (word + "s",)


def _object_phrases() -> dict[str, set[str]]:
    """Phrase -> catalog names it names (singular and plural forms)."""
    out: dict[str, set[str]] = {}
    for name, e in catalog().items():
        phrases = {e.label.lower(), name.replace("_", " "), *(a.lower() for a in e.aliases)}
        if e.letter:
            low = e.letter.lower()
            phrases |= {f"letter {low}", f"{low} block", f"block {low}", f"letter {low} block"}
            phrases.discard(low)  # bare letters: tokens.py reads them by context
        for ph in phrases:
            for form in (ph, *_plural_phrase(ph)):
                out.setdefault(form, set()).add(name)
    return out


def _plural_phrase(phrase: str) -> tuple[str, ...]:
    head, _, last = phrase.rpartition(" ")
    if " of " in phrase:  # 'bag of chips' -> 'bags of chips'
        first, _, rest = phrase.partition(" of ")
        return tuple(f"{p} of {rest}" for p in _plural(first))
    return tuple(f"{head} {p}".strip() for p in _plural(last))


_CONTAINER_HEADS = frozenset({"plate", "plates", "dish", "dishes", "bowl", "bowls"})


@lru_cache(maxsize=1)
def _head_nouns() -> dict[str, set[str]]:
    """'bar' -> the chocolate bar and the bar of soap, 'hammer' -> the hammer and the claw
    hammer, 'plate' -> every plate: what the head word of a name can mean, so 'the bar' is
    understood (and asked about when several are in view)."""
    labels = {e.label.lower() for e in catalog().values()}
    nouns = {w for words in CATEGORY_NOUNS.values() for w in words} - _CONTAINER_HEADS
    out: dict[str, set[str]] = {}
    for phrase, names in _object_phrases().items():
        words = phrase.split()
        if len(words) < 2:
            continue
        of = len(words) > 2 and words[1] == "of"
        head = words[0] if of else words[-1]
        if len(head) < 3 or head in nouns or (of and head in labels):
            continue
        out.setdefault(head, set()).update(names)
    for phrase, names in _object_phrases().items():  # 'hammer' also means the hammer itself
        if phrase in out:
            out[phrase] |= names
    return out


@lru_cache(maxsize=1)
def plural_forms() -> frozenset[str]:
    """Name phrases that are plurals ('plates', 'apples', 'bags of chips')."""
    out: set[str] = set()
    for name, e in catalog().items():
        for ph in {e.label.lower(), name.replace("_", " "), *(a.lower() for a in e.aliases)}:
            out |= set(_plural_phrase(ph)) - {ph}
    return frozenset(out)


CATEGORY_NOUNS: dict[str, tuple[str, ...]] = {
    "letter": ("letter", "letter block", "letters", "letter blocks", "alphabet block",
               "alphabet blocks", "alphabet"),
    "block": ("block", "blocks", "cube", "cubes", "shape", "shapes", "brick", "bricks"),
    "bowl": ("bowl", "bowls"),
    "fruit": ("fruit", "fruits", "piece of fruit", "pieces of fruit", "fruity things"),
    "plate": ("plate", "plates", "dish", "dishes"),
    "snack": ("snack", "snacks", "treat", "treats", "junk food"),
    "daily": ("daily-use item", "daily-use items", "daily use item", "daily use items",
              "daily item", "daily items", "everyday item", "everyday items", "everyday object",
              "everyday objects", "toiletry", "toiletries", "household item", "household items",
              "personal items", "daily use stuff"),
    "tool": ("tool", "tools", "hand tool", "hand tools"),
    "box": ("box", "boxes"),
    "stationery": ("stationery", "stationary", "office supplies", "office supply",
                   "desk item", "desk items", "office item", "office items", "desk stuff",
                   "office stuff", "school supplies"),
}  # fmt: skip


def _adder(lex: dict[str, Entry]) -> Any:
    def add(words: Any, kind: str, value: Any = None) -> None:
        for w in words:
            lex[w] = Entry(kind, value if value is not None else w)

    return add


def _function_words(lex: dict[str, Entry]) -> None:
    """Glue, fillers, negations, corrections, sequence and arrangement words."""
    add = _adder(lex)
    add(GLUE, "GLUE")
    add(AUX, "AUX")
    add(FILLERS, "FILLER")
    add(DETERMINERS, "DET")
    add(CONJUNCTIONS, "CONJ")
    add(ORDER_WORDS, "ORDER")
    add(NEGATIONS, "NEG")
    add(EXCEPT, "EXCEPT")
    add(UNSUPPORTED_VERBS, "UNSUP")
    for verb in UNSUPPORTED_VERBS:  # 'the thing for turning screws', 'what hits nails'
        first, _, rest = verb.partition(" ")
        third = first + ("es" if first.endswith(("sh", "ch", "ss", "x", "o")) else "s")
        add((*_verb_forms(verb), third + (f" {rest}" if rest else "")), "UNSUP", verb)
    add(QUESTION_WORDS, "QUESTION")
    for word, sym in SYMMETRY.items():
        lex[word] = Entry("SYM", sym)
    add(STACK_NOUNS, "STACKNOUN")
    add(STARTING_WITH, "STARTW")
    add(TOUCH_WORDS, "KEEPV")
    add(KEEP_WORDS, "KEEPW")
    add(STAY_WORDS, "KEEPV", "stay")
    add(HANDS_OFF, "KEEPV", "off")
    add(CHOICE_WORDS, "CHOICE")
    add(SEQUENCE, "SEQ")
    add(MATCH_WORDS, "MATCH")
    add(MISMATCH_WORDS, "MISMATCH")
    for phrase in CORRECTION:
        if phrase not in lex or lex[phrase].kind in ("FILLER", "AUX", "GLUE"):
            lex[phrase] = Entry("CORR", phrase)
    add(NOTHING_ELSE, "FILLER")
    add(TOGETHER_WORDS, "TOGETHER")
    add(ASIDE_WORDS, "FILLER")
    add(("color", "colors", "colored"), "COLORWORD")


def _content_words(lex: dict[str, Entry]) -> None:
    """Verbs (and their forms), adjectives, relations, quantifiers, generic nouns, categories."""
    add = _adder(lex)
    for kind, verbs in VERBS.items():
        for v in verbs:
            for form in (v, *_verb_forms(v)):
                prev = lex.get(form)
                kinds = (prev.value if prev and prev.kind == "VERB" else ()) + (kind,)
                lex[form] = Entry("VERB", kinds)
    add(("matching", "matched"), "MATCH")  # 'in its matching bowl': not the verb 'match'
    for word, (qty, direction) in {**SIZE_ADJ}.items():
        lex[word] = Entry("SIZE", (qty, direction))
    for word, pos in POSITION_ADJ.items():
        lex[word] = Entry("POS", pos)
    for word, shape in SHAPE_WORDS.items():
        lex[word] = Entry("SHAPE", shape)
    for word, rel in RELATIONS.items():
        lex[word] = Entry("REL", rel)
    add(NEAREST, "NEAREST")
    add(FARTHEST, "FARTHEST")
    for word, sup in SUPERLATIVES.items():
        lex[word] = Entry("SUP", sup)
    for word, q in QUANTIFIERS.items():
        lex[word] = Entry("QUANT", q)
    for word, n in NUMBER_WORDS.items():
        lex.setdefault(word, Entry("QUANT", n))
    for word, n in ORDINALS.items():
        lex.setdefault(word, Entry("ORD", n))
    add(LOCATIONS, "LOC")
    add(REST, "REST")
    add(GENERIC, "GEN")
    for cat, nouns in CATEGORY_NOUNS.items():
        add(nouns, "CAT", cat)


def _scene_words(lex: dict[str, Entry]) -> None:
    """Colours, tags and object names from the catalog (these win over generic readings)."""
    colors = {e.color for e in catalog().values()}
    for c in colors:
        lex[c] = Entry("COLOR", c)
        lex[c + "ish"] = Entry("COLOR", c)
        lex[c + " colored"] = Entry("COLOR", c)
    for word, c in COLOR_WORDS.items():
        lex[word] = Entry("COLOR", c)
    for phrase, tag in tag_phrases().items():
        lex[phrase] = Entry("TAG", tag)
    category_words = {w for words in CATEGORY_NOUNS.values() for w in words} - _CONTAINER_HEADS
    for phrase, names in _object_phrases().items():
        if phrase not in category_words:  # 'cubes' are the blocks, not just the square one
            lex[phrase] = Entry("NAME", frozenset(names))
    for head, names in _head_nouns().items():
        current = lex.get(head)
        if current is None or current.kind in ("NAME", "CAT", "LOC", "WORD"):
            merged = set(names) | (
                set(current.value) if current and current.kind == "NAME" else set()
            )
            lex[head] = Entry("NAME", frozenset(merged))
    for phrase, entry in list(lex.items()):
        if "-" in phrase:  # tokens.py splits hyphenated words
            lex.setdefault(phrase.replace("-", " "), entry)


@lru_cache(maxsize=1)
def lexicon() -> dict[str, Entry]:
    """Phrase -> meaning. Later tables win, so object names override generic readings."""
    lex: dict[str, Entry] = {}
    _function_words(lex)
    _content_words(lex)
    _scene_words(lex)
    for phrase in CORRECTION:
        if lex[phrase].kind in ("FILLER", "AUX", "GLUE"):
            lex[phrase] = Entry("CORR", phrase)
    lex["a"] = Entry("DET", "a")
    lex["one"] = Entry("GEN", "one")
    return lex


@lru_cache(maxsize=1)
def max_phrase_words() -> int:
    return max(len(p.split()) for p in lexicon())


def is_function(kind: str) -> bool:
    return kind in FUNCTION_KINDS
