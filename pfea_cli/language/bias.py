"""Scene-aware ASR biasing: the words a command in front of this scene is likely to use.

The vocabulary is built from the labels of what the camera sees (`handler.hints()`): the objects'
head words, their categories and colours, the containers, and the command verbs. Whisper gets it
as its initial prompt ("On the table: apple, banana, pear, plate. Put, place, stack ...") and as
hotwords; SenseVoice, which takes no prompt, gets its transcript corrected against the object
words instead (only towards objects in view: 'pair' becomes 'pear' only when a pear is visible).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

from pfea_cli.language.near_miss import STOP_WORDS, edit_distance, phonetic_key

VERBS = ("put", "place", "stack", "move", "pick up", "sort", "organize", "store", "pack")
"""Command verbs the rules brain understands, most common first (the prompt's second sentence)."""
_GENERIC = {"block", "bag", "bar", "item", "object", "thing"}
_CONTAINER_WORDS = {"bowl", "box", "plate", "dish"}
_MAX_RATIO = 0.34
"""Post-correction: edit distance allowed, as a share of the longer word (near_miss's default)."""


@dataclass(frozen=True)
class Vocabulary:
    labels: tuple[str, ...]
    """Visible objects' labels, as hints() gave them ('red plate', 'pear')."""
    words: tuple[str, ...]
    """Object head words ('plate', 'pear'): what post-correction may correct towards."""
    categories: tuple[str, ...]
    colours: tuple[str, ...]
    containers: tuple[str, ...]

    @classmethod
    def from_labels(cls, labels: Sequence[str]) -> Vocabulary:
        from pfea_cli.knowledge.catalog import catalog

        by_label = {e.label.lower(): e for e in catalog().values()}
        labels = tuple(dict.fromkeys(lab.strip() for lab in labels if lab.strip()))
        words: dict[str, None] = {}
        cats: dict[str, None] = {}
        colours: dict[str, None] = {}
        containers: dict[str, None] = {}
        for label in labels:
            entry = by_label.get(label.lower())
            for w in re.findall(r"[a-z]+", label.lower()):
                function_word = w in STOP_WORDS and w not in _CONTAINER_WORDS
                if len(w) >= 3 and not function_word and w not in _GENERIC:
                    words.setdefault(w)
            if entry is None:
                continue
            if entry.category not in ("daily", "stationery"):
                cats.setdefault(entry.category)
            if entry.color and entry.color not in ("", "none", "mixed"):
                colours.setdefault(entry.color)
            if entry.container:
                containers.setdefault(entry.label)
        return cls(labels, tuple(words), tuple(cats), tuple(colours), tuple(containers))

    def __bool__(self) -> bool:
        return bool(self.labels)


def plural(word: str) -> str:
    if word.endswith(("s", "x", "ch", "sh")):
        return word + "es"
    if word.endswith("y") and word[-2:-1] not in "aeiou":
        return word[:-1] + "ies"
    return word + "s"


def whisper_prompt(vocab: Vocabulary) -> str:
    """Whisper's initial prompt: reads like the text before a command, so the decoder expects
    these words ("On the table: apple, pear, red plate. Fruits, plates. Red, yellow. Put, ...")."""
    if not vocab:
        return ""
    parts = [f"On the table: {', '.join(vocab.labels)}."]
    groups = [plural(c) for c in vocab.categories]
    for group in (groups, list(vocab.colours)):
        if group:
            parts.append(", ".join(group).capitalize() + ".")
    parts.append(", ".join(VERBS).capitalize() + ".")
    return " ".join(parts)


def hotwords(vocab: Vocabulary) -> str:
    """faster-whisper's hotwords: the object words alone (short, so they stay in the prompt)."""
    return " ".join(vocab.words)


def _close(heard: str, word: str) -> bool:
    d = edit_distance(heard, word)
    n = max(len(word), len(heard))
    return d <= _MAX_RATIO * n or (phonetic_key(heard) == phonetic_key(word) and d <= 0.5 * n)


def _protected() -> frozenset[str]:
    """Words never corrected: function words, and every word the rules brain knows (an absent
    object the user named must stay absent: 'I don't see a pear')."""
    from pfea_cli.language.grammar import vocabulary

    known = {w for phrase in vocabulary() for w in phrase.split()}
    return frozenset(STOP_WORDS | known | {w for v in VERBS for w in v.split()})


def post_correct(text: str, vocab: Vocabulary) -> tuple[str, list[tuple[str, str]]]:
    """Replace each unknown word that sounds or spells like exactly one visible object word;
    the corrected text and the (heard, taken) pairs."""
    if not vocab.words:
        return text, []
    protected = _protected()
    fixes: list[tuple[str, str]] = []
    out = []
    for token in re.findall(r"[A-Za-z']+|[^A-Za-z']+", text):
        low = token.lower()
        if len(low) < 3 or low in protected or not low.isalpha():
            out.append(token)
            continue
        hits = {w for w in vocab.words if _close(low, w)}
        if len(hits) == 1:
            taken = hits.pop()
            fixes.append((token, taken))
            out.append(taken.capitalize() if token[:1].isupper() else taken)
        else:
            out.append(token)
    return "".join(out), fixes
