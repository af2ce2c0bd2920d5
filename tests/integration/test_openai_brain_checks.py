"""The openai brain's checks over HTTP: goal predicates from the planner, judged on the scene,
overruled LLM verdicts, objects the user never mentioned sent back, grounded steps without a
converter call, the JSON schema on the wire, bounded replies."""

from __future__ import annotations

import json

import pytest

from pfea_cli.agent.brain import BrainError
from pfea_cli.agent.llm import OpenAIChat
from pfea_cli.agent.openai_brain import OpenAIBrain
from pfea_cli.config import Config, LlmSettings, replace
from pfea_cli.messages import ObjectView, Observation, Plan, Step
from tests.support.chat_server import ChatServer

APPLE = ObjectView(
    "apple", "apple", "fruit", "red", (0.6, -0.1, 0.04), (0.57, -0.13, 0.0), (0.63, -0.07, 0.08)
)
BANANA = ObjectView(
    "banana", "banana", "fruit", "yellow", (0.5, 0.2, 0.02), (0.45, 0.17, 0.0), (0.55, 0.23, 0.04)
)
PLATE = ObjectView("red_plate", "red plate", "plate", "red",
                   (0.4, -0.25, 0.01), (0.3, -0.35, 0.0), (0.5, -0.15, 0.02),
                   attributes={"container": "plate"})  # fmt: skip
BANANA_ON_PLATE = ObjectView("banana", "banana", "fruit", "yellow", (0.4, -0.25, 0.03),
                             (0.35, -0.28, 0.01), (0.45, -0.22, 0.05))  # fmt: skip
BEFORE = Observation(objects=(APPLE, BANANA, PLATE))
AFTER = Observation(objects=(APPLE, BANANA_ON_PLATE, PLATE))


def brain(server: ChatServer, cross_check: bool = True) -> OpenAIBrain:
    settings = LlmSettings(base_url=server.base_url, model="m", vision=False, timeout_s=2.0,
                           max_retries=0)  # fmt: skip
    cfg = replace(Config(llm=settings), "agent", brain="openai")
    b = OpenAIBrain(cfg, OpenAIChat(settings, env={}))
    b.cross_check = cross_check
    return b


def reply(steps=(), goal=(), message="") -> str:
    return json.dumps({
        "steps": [{"skill": s, "args": list(a)} for s, *a in steps],
        "goal": [{"pred": p, "objects": list(o), "target": t} for p, o, t in goal],
        "message": message,
    })  # fmt: skip


BANANA_PLAN = reply([("pick_place", "banana", "red plate")], [("on", ["banana"], "red plate")])


def last_user(server: ChatServer) -> str:
    return server.requests[-1]["body"]["messages"][-1]["content"]


def test_the_planners_goal_becomes_clauses_over_names_with_the_rest_unmoved(server):
    server.enqueue(BANANA_PLAN)
    plan = brain(server).plan("Put the banana on the red plate.", BEFORE)
    assert plan.steps == (Step("Put the banana in/on the red plate.", "pick_place",
                               ("banana", "red plate")),)  # fmt: skip
    # 'on' a container is goals' 'in'; everything no step moves must stay put
    assert {"pred": "in", "objects": ["banana"], "container": "red_plate"} in plan.goal
    unmoved = [c for c in plan.goal if c["pred"] == "unmoved"]
    assert unmoved and all("banana" not in c["objects"] for c in unmoved)
    assert any("apple" in c["objects"] for c in unmoved)
    assert plan.expected_outcome.startswith("The banana is in the red plate")


def test_the_goal_is_judged_on_the_scene_without_asking_the_llm(server):
    server.enqueue(BANANA_PLAN)
    b = brain(server)
    plan = b.plan("Put the banana on the red plate.", BEFORE)
    assert b.evaluate(plan, AFTER).success
    not_yet = b.evaluate(plan, BEFORE)
    assert not not_yet.success and "the banana is not in the red plate" in not_yet.reason
    assert len(server.requests) == 1  # the planner only: no evaluator call


def test_an_unasked_object_that_moved_fails_the_goal(server):
    server.enqueue(BANANA_PLAN)
    b = brain(server)
    plan = b.plan("Put the banana on the red plate.", BEFORE)
    apple_moved = ObjectView("apple", "apple", "fruit", "red", (0.4, -0.25, 0.05),
                             (0.37, -0.28, 0.01), (0.43, -0.22, 0.09))  # fmt: skip
    verdict = b.evaluate(plan, Observation(objects=(apple_moved, BANANA_ON_PLATE, PLATE)))
    assert not verdict.success and "the apple was moved" in verdict.reason


@pytest.mark.parametrize("cross_check", [True, False])
def test_a_goal_moving_what_the_user_never_mentioned_goes_back_to_the_planner(server, cross_check):
    both = reply(
        [("pick_place", "banana", "red plate"), ("pick_place", "apple", "red plate")],
        [("in", ["banana", "apple"], "red plate")],
    )
    server.enqueue(both)
    server.enqueue(BANANA_PLAN)
    plan = brain(server, cross_check).plan("Put the banana on the red plate.", BEFORE)
    assert [s.args[0] for s in plan.steps] == ["banana"]
    assert len(server.requests) == 2
    flagged = last_user(server)
    assert "does not ask to move the apple" in flagged and "Check your plan" in flagged


def test_moves_of_unmentioned_objects_that_the_planner_insists_on_are_left_out(server):
    both = reply(
        [("pick_place", "banana", "red plate"), ("pick_place", "apple", "red plate")],
        [("in", ["banana", "apple"], "red plate")],
    )
    server.enqueue(both)
    server.enqueue(both)
    plan = brain(server).plan("Put the banana on the red plate.", BEFORE)
    assert [s.args[0] for s in plan.steps] == ["banana"] and len(server.requests) == 2
    assert {"pred": "in", "objects": ["banana"], "container": "red_plate"} in plan.goal
    assert any(c["pred"] == "unmoved" and "apple" in c["objects"] for c in plan.goal)


def test_without_the_parser_a_doubtful_plan_is_used_as_it_is(server):
    # the words alone are only a hint ("the red things" may be the apple): not enough to cut
    apple = reply([("pick_place", "apple", "red plate")], [("in", ["apple"], "red plate")])
    server.enqueue(apple)
    server.enqueue(apple)
    plan = brain(server, cross_check=False).plan("Put the banana on the red plate.", BEFORE)
    assert plan.steps[0].args[0] == "apple" and len(server.requests) == 2


def test_steps_that_disagree_with_the_goal_go_back_to_the_planner(server):
    bowl = ObjectView("bowl", "bowl", "bowl", "blue", (0.3, 0.3, 0.02), (0.25, 0.25, 0.0),
                      (0.35, 0.35, 0.04), attributes={"container": "bowl"})  # fmt: skip
    scene = Observation(objects=(APPLE, BANANA, PLATE, bowl))
    server.enqueue(reply([("pick_place", "banana", "bowl")], [("in", ["banana"], "red plate")]))
    server.enqueue(BANANA_PLAN)
    brain(server, cross_check=False).plan("Put the banana on the plate or the bowl", scene)
    assert "step 1 puts the banana on the bowl, but the goal says" in last_user(server)


def test_labels_are_grounded_leniently_and_unknown_ones_corrected(server):
    server.enqueue(reply([("pick_place", "The Banana", "plate")], [("in", ["banana"], "plate")]))
    plan = brain(server).plan("Put the banana on the red plate.", BEFORE)
    assert plan.steps[0].args == ("banana", "red plate")
    server.enqueue(reply([("pick_place", "banana", "red plate")], [("in", ["kiwi"], "red plate")]))
    server.enqueue(BANANA_PLAN)
    brain(server).plan("Put the banana on the red plate.", BEFORE)
    assert 'names "kiwi", which is not in the scene list' in last_user(server)


def test_stacking_onto_a_container_is_putting_it_in(server):
    server.enqueue(reply([("stack_on", "banana", "red plate")], [("on", ["banana"], "red plate")]))
    plan = brain(server).plan("Put the banana on the red plate.", BEFORE)
    assert plan.steps[0].skill == "pick_place" and plan.steps[0].text.startswith("Put the banana")


def test_the_planner_request_carries_a_schema_over_the_labels_in_view(server):
    server.enqueue(BANANA_PLAN)
    brain(server).plan("Put the banana on the red plate.", BEFORE)
    fmt = server.requests[0]["body"]["response_format"]
    assert fmt["type"] == "json_schema"
    schema = fmt["json_schema"]["schema"]
    labels = schema["properties"]["goal"]["items"]["properties"]["objects"]["items"]["enum"]
    assert labels == ["apple", "banana", "red plate"]
    assert schema["properties"]["steps"]["items"]["properties"]["skill"]["enum"] == [
        "pick_place", "stack_on", "put_near"
    ]  # fmt: skip


def test_the_static_prompt_is_the_same_for_every_planner_call(server):
    server.enqueue(BANANA_PLAN)
    server.enqueue(reply([("pick_place", "apple", "red plate")], [("in", ["apple"], "red plate")]))
    b = brain(server)
    b.plan("Put the banana on the red plate.", BEFORE)
    b.plan("Put the apple on the red plate.", AFTER, feedback="")
    first, second = (r["body"]["messages"] for r in server.requests)
    assert first[0]["role"] == "system" and first[0] == second[0]
    assert first[1] != second[1] and "Put the apple" in second[1]["content"]


def test_grounded_steps_become_code_without_a_converter_call(server):
    b = brain(server)
    step = Step("Put the banana on the red plate.", "pick_place", ("banana", "red plate"))
    program = b.convert(step, 0, BEFORE)
    assert program.source == 'vlamove.pick_place("banana", "red plate")'
    assert program.reply == "I put the banana on the red plate."
    near = b.convert(Step("x", "put_near", ("apple", "banana", "left")), 1, BEFORE)
    assert near.source == 'vlamove.put_near("apple", "banana", "left")'
    assert server.requests == []


def test_a_step_that_does_not_ground_asks_the_converter(server):
    server.enqueue('{"code": "vlamove.pick_place(\\"banana\\", \\"red plate\\")", "reply": "ok"}')
    b = brain(server)
    program = b.convert(Step("Put the kiwi away.", "pick_place", ("kiwi", "box")), 0, BEFORE)
    assert program.source == 'vlamove.pick_place("banana", "red plate")'
    assert len(server.requests) == 1
    assert server.requests[0]["body"]["response_format"]["json_schema"]["name"] == "pfea_converter"


def test_an_llm_verdict_that_contradicts_the_scene_is_overruled_and_says_so(server):
    server.enqueue('{"complete": false, "reason": "The apple is not on the red plate."}')
    plan = Plan(
        steps=(Step("Put the banana on the red plate.", "pick_place", ("banana", "red plate")),),
        expected_outcome="The banana is on the red plate.",
        goal=({"pred": "in", "objects": ["banana"], "container": "red_plate"},
              {"pred": "unmoved", "objects": ["apple"], "at": {"apple": [0.6, -0.1]}}),
        unchecked="the banana lies flat",
    )  # fmt: skip
    verdict = brain(server).evaluate(plan, AFTER)
    assert verdict.success
    assert "overruled" in verdict.reason and "the apple stays where it was" in verdict.reason
    prompt = server.requests[0]["body"]["messages"][1]["content"]
    assert "## Expected outcome\nthe banana lies flat" in prompt
    assert "- the banana is in the red plate" in prompt  # what pfea checked itself


def test_an_llm_verdict_about_what_predicates_do_not_cover_stands(server):
    server.enqueue('{"complete": false, "reason": "The banana is upside down."}')
    plan = Plan(steps=(), expected_outcome="The banana lies flat.",
                goal=({"pred": "unmoved", "objects": ["apple"], "at": {"apple": [0.6, -0.1]}},),
                unchecked="the banana lies flat")  # fmt: skip
    verdict = brain(server).evaluate(plan, AFTER)
    assert not verdict.success and verdict.reason == "The banana is upside down."


def test_a_failing_predicate_is_never_asked_about(server):
    clause = {"pred": "in", "objects": ["banana"], "container": "red_plate"}
    plan = Plan(steps=(), expected_outcome="x", unchecked="the banana lies flat", goal=(clause,))
    verdict = brain(server).evaluate(plan, BEFORE)
    assert not verdict.success and "banana is not in the red plate" in verdict.reason
    assert server.requests == []


@pytest.mark.parametrize(
    "bad",
    [
        '{"steps": ' + "[" * 100_000,
        json.dumps({"steps": [{"skill": "x" * 1_000_000, "args": []}], "goal": [], "message": ""}),
        "{" * 30_000,
    ],
)
def test_huge_and_deeply_nested_replies_get_a_short_correction(server, bad):
    server.enqueue(bad)
    server.enqueue(BANANA_PLAN)
    plan = brain(server).plan("Put the banana on the red plate.", BEFORE)
    assert plan.steps
    correction = last_user(server)
    assert len(correction) < 400 and "could not be used" in correction
    echoed = server.requests[-1]["body"]["messages"][2]["content"]
    assert len(echoed) <= 2000


def test_a_reply_unusable_twice_is_a_one_line_brain_error(server):
    server.enqueue(json.dumps({"steps": [{"skill": "y" * 1_000_000}]}))
    server.enqueue("[" * 50_000)
    with pytest.raises(BrainError) as info:
        brain(server).plan("Put the banana on the red plate.", BEFORE)
    assert "\n" not in str(info.value) and len(str(info.value)) < 400
