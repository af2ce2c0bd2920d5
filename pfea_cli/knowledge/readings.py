"""The small interface between recognition (perception/naming.py) and grounding (agent/resolve.py).

A perceived ObjectView may carry, in its attributes:

- ``readings``: ``[(name, probability), ...]``, best first: what recognition thinks it is (catalog
  or taught names; the probabilities need not sum to 1: the rest is "something else").
- ``maybe``: ``(name, name, ...)``, best first, only when no reading is confident because two or
  more are close ("lemon", "banana"). Such a view keeps a described name and label
  ("yellow_object", "yellow object") and its category only when the close readings share one.

Grounding treats a view with ``maybe`` as answering to each of those names: "the banana" takes
it when nothing in view is confidently the banana (the user's word settles which reading is
right). When a description's other words (a tag, a letter, symmetry, sides) hold under one close
reading and not another, grounding asks "Is that the lemon or the banana?" and offers as answers
the readings under which the description holds; the answer names the object, so asking again is
never needed.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Collection, Sequence

from pfea_cli.knowledge.catalog import catalog
from pfea_cli.messages import ObjectView


def maybe(view: ObjectView) -> tuple[str, ...]:
    """The close readings of a view recognition was unsure about (empty when it was sure)."""
    return tuple(view.attributes.get("maybe", ()))


def answers_to(view: ObjectView, names: Collection[str]) -> bool:
    """Whether an unsure view may be one of `names`."""
    return any(n in names for n in maybe(view))


def as_reading(view: ObjectView, name: str) -> ObjectView:
    """The view as it would be if it were `name` (the catalog's facts of it; taught objects
    the catalog does not know keep the view's own)."""
    entry = catalog().get(name)
    if entry is None:
        return view
    attrs = {**view.attributes, **entry.attributes()}
    attrs.pop("maybe", None)
    return dataclasses.replace(
        view, name=name, label=entry.label, category=entry.category, attributes=attrs
    )


def label_of_reading(name: str) -> str:
    entry = catalog().get(name)
    return entry.label if entry is not None else name.replace("_", " ")


def split_by_test(
    view: ObjectView, test: Callable[[ObjectView], bool]
) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The close readings of `view` under which `test` holds, and those under which it fails."""
    yes = tuple(n for n in maybe(view) if test(as_reading(view, n)))
    no = tuple(n for n in maybe(view) if n not in yes)
    return yes, no


def question(view: ObjectView) -> str:
    """'Is that the lemon or the banana?'"""
    labels = [f"the {label_of_reading(n)}" for n in maybe(view)]
    listed = ", ".join(labels[:-1]) + f" or {labels[-1]}" if len(labels) > 1 else labels[0]
    return f"Is that {listed}?"


def keep_passing(
    views: Sequence[ObjectView], test: Callable[[ObjectView], bool], single: bool
) -> tuple[list[ObjectView], tuple[ObjectView, tuple[str, ...]] | None]:
    """The views a description's `test` holds for, and what to ask instead, if anything.

    A sure view counts when the test holds for it; an unsure one when it holds under its best
    reading. For a `single` definite description ('the citrus one') a sure view wins over
    unsure ones, and when the only candidate is an unsure view the test holds for under some of
    its close readings and not others, the answer is to ask: (that view, the labels of the
    readings under which it holds)."""
    sure = [v for v in views if not maybe(v) and test(v)]
    unsure = [v for v in views if maybe(v)]
    split = {id(v): split_by_test(v, test) for v in unsure}
    if single and sure:
        return sure, None
    torn = [v for v in unsure if all(split[id(v)])]
    whole = [v for v in unsure if split[id(v)][0] and not split[id(v)][1]]
    if single and len(torn) == 1 and not whole:
        return [], (torn[0], tuple(label_of_reading(n) for n in split[id(torn[0])][0]))
    return sure + [v for v in unsure if maybe(v)[0] in split[id(v)][0]], None
