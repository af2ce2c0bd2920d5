"""Goal predicates and selectors on hand-built states (no simulator)."""

from __future__ import annotations

import pytest

from pfea_cli.knowledge.geometry import is_in, is_on
from pfea_cli.knowledge.goals import GoalError, check, holds, select
from pfea_cli.messages import ObjectView


def obj(name, x, y, z0=0.0, size=0.04, category="block", color="red", **attrs) -> ObjectView:
    """An upright box of side `size` whose bottom is at z0."""
    h = size / 2
    return ObjectView(
        name, name.replace("_", " "), category, color, (x, y, z0 + h), (x - h, y - h, z0),
        (x + h, y + h, z0 + size), attributes={"container": False, **attrs},
    )  # fmt: skip


def bowl(name, x, y, color="red", radius=0.08, height=0.05, category="bowl") -> ObjectView:
    fp = [(x - radius, y - radius), (x + radius, y - radius), (x + radius, y + radius),
          (x - radius, y + radius)]  # fmt: skip
    return ObjectView(
        name, name.replace("_", " "), category, color, (x, y, height / 2),
        (x - radius, y - radius, 0.0), (x + radius, y + radius, height),
        attributes={"container": True, "footprint": fp},
    )  # fmt: skip


def in_(objects, container, **kw):
    return {"pred": "in", "objects": objects, "container": container, **kw}


# ---------------------------------------------------------------- in / not_in / on


def test_in_needs_the_footprint_and_a_low_bottom() -> None:
    b = bowl("red_bowl", 0.5, 0.0)
    assert is_in(obj("a", 0.52, 0.01, z0=0.01), b)
    assert not is_in(obj("a", 0.7, 0.0, z0=0.0), b)  # beside it
    assert not is_in(obj("a", 0.5, 0.0, z0=0.2), b)  # held above it
    assert not is_in(b, b)


def test_in_and_not_in_clauses() -> None:
    state = [bowl("box", 0.5, 0.0, category="box"), obj("a", 0.5, 0.0, 0.01), obj("b", 0.3, 0.3)]
    assert holds(state, [in_("a", "box")])
    assert check(state, [in_(["a", "b"], "box")]) == ["the b is not in the box"]
    assert holds(state, [{"pred": "not_in", "objects": "b", "container": "box"}])
    assert check(state, [{"pred": "not_in", "objects": "a", "container": "box"}]) == [
        "the a should not be in the box"
    ]


def test_on_rests_within_the_tolerance() -> None:
    base = obj("base", 0.5, 0.0)
    assert is_on(obj("top", 0.505, 0.0, z0=0.04), base)
    assert is_on(obj("top", 0.5, 0.0, z0=0.055), base)  # within 2 cm (soft contacts, bounces)
    assert not is_on(obj("top", 0.5, 0.0, z0=0.08), base)  # floating
    assert not is_on(obj("top", 0.6, 0.0, z0=0.04), base)  # beside it
    state = [base, obj("top", 0.5, 0.0, z0=0.04)]
    assert holds(state, [{"pred": "on", "objects": "top", "base": "base"}])
    assert not holds(state, [{"pred": "on", "objects": "base", "base": "top"}])


def test_on_a_container_means_in_it() -> None:
    plate = bowl("plate", 0.5, 0.0, category="plate", height=0.02)
    assert is_on(obj("apple", 0.5, 0.0, z0=0.005), plate)


# ---------------------------------------------------------------- stack


def tower(*names, x=0.5, size=0.04) -> list[ObjectView]:
    return [obj(n, x, 0.0, z0=i * size) for i, n in enumerate(names)]


def test_stack_in_the_given_order() -> None:
    state = tower("a", "b", "c")
    assert holds(state, [{"pred": "stack", "objects": ["a", "b", "c"]}])
    problems = check(state, [{"pred": "stack", "objects": ["c", "b", "a"]}])
    assert "the b is not on the c" in problems and "the a is not on the b" in problems


def test_stack_bottom_must_stand_on_the_table_or_the_base() -> None:
    lifted = [obj("a", 0.5, 0.0, z0=0.05), obj("b", 0.5, 0.0, z0=0.09)]
    assert check(lifted, [{"pred": "stack", "objects": ["a", "b"]}]) == [
        "the a should stand on the table at the bottom"
    ]
    plate = bowl("plate", 0.5, 0.0, category="plate", height=0.02)
    on_plate = [plate, obj("a", 0.5, 0.0, z0=0.005), obj("b", 0.5, 0.0, z0=0.045)]
    assert holds(on_plate, [{"pred": "stack", "objects": ["a", "b"], "base": "plate"}])
    assert not holds(tower("a", "b") + [bowl("plate", 0.2, 0.3, category="plate")],
                     [{"pred": "stack", "objects": ["a", "b"], "base": "plate"}])  # fmt: skip


def test_stack_in_any_order_follows_heights() -> None:
    state = tower("c", "a", "b")
    goal = [{"pred": "stack", "objects": "all", "order": "any"}]
    assert holds(state, goal)
    spread_out = [obj("a", 0.3, 0.0), obj("b", 0.5, 0.0), obj("c", 0.7, 0.0)]
    assert not holds(spread_out, goal)


# ---------------------------------------------------------------- spread


def test_spread_needs_every_container_used() -> None:
    plates = [bowl("white_plate", 0.4, -0.2, "white", category="plate"),
              bowl("red_plate", 0.4, 0.2, category="plate")]  # fmt: skip
    goal = [
        {"pred": "spread", "objects": "category:fruit", "containers": ["white_plate", "red_plate"]}
    ]
    fruit = dict(category="fruit")
    split = plates + [obj("apple", 0.4, -0.2, **fruit), obj("lemon", 0.4, 0.2, **fruit)]
    assert holds(split, goal)
    lumped = plates + [obj("apple", 0.4, 0.2, **fruit), obj("lemon", 0.42, 0.2, **fruit)]
    assert check(lumped, goal) == ["the white plate has nothing on it"]
    dropped = plates + [obj("apple", 0.4, -0.2, **fruit), obj("lemon", 0.7, 0.0, **fruit)]
    assert check(dropped, goal)[0].startswith("the lemon is in none of")
    with pytest.raises(GoalError, match="two containers"):
        check(split, [{"pred": "spread", "objects": "all", "containers": ["red_plate"]}])


# ---------------------------------------------------------------- selectors


@pytest.fixture
def mixed() -> list[ObjectView]:
    return [
        obj("tri", 0.3, 0.0, sides=3, color="yellow"),
        obj("hex", 0.4, 0.0, sides=6, color="green"),
        obj("hex2", 0.5, 0.0, sides=6, color="blue"),
        obj("apple", 0.6, 0.0, category="fruit", color="red"),
        obj("cherry", 0.7, 0.0, category="fruit", color="red"),
        bowl("red_bowl", 0.5, 0.3),
    ]


def names(views) -> list[str]:
    return [v.name for v in views]


@pytest.mark.parametrize(
    "selector, expected",
    [
        ("category:fruit", ["apple", "cherry"]),
        ("color:red", ["apple", "cherry", "red_bowl"]),
        ("all", ["tri", "hex", "hex2", "apple", "cherry"]),  # containers are not "all"
        ("most:sides", ["hex", "hex2"]),
        ("fewest:sides", ["tri"]),
        ("category:block,most:sides", ["hex", "hex2"]),
        ("category:fruit,color:red", ["apple", "cherry"]),
        ("color:green,most:sides", ["hex"]),  # AND: most sides among the green ones
        (["tri", "apple"], ["tri", "apple"]),
        (["category:fruit", "apple"], ["apple", "cherry"]),  # no duplicates
    ],
)
def test_selectors(mixed, selector, expected) -> None:
    assert names(select(mixed, selector)) == expected


def test_except_removes_objects(mixed) -> None:
    assert names(select(mixed, "category:fruit", exclude=["cherry"])) == ["apple"]
    goal = [in_("category:fruit", "red_bowl", **{"except": "cherry"})]
    moved = [v for v in mixed if v.name != "apple"] + [
        obj("apple", 0.5, 0.3, 0.01, category="fruit")
    ]
    assert holds(moved, goal)
    assert not holds(moved, [in_("category:fruit", "red_bowl")])


def test_match_same_and_different_colour() -> None:
    bowls = [bowl("red_bowl", 0.4, -0.2), bowl("blue_bowl", 0.4, 0.2, "blue")]
    red_in_red = bowls + [
        obj("red_block", 0.4, -0.2, 0.01),
        obj("blue_block", 0.4, 0.2, 0.01, color="blue"),
    ]
    clause = in_("category:block", "category:bowl", match="same_color")
    assert holds(red_in_red, [clause])
    assert not holds(red_in_red, [{**clause, "match": "different_color"}])
    swapped = bowls + [
        obj("red_block", 0.4, 0.2, 0.01),
        obj("blue_block", 0.4, -0.2, 0.01, color="blue"),
    ]
    assert holds(swapped, [{**clause, "match": "different_color"}])
    assert check(swapped, [clause]) == [
        "the red block is not in the red bowl", "the blue block is not in the blue bowl",
    ]  # fmt: skip


@pytest.mark.parametrize(
    "clause, message",
    [
        ({"pred": "beside", "objects": "all"}, "unknown goal predicate"),
        (in_("dragonfruit", "red_bowl"), "'dragonfruit', which is not in the scene"),
        (in_("shape:round", "red_bowl"), "unknown selector 'shape:round'"),
        (in_("most:letters", "red_bowl"), "no object has 'letters'"),
        ({"pred": "in", "objects": "all"}, "needs 'container'"),
        (in_("category:tool", "red_bowl"), "select nothing"),
    ],
)
def test_malformed_goals_are_goal_errors(mixed, clause, message) -> None:
    with pytest.raises(GoalError, match=message):
        check(mixed, [clause])
