"""Object selectors for goal clauses: which objects of a scene state a clause is about.

A selector is a name, or comma-joined terms that narrow the scene one after the other (AND):
`category:fruit`, `color:red`, `all` (every object but containers and fixtures), `most:sides`,
`fewest:sides`, `leftmost`, `rightmost`, `frontmost`, `backmost` (as the user sees the table,
see geometry.View), `largest`, `smallest` (the catalog's volume, else footprint area x height),
`nearest:NAME` (the smallest gap between the outlines). A list of selectors is their union.
The goal checker resolves them on the starting layout when it has one ("the leftmost block" is
the one that was leftmost).
"""

from __future__ import annotations

from collections.abc import Sequence

from pfea_cli.knowledge.catalog import catalog
from pfea_cli.knowledge.geometry import DEFAULT_VIEW, View, centre, footprint_gap, volume
from pfea_cli.messages import ObjectView

POSITIONAL = {
    "leftmost": ("right", min),
    "rightmost": ("right", max),
    "frontmost": ("front", max),
    "backmost": ("front", min),
}
SIZES = {"largest": max, "smallest": min}
VALUED = ("category", "color", "most", "fewest", "nearest")
KINDS = "a name, all, category:, color:, most:, fewest:, nearest:, " + ", ".join(
    (*POSITIONAL, *SIZES)
)


class GoalError(ValueError):
    """A goal clause is malformed or names objects the scene does not have."""


def is_fixture(view: ObjectView) -> bool:
    """Furniture (a desk mat): never one of 'all' even if a detector reports it."""
    if view.attributes.get("fixture"):
        return True
    entry = catalog().get(view.name)
    return entry is not None and entry.fixture


def select(
    state: Sequence[ObjectView],
    selector: str | Sequence[str],
    exclude: Sequence[str] = (),
    view: View = DEFAULT_VIEW,
) -> list[ObjectView]:
    """Resolve a selector (or a list of names/selectors) against the state."""
    if not isinstance(selector, str):
        out: list[ObjectView] = []
        for s in selector:
            if not isinstance(s, str):
                raise GoalError(f"selector {s!r} is not a string; use names or selectors")
            out += [v for v in select(state, s, exclude, view) if v not in out]
        return out
    views = list(state)
    for term in [t.strip() for t in selector.split(",") if t.strip()]:
        views = _narrow(state, views, term, view)
    return [v for v in views if v.name not in exclude]


def _narrow(
    state: Sequence[ObjectView], views: list[ObjectView], term: str, view: View
) -> list[ObjectView]:
    key, _, val = term.partition(":")
    if key in VALUED and not val:
        raise GoalError(f"selector '{term}' needs a value: '{key}:...'")
    if term == "all":
        return [v for v in views if not v.is_container and not is_fixture(v)]
    if key == "category":
        return [v for v in views if v.category == val]
    if key == "color":
        return [v for v in views if v.color == val]
    if key in ("most", "fewest"):
        have = [v for v in views if v.attributes.get(val) is not None]
        if not have:
            raise GoalError(f"selector '{term}': no object has '{val}'")
        best = (max if key == "most" else min)(v.attributes[val] for v in have)
        return [v for v in have if v.attributes[val] == best]
    if term in POSITIONAL or term in SIZES or key == "nearest":
        views = [v for v in views if not is_fixture(v)]  # furniture is never 'the leftmost'
    if term in POSITIONAL:
        axis, pick = POSITIONAL[term]
        u = view.right if axis == "right" else view.front
        return _best(views, lambda v: centre(v)[0] * u[0] + centre(v)[1] * u[1], pick)
    if term in SIZES:
        return _best(views, volume, SIZES[term])
    if key == "nearest":
        ref = next((v for v in state if v.name == val), None)
        if ref is None:
            raise GoalError(f"goal names '{val}', which is not in the scene")
        others = [v for v in views if v.name != val]
        # Nearest as people judge it: the smallest gap between the two outlines.
        return _best(others, lambda v: footprint_gap(v, ref), min)
    if ":" not in term:
        found = [v for v in views if v.name == term]
        if not found and not any(v.name == term for v in state):
            hint = "" if term in catalog() else f" (nor a selector: use {KINDS})"
            raise GoalError(f"goal names '{term}', which is not in the scene{hint}")
        return found
    raise GoalError(f"unknown selector '{term}'; use {KINDS}")


def _best(views: list[ObjectView], key, pick) -> list[ObjectView]:  # noqa: ANN001
    """The one view with the smallest/largest key (the first of equals); none from none."""
    return [pick(views, key=key)] if views else []
