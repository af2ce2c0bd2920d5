"""Descriptions meet the scene: a Ref (language/frames.py) -> the objects the camera sees that it
means, or a Refusal that says what is missing or asks which one was meant.

Everything measured here (sizes, left/right, nearest) comes from the perceived views: what the
user and the camera see, not the simulator's bookkeeping.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from pfea_cli.agent import exceptions
from pfea_cli.agent.measures import measure, on_side
from pfea_cli.knowledge import geometry, readings
from pfea_cli.knowledge.catalog import catalog, is_fixture
from pfea_cli.language.frames import Ref
from pfea_cli.language.lexicon import CATEGORY_NOUNS
from pfea_cli.messages import ObjectView, Observation

_CATEGORY_WORDS = {w for words in CATEGORY_NOUNS.values() for w in words}


class Refusal(Exception):
    """Nothing moves: say `message` (a question when `choices` are given)."""

    def __init__(
        self, message: str, choices: tuple[str, ...] = (), phrase: str = "", asks: bool = False
    ) -> None:
        super().__init__(message)
        self.choices = choices
        """Labels of the candidates, best first, for 'which X?'."""
        self.phrase = phrase
        self.asks = asks
        """A question whose answer completes the instruction ('where should I put it?')."""


@dataclass
class Scene:
    obs: Observation
    right: tuple[float, float] = (0.0, 1.0)
    """World xy direction that is 'right' for the user looking from the camera."""
    front: tuple[float, float] = (1.0, 0.0)
    """World xy direction towards the user."""
    taken: set[str] = field(default_factory=set)
    """Objects an earlier clause already took (for 'the rest', 'the third one')."""
    bounds: tuple[float, float, float, float] = (0.15, -0.45, 0.85, 0.45)
    """The workspace on the table: x_min, y_min, x_max, y_max, metres (robot base frame)."""
    rest_of: list[ObjectView] | None = None
    """'some of the fruits ... and the rest ...': what 'the rest' is the rest of."""
    kept: set[str] = field(default_factory=set)
    """Objects the user said to leave alone: no 'everything' or 'the blocks' takes them."""

    @property
    def movable(self) -> list[ObjectView]:
        return [o for o in self.obs.objects if not o.is_container and not _fixture(o)]

    def find(self, name: str) -> ObjectView | None:
        return self.obs.find(name)


def _fixture(o: ObjectView) -> bool:
    return is_fixture(o.name) or o.category == "mat"


def article(label: str) -> str:
    return "an" if label[:1].lower() in "aeiou" else "a"


def label_of(name: str) -> str:
    entry = catalog().get(name)
    if entry is not None:
        return entry.label
    if name.startswith("letter_"):
        return f"letter {name[7:].upper()} block"
    return name.replace("_", " ")


def the(views: Sequence[ObjectView]) -> str:
    """'the apple', 'the apple and the pear', 'the apple, the pear and the orange'."""
    names = [f"the {v.label}" for v in views]
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


def resolve(ref: Ref, scene: Scene, pool: list[ObjectView] | None = None) -> list[ObjectView]:
    """The objects `ref` means among `pool` (default: the movable objects in view)."""
    if ref.alternatives:
        return _one_of(ref, scene, pool)
    if ref.parts:  # 'the citrus fruit and the pear': each as said, then all of them
        every = [o for p in ref.parts for o in resolve(p, scene, pool)]
        joined = [o for k, o in enumerate(every) if o not in every[:k]]
        return exceptions.apply(ref, scene, joined, resolve)
    pool = list(scene.movable if pool is None else pool)
    chosen = _base(ref, scene, pool)
    chosen = _filters(ref, chosen)
    if ref.location == "table":
        chosen = [o for o in chosen if is_inside(o, scene) is None]
    named = ref.named()
    chosen = [o for o in chosen if o.name not in scene.kept or o.name in named]
    chosen = exceptions.apply(ref, scene, chosen, resolve)
    if not chosen and ref.rest and not ref.plural:  # 'the fruit on the plate and the other one'
        raise Refusal(f"which one do you mean by '{ref.words}'? I have nothing left it could be",
                      asks=True)  # fmt: skip
    if not chosen:
        raise Refusal(_missing(ref) + _unnamed(scene))
    return _pick(ref, scene, chosen)


def _unnamed(scene: Scene) -> str:
    """'; I see the yellow object but can't tell what it is': what recognition could not name."""
    views = [o for o in scene.movable if "readings" in o.attributes and not o.attributes.get(
        "recognised")]  # fmt: skip
    if not views:
        return ""
    return f"; I see {the(views)} but can't tell what {'it is' if len(views) == 1 else 'they are'}"


def _base(ref: Ref, scene: Scene, pool: list[ObjectView]) -> list[ObjectView]:
    chosen: list[ObjectView] = []
    for k, group in enumerate(ref.names):
        words = ref.name_words[k] if k < len(ref.name_words) else ""
        chosen += [o for o in _named(group, words, scene, pool) if o not in chosen]
    if ref.categories:
        chosen += [o for o in pool if o.category in ref.categories and o not in chosen]
    if ref.rest:
        if ref.plural and not (ref.names or scene.taken or scene.kept or scene.rest_of is not None):
            raise Refusal(f"other than which? Say which ones you mean by '{ref.words}'", asks=True)
        base = scene.rest_of if scene.rest_of is not None else pool
        left = [o for o in base if o.name not in scene.taken and o in pool]
        return [o for o in left if not ref.categories or o.category in ref.categories]
    if ref.ordinal is not None and not chosen:
        return [o for o in pool if o.name not in scene.taken]
    if not ref.names and not ref.categories:
        chosen = list(pool)
    return chosen


def _named(
    group: frozenset[str], words: str, scene: Scene, pool: list[ObjectView]
) -> list[ObjectView]:
    """The visible objects one name means ('the hammer' may be the claw hammer, 'the red
    block' in a scene without the red cube is whatever red block is there)."""
    seen = [o for o in pool if o.name in group]
    if seen:
        return seen
    unsure = [o for o in pool if readings.answers_to(o, group)]  # knowledge/readings.py
    if unsure:
        return unsure
    described = _as_description(words, pool)
    if described:
        return described
    anywhere = [o for o in scene.obs.objects if o.name in group]
    if anywhere:
        raise Refusal(f"I can't move the {anywhere[0].label}")
    name = sorted(group)[0]
    label = label_of(name)
    if is_fixture(name):  # the desk mat: part of the table, to the camera
        raise Refusal(f"the {label} is part of the table to me: I can put things in, on or next "
                      f"to the objects on it, not on the {label} itself")  # fmt: skip
    raise Refusal(f"I don't see {article(label)} {label}{_unnamed(scene)}")


def _as_description(words: str, pool: list[ObjectView]) -> list[ObjectView]:
    """'red block' read as colour + kind, 'box' as a kind, when no object has that name."""
    parts = words.split()
    if len(parts) not in (1, 2):
        return []
    colour, noun = (None, parts[0]) if len(parts) == 1 else parts
    cats = {c for c, nouns in CATEGORY_NOUNS.items() if noun in nouns}
    return [o for o in pool if (colour is None or o.color == colour) and o.category in cats]


def _one_of(ref: Ref, scene: Scene, pool: list[ObjectView] | None) -> list[ObjectView]:
    """'either the apple or the pear': the first one there is; 'the apple or the pear' with
    both in view: which one?"""
    found = []
    for alt in ref.alternatives:
        with contextlib.suppress(Refusal):
            found.append(resolve(alt, scene, pool))
    if not found:
        raise Refusal(f"I don't see {ref.words or 'any of those'}")
    if len(found) > 1 and not ref.choice:
        views = [v for f in found for v in f]
        labels = tuple(v.label for v in views)
        raise Refusal(_which(ref.words, labels, views), labels, ref.words)
    return found[0]


def _which(words: str, labels: Sequence[str], views: Sequence[ObjectView] = ()) -> str:
    cats = {v.category for v in views}
    head = next(iter(cats)) if len(cats) == 1 else "one"
    if head in ("daily", "stationery"):
        head = "one"
    listed = ", ".join(f"the {lab}" for lab in labels[:-1]) + f" or the {labels[-1]}"
    return f"which {head}: {listed}?"


def _filters(ref: Ref, chosen: list[ObjectView]) -> list[ObjectView]:
    tests: list[Callable[[ObjectView], bool]] = []
    if ref.colors:
        tests.append(lambda o: o.color in ref.colors)
    if ref.tags:
        tests.append(lambda o: all(t in _tags(o) for t in ref.tags))
    if ref.not_tags:
        tests.append(lambda o: not any(t in _tags(o) for t in ref.not_tags))
    if ref.not_categories:
        tests.append(lambda o: o.category not in ref.not_categories)
    if ref.not_colors:
        tests.append(lambda o: o.color not in ref.not_colors)
    if ref.symmetric is not None:
        tests.append(lambda o: o.attributes.get("symmetric") is ref.symmetric)
    if ref.sides is not None:
        tests.append(lambda o: o.attributes.get("sides") == ref.sides)
    if ref.sides_range is not None:
        lo, hi = ref.sides_range
        tests.append(lambda o: lo <= int(o.attributes.get("sides") or 0) <= hi)
    if ref.letter_before:
        tests.append(lambda o: bool(_letter(o)) and _letter(o) < ref.letter_before)
    if ref.letter_after:
        tests.append(lambda o: bool(_letter(o)) and _letter(o) > ref.letter_after)
    if not tests:
        return chosen
    single = ref.definite and not ref.plural and ref.quantity not in ("all", "each", "only")
    kept, ask = readings.keep_passing(chosen, lambda o: all(test(o) for test in tests), single)
    if ask is not None:  # the words hold under one close reading and not the other
        raise Refusal(readings.question(ask[0]), ask[1], ref.words)
    return kept


def _tags(o: ObjectView) -> tuple[str, ...]:
    tags = o.attributes.get("tags")
    if tags is None:
        entry = catalog().get(o.name)
        tags = entry.tags if entry else ()
    extra = ("round",) if o.attributes.get("shape") in ("sphere", "cylinder") else ()
    return tuple(tags) + extra


def _letter(o: ObjectView) -> str:
    return str(o.attributes.get("letter") or "")


def _missing(ref: Ref) -> str:
    words = ref.words or "that"
    for prefix in ("the ", "all the ", "all ", "every ", "each "):
        if words.startswith(prefix):
            words = words[len(prefix) :]
    if ref.plural or ref.quantity in ("all", "each"):
        return f"I don't see any {words} here"
    return f"I don't see {article(words)} {words}"


def _pick(ref: Ref, scene: Scene, chosen: list[ObjectView]) -> list[ObjectView]:
    """Narrow to what was asked for: the nearest / biggest / leftmost, N of them, one."""
    if ref.nearest is not None:
        anchor = resolve(ref.nearest.with_(plural=False), scene, list(scene.obs.objects))[0]
        chosen = [o for o in chosen if o.name != anchor.name]
        if ref.superlative is not None and ref.superlative[0] == "side":
            chosen = on_side(chosen, anchor, ref.superlative[1], scene)
        far = ref.superlative == ("far", "max")
        sign = -1.0 if far else 1.0
        gap = lambda o: sign * geometry.footprint_gap(o, anchor)  # noqa: E731 - what looks nearest
        chosen.sort(key=gap)
        _clear_winner(chosen, gap, ref.count or 1, CLOSE_CALL_M, ref)
        return chosen[: ref.count or 1]
    if ref.superlative is not None:
        quantity, end = ref.superlative
        if quantity == "middle":  # 'the block in the middle': of an odd row, left to right
            return [_middle(chosen, scene, ref)]
        if quantity in ("sides", "letter"):  # 'the one with the fewest sides': of the shapes
            chosen = [o for o in chosen if o.attributes.get(quantity)] or chosen
        key = measure(quantity, scene)
        chosen = sorted(chosen, key=key, reverse=end == "max")
        margin = CLOSE_CALL_M if quantity in ("left", "right", "front") else 0.0
        rank = ref.ordinal if ref.ordinal is not None and ref.ordinal > 1 else 1
        if rank > 1:  # 'the second fruit from the left'
            if len(chosen) < rank:
                raise Refusal(f"I see only {len(chosen)}, so there is no '{ref.words}'")
            _clear_winner(chosen, key, rank - 1, margin, ref)
            _clear_winner(chosen, key, rank, margin, ref)
            return [chosen[rank - 1]]
        _clear_winner(chosen, key, ref.count or 1, margin, ref)
        return chosen[: ref.count or 1]
    if ref.count is not None:
        if len(chosen) < ref.count:
            said = ref.words.removeprefix("the ")
            raise Refusal(f"I see only {len(chosen)} of the {said} you mean, not {ref.count}")
        return sorted(chosen, key=lambda o: o.name)[: ref.count]
    if ref.ordinal is not None:
        if len(chosen) != 1:
            raise Refusal(f"which one do you mean by '{ref.words}'?")
        return chosen
    single = not ref.plural and ref.quantity not in ("all", "each", "only")
    if len(chosen) > 1 and single and ref.definite and (ref.letter_after or ref.letter_before):
        # 'the letter after G' with H and P on the table: the one that comes next, H
        return [min(chosen, key=_letter) if ref.letter_after else max(chosen, key=_letter)]
    if len(chosen) > 1 and single:
        if not ref.definite or ref.quantity in ("any", "some"):
            return chosen[:1]  # 'a fruit', 'any block': one will do
        labels = tuple(o.label for o in chosen)
        raise Refusal(_which(ref.words, labels, chosen), labels, ref.words)
    return chosen


def _middle(chosen: list[ObjectView], scene: Scene, ref: Ref) -> ObjectView:
    key = measure("left", scene)
    row = sorted(chosen, key=key)
    if len(row) % 2 == 0 or len(row) < 3:
        labels = tuple(o.label for o in row)
        raise Refusal(
            f"with {len(row)} of them none is in the middle: which do you mean by '{ref.words}'?",
            labels,
            ref.words,
        )
    k = len(row) // 2
    if abs(key(row[k]) - key(row[k - 1])) < CLOSE_CALL_M or abs(key(row[k + 1]) - key(row[k])) < (
        CLOSE_CALL_M
    ):
        labels = tuple(o.label for o in row[k - 1 : k + 2])
        raise Refusal(_which(ref.words, labels, row[k - 1 : k + 2]), labels, ref.words)
    return row[k]


CLOSE_CALL_M = 0.02
"""Two objects whose distance or position differ by less than this are too close to call:
pfea asks which one rather than guess."""


def _clear_winner(
    ranked: list[ObjectView], key: Callable[[ObjectView], float], n: int, margin: float, ref: Ref
) -> None:
    if margin <= 0 or len(ranked) <= n:
        return
    if abs(key(ranked[n - 1]) - key(ranked[n])) < margin:
        labels = tuple(o.label for o in ranked[: n + 1])
        raise Refusal(_which(ref.words, labels, ranked[: n + 1]), labels, ref.words)


def resolve_dest(ref: Ref, relation: str, scene: Scene) -> list[ObjectView]:
    """What a destination phrase means: containers first, then objects that take something on
    top (for 'on'), then anything (for 'next to')."""
    objects = list(scene.obs.objects)
    if relation in ("in", "on"):
        containers = [o for o in objects if o.is_container]
        holders = containers + [o for o in objects if supports(o) and relation == "on"
                                and o not in containers]  # fmt: skip
        pools: tuple[list[ObjectView], ...] = (containers, holders)
        if relation == "on" and not (ref.names or ref.categories or ref.tags):
            pools = (holders,)  # 'on the red one': the red bowl or the red block - ask
        for pool in pools:
            try:
                return resolve(ref, scene, pool)
            except Refusal as exc:
                if exc.choices:
                    raise
        found = resolve(ref, scene, objects)  # a real object that cannot take anything
        what = found[0].label
        if relation == "in":
            raise Refusal(f"I can't put things in the {what}: it isn't a container")
        raise Refusal(f"I can't put anything on the {what}")
    return resolve(ref, scene, objects)


def supports(o: ObjectView) -> bool:
    value = o.attributes.get("supports")
    if value is None:
        entry = catalog().get(o.name)
        value = bool(entry and (entry.supports or entry.container))
    return bool(value)


def category_noun(words: str) -> bool:
    return words.split()[-1] in _CATEGORY_WORDS if words else False


def is_inside(o: ObjectView, scene: Scene) -> ObjectView | None:
    """The container `o` lies in, if any."""
    for c in scene.obs.objects:
        if c.is_container and c.name != o.name and geometry.is_in(o, c):
            return c
    return None
