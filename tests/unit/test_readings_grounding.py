"""The rules brain grounds against recognition's readings (knowledge/readings.py): an unsure view
answers to each close reading, a description that holds under only one of them asks "Is that
the lemon or the banana?", and a phrase nothing fits says what is in view unnamed."""

from __future__ import annotations

from pfea_cli.agent.rules import RulesBrain
from pfea_cli.knowledge import readings
from pfea_cli.knowledge.catalog import get
from pfea_cli.messages import ObjectView, Observation


def _view(name, label, category, color, x, y, **attrs):
    return ObjectView(name, label, category, color, (x, y, 0.02), (x - 0.03, y - 0.03, 0.0),
                      (x + 0.03, y + 0.03, 0.04), attributes=attrs)  # fmt: skip


def _scene(*extra: ObjectView) -> Observation:
    plate = _view("plate", "plate", "plate", "white", 0.5, 0.2, **get("plate").attributes(),
                  recognised=True, readings=[("plate", 0.9)])  # fmt: skip
    plate.attributes["footprint"] = [(0.4, 0.1), (0.6, 0.1), (0.6, 0.3), (0.4, 0.3)]
    unsure = _view("yellow_object", "yellow object", "fruit", "yellow", 0.5, -0.1,
                   container=False, maybe=("lemon", "banana"),
                   readings=[("lemon", 0.5), ("banana", 0.45)])  # fmt: skip
    return Observation(objects=(plate, unsure, *extra))


def test_an_unsure_view_answers_to_either_reading():
    brain = RulesBrain()
    for said in ("Put the banana on the plate", "Put the lemon on the plate"):
        plan = brain.plan(said, _scene())
        assert [s.args for s in plan.steps] == [("yellow object", "plate")], plan.message
    # Both close readings are fruit: 'the fruits' takes it.
    plan = brain.plan("Put all the fruits on the plate", _scene())
    assert [s.args[0] for s in plan.steps] == ["yellow object"]


def test_a_description_that_holds_under_one_reading_asks_which():
    brain = RulesBrain()
    plan = brain.plan("Put the citrus one on the plate", _scene())
    assert not plan.steps
    assert plan.message == "Is that the lemon or the banana?"
    assert plan.choices == ("lemon",)  # only as the lemon is it a citrus fruit
    # The loop puts the answer in place of the phrase: the new instruction names it.
    again = brain.plan("Put the lemon on the plate", _scene())
    assert [s.args for s in again.steps] == [("yellow object", "plate")]


def test_a_sure_reading_wins_over_an_unsure_one():
    lemon = _view("lemon", "lemon", "fruit", "yellow", 0.7, -0.2, **get("lemon").attributes(),
                  recognised=True, readings=[("lemon", 0.95)])  # fmt: skip
    plan = RulesBrain().plan("Put the citrus one on the plate", _scene(lemon))
    assert [s.args[0] for s in plan.steps] == ["lemon"]


def test_what_cannot_be_named_is_said():
    plan = RulesBrain().plan("Put the apple on the plate", _scene())
    assert not plan.steps
    assert plan.message == (
        "I don't see an apple; I see the yellow object but can't tell what it is"
    )


def test_the_reading_interface():
    view = _scene().objects[1]
    assert readings.maybe(view) == ("lemon", "banana")
    assert readings.answers_to(view, {"banana"}) and not readings.answers_to(view, {"apple"})
    as_lemon = readings.as_reading(view, "lemon")
    assert as_lemon.label == "lemon" and "citrus" in as_lemon.attributes["tags"]
    yes, no = readings.split_by_test(view, lambda v: "citrus" in v.attributes["tags"])
    assert (yes, no) == (("lemon",), ("banana",))
    assert readings.question(view) == "Is that the lemon or the banana?"
