"""Near-miss hearing: a word that is no known object but sounds or spells like exactly one
*visible* object is read as that object, and pfea says so ("I heard 'pair' — taking the pear").

Only words pfea does not know are corrected, and only towards objects in view: an absent object
the user really named stays absent ("I don't see a pear").
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from rapidfuzz.distance import Levenshtein

from pfea_cli.language.lexicon import lexicon
from pfea_cli.language.normalise import normalise
from pfea_cli.messages import Observation

STOP_WORDS = frozenset(
    "the a an and or but of to in into on onto at by for with from all every each some rest them "
    "it this that these those please put place move drop pack store set get take bring stack "
    "sort tidy organize organise clean up down away then now also only just except excluding "
    "other than its their same color colour bowl box plate dish one ones there here table "
    "desk".split()
)


EVERYDAY_THINGS = frozenset(
    "ruler rulers pencil pencils scissors phone keys key book books notebook laptop mouse "
    "keyboard glasses wallet bottle knife fork spoon glass paper remote charger headphones watch "
    "towel comb shampoo candle lamp ball toy screw screws nail nails glue calculator ring coin "
    "battery batteries folder envelope stamp dice card cards cable plug lid jar "
    "tin sock shoe hat".split()
)
"""Everyday things not in the catalog: a word for one is what the user said, not a slip for a
visible object that spells alike ('the ruler' is not the rubber)."""


@dataclass(frozen=True)
class Correction:
    heard: str
    taken: str
    """The visible object's label."""

    @property
    def note(self) -> str:
        return f"I heard '{self.heard}' — taking the {self.taken}"


def phonetic_key(word: str) -> str:
    """A small Metaphone-like key: similar-sounding English words share it ('pair' ~ 'pear')."""
    w = re.sub(r"[^a-z]", "", word.lower())
    if len(w) > 3 and w.endswith("es"):
        w = w[:-2]
    elif len(w) > 3 and w.endswith("s"):
        w = w[:-1]
    for a, b in (
        ("ph", "f"),
        ("ck", "k"),
        ("dg", "j"),
        ("gh", "g"),
        ("qu", "kw"),
        ("x", "ks"),
        ("z", "s"),
        ("q", "k"),
        ("wh", "w"),
    ):
        w = w.replace(a, b)
    w = re.sub(r"c(?=[eiy])", "s", w).replace("c", "k")
    if not w:
        return ""
    head, tail = w[0], w[1:]
    tail = re.sub(r"[aeiouyhw]", "", tail)
    key = head + tail
    return re.sub(r"(.)\1+", r"\1", key)


def _close(heard: str, word: str, key: str, max_ratio: float) -> bool:
    """Spelled alike, or sounding alike and not spelled wildly apart ('bananna' is not 'bin')."""
    d = Levenshtein.distance(heard, word)
    n = max(len(word), len(heard))
    return d <= max_ratio * n or (phonetic_key(word) == key and d <= 0.5 * n)


def _visible_words(obs: Observation) -> dict[str, str]:
    """Head word of each visible object's label/aliases -> the object's label."""
    from pfea_cli.knowledge.catalog import catalog

    out: dict[str, str] = {}
    for o in obs.objects:
        entry = catalog().get(o.name)
        phrases = [o.label, *(entry.aliases if entry else ())]
        for ph in phrases:
            for w in ph.lower().split():
                if len(w) >= 3 and w not in STOP_WORDS and w not in ("block", "bag", "bar"):
                    out.setdefault(w, o.label)
    return out


def correct(text: str, obs: Observation, max_ratio: float) -> tuple[str, list[Correction]]:
    """Replace unknown words that match exactly one visible object; return the text and notes.
    `max_ratio`: the edit distance allowed, as a share of the longer word
    ([agent] near_miss_max_ratio)."""
    known = lexicon()
    known_words = {p for p in known if " " not in p} | {
        w for p, e in known.items() if e.kind in ("NAME", "CAT") for w in p.split()
    }
    visible = _visible_words(obs)
    kept = set(normalise(text))  # 'per', 'thats': words the grammar reads in another form
    fixes: list[Correction] = []
    out = []
    for token in re.findall(r"[\w'-]+|[^\w\s]+|\s+", text):
        low = token.lower()
        said = low in STOP_WORDS or low in known_words or low not in kept or low in EVERYDAY_THINGS
        if not re.match(r"[a-z]{3,}$", low) or said:
            out.append(token)
            continue
        key = phonetic_key(low)
        # a three-letter word is one slip from too many others ('bit' is not the 'bin')
        ratio = max_ratio if len(low) > 3 else 0.0
        matched = {word: label for word, label in visible.items() if _close(low, word, key, ratio)}
        labels = set(matched.values())
        if len(labels) == 1:
            label = labels.pop()
            word = next(iter(matched))  # the word it is close to, which the grammar knows
            fixes.append(Correction(token, label))
            out.append(word)
            continue
        absent: dict[str, str] = {}  # catalog name -> its shortest one-word phrase
        for phrase, entry in known.items():
            if entry.kind == "NAME" and " " not in phrase and phonetic_key(phrase) == key:
                group = ",".join(sorted(entry.value))
                if group not in absent or len(phrase) < len(absent[group]):
                    absent[group] = phrase
        # Sounds like exactly one known object that is not in view: use its name so the planner
        # says plainly that it is not there ('I don't see a pear'), never a visible stand-in.
        out.append(min(absent.values(), key=len) if len(absent) == 1 and not labels else token)
    return "".join(out), fixes
