"""Scene-aware ASR biasing: the words a command in front of this scene is likely to use.

The vocabulary is built from the labels of what the camera sees (`handler.hints()`): the objects'
head words, their categories and colours, the containers, and the command verbs. Whisper gets it
as its initial prompt ("On the table: apple, banana, pear, plate. Put, place, stack ...") and as
hotwords (`asr_hints`). Engines that take no prompt (SenseVoice) get nothing here: the agent's
near-miss hearing (language/near_miss.py) corrects every transcript towards what is in view.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

from pfea_cli.language.near_miss import STOP_WORDS
from pfea_cli.messages import AsrHints

VERBS = ("put", "place", "stack", "move", "pick up", "sort", "organize", "store", "pack")
"""Command verbs the rules brain understands, most common first (the prompt's second sentence)."""
_GENERIC = {"block", "bag", "bar", "item", "object", "thing"}
_CONTAINER_WORDS = {"bowl", "box", "plate", "dish"}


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


def asr_hints(labels: Sequence[str]) -> AsrHints:
    """What the recogniser gets for a scene whose visible objects have these labels: Whisper's
    initial prompt and hotwords (engines that take no prompt ignore them; near-miss hearing in
    the agent corrects their transcripts towards what is visible, once, for every engine)."""
    vocab = Vocabulary.from_labels(labels)
    return AsrHints(prompt=whisper_prompt(vocab), hotwords=hotwords(vocab))
