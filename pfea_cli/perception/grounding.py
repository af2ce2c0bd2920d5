"""Ground a phrase ('the red plate', 'apple', 'letter A') to one object of an Observation."""

from __future__ import annotations

import re

from pfea_cli.knowledge.catalog import CATEGORY_WORDS, catalog
from pfea_cli.messages import ObjectView, Observation

_ARTICLES = re.compile(r"^(the|a|an|this|that|my)\s+")


class GroundingError(LookupError):
    """No object, or more than one, fits the phrase; the message says which and asks back."""

    def __init__(self, message: str, candidates: tuple[str, ...] = ()) -> None:
        super().__init__(message)
        self.candidates = candidates


def normalise(phrase: str) -> str:
    s = phrase.strip().lower().replace("_", " ")
    s = re.sub(r"[^\w\s-]", "", s)
    s = _ARTICLES.sub("", s)
    return re.sub(r"\s+", " ", s).strip()


def names_for(view: ObjectView) -> set[str]:
    """Every phrase that names this object exactly."""
    entry = catalog().get(view.name)
    out = {normalise(view.name), normalise(view.label)}
    if entry is not None:
        out |= {normalise(a) for a in entry.aliases}
    out |= {normalise(a) for a in view.attributes.get("aliases", ())}
    out |= {f"{view.color} {w}" for w in (view.label.split()[-1],)}
    return out


def _category_words(view: ObjectView) -> set[str]:
    return {normalise(w) for w in CATEGORY_WORDS.get(view.category, ())} | {view.category}


def ground(phrase: str, obs: Observation, exclude: tuple[str, ...] = ()) -> ObjectView:
    """The one object `phrase` names; GroundingError when none or several fit."""
    want = normalise(phrase)
    if not want or want in ("the", "a", "an", "it", "this", "that"):
        raise GroundingError("no object named")
    objs = [o for o in obs.objects if o.name not in exclude]
    exact = [o for o in objs if want in names_for(o)]
    if not exact and want.endswith("s") and len(want) > 3:  # 'apples': one of them, or which?
        singular = (
            want[:-2]
            if want.endswith("es") and want[:-2] and any(want[:-2] in names_for(o) for o in objs)
            else want[:-1]
        )
        exact = [o for o in objs if singular in names_for(o)]
    if len(exact) > 1:  # 'white plate' names the white plate, not also the plain (white) plate
        by_label = [o for o in exact if normalise(o.label) == want]
        exact = by_label or exact
    if len(exact) == 1:
        return exact[0]
    if not exact and any(o.color == want for o in objs) and _names_an_object(want):
        # 'the orange' names the fruit even when an orange-coloured bag of chips is in view.
        raise GroundingError(f"I don't see {_a(want)} {want}")
    if not exact:
        # 'the plate' / 'the red one' / 'the bowl': a category word, maybe with a colour.
        words = want.split()
        colour = next((w for w in words if any(o.color == w for o in objs)), None)
        rest = " ".join(w for w in words if w != colour)
        exact = [
            o
            for o in objs
            if (
                not rest
                or rest in ("one", "thing", "object")
                or rest in _category_words(o)
                or rest == o.label.split()[-1]
            )
            and (colour is None or o.color == colour)
        ]
        if len(exact) == 1:
            return exact[0]
    if not exact:
        raise GroundingError(f"I don't see {_a(want)} {want}")
    labels = tuple(o.label for o in exact)
    raise GroundingError(
        f"which {want}: {', '.join('the ' + lab for lab in labels[:-1])} or the {labels[-1]}?",
        tuple(o.name for o in exact),
    )


def _names_an_object(phrase: str) -> bool:
    """The phrase is some catalog object's own name (not a category word or a colour)."""
    for entry in catalog().values():
        if phrase in {
            normalise(entry.label),
            normalise(entry.name),
            *(normalise(a) for a in entry.aliases),
        }:
            return True
    return False


def _a(word: str) -> str:
    return "an" if word[:1] in "aeiou" else "a"
