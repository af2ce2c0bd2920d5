"""The openai brain end to end over HTTP: OpenAIChat -> loopback chat-completions server."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pfea_cli.agent.brain import BrainError
from pfea_cli.agent.llm import LlmUnavailable, OpenAIChat
from pfea_cli.agent.openai_brain import OpenAIBrain, extract_json
from pfea_cli.config import Config, LlmSettings, replace
from pfea_cli.messages import ObjectView, Observation, Plan, SkillResult, Step
from pfea_cli.skills.sandbox import run_program
from tests.support.chat_server import ChatServer

GOOD_PLAN = {
    "objects": [{"label": "apple"}, {"label": "red plate"}],
    "steps": [
        {"text": "Put the apple on the red plate.", "skill": "pick_place",
         "args": ["apple", "red plate"]},
        {"text": "Put the banana on the red plate.", "skill": "vlamove.pick_place",
         "args": ["banana", "red plate"]},
    ],
    "expected_outcome": "The apple and the banana are on the red plate.",
    "message": "",
}  # fmt: skip
STEP = Step("Put the apple on the red plate.", "pick_place", ("apple", "red plate"))
WORDS = Step("Put the apple on the red plate.")
"""A step in words only: the converter LLM is asked for its code."""
HOSTILE_CODE = [
    "__import__('os').system('touch /tmp/pwned')",
    "vlamove.__class__.__bases__[0].__subclasses__()",
    "vlamove.arm.move_to(0, 0, 0)",
    "open('/etc/passwd').read()",
    "for i in range(99):\n    vlamove.home()",
    "while True:\n    vlamove.home()",
    "getattr(vlamove, 'home')()",
]


def observation(with_image: bool = True) -> Observation:
    rgb = np.full((6, 8, 3), 200, np.uint8) if with_image else None
    return Observation(
        objects=(
            ObjectView("apple", "apple", "fruit", "red",
                       (0.6, -0.1, 0.04), (0.57, -0.13, 0.0), (0.63, -0.07, 0.08)),
            ObjectView("banana", "banana", "fruit", "yellow",
                       (0.5, 0.2, 0.02), (0.45, 0.17, 0.0), (0.55, 0.23, 0.04)),
            ObjectView("red_plate", "red plate", "plate", "red",
                       (0.4, -0.25, 0.01), (0.3, -0.35, 0.0), (0.5, -0.15, 0.02),
                       attributes={"container": "plate"}),
        ),
        rgb=rgb,
    )  # fmt: skip


def brain(server: ChatServer, *, vision: bool = True, prompted: bool = True, **llm) -> OpenAIBrain:
    settings = LlmSettings(
        base_url=server.base_url,
        model="glm-4v-plus",
        vision=vision,
        timeout_s=llm.pop("timeout_s", 2.0),
        max_retries=llm.pop("max_retries", 1),
        backoff_s=0.01,
    )
    cfg = replace(Config(llm=settings), "agent", prompted=prompted, brain="openai")
    return OpenAIBrain(cfg, OpenAIChat(settings, env={}, sleep=lambda s: None))


def sent(server: ChatServer, i: int = -1) -> list[dict]:
    return server.requests[i]["body"]["messages"]


def text_of(message: dict) -> str:
    content = message["content"]
    return content if isinstance(content, str) else content[0]["text"]


def prompt_of(server: ChatServer, i: int = -1) -> str:
    """The system and first user message of request `i`: the prompt as the model read it."""
    return "\n".join(text_of(m) for m in sent(server, i)[:2])


def has_image(messages: list[dict]) -> bool:
    return any(
        isinstance(m["content"], list) and any(p["type"] == "image_url" for p in m["content"])
        for m in messages
    )


class RecordingSkills:
    def __init__(self) -> None:
        self.calls: list[str] = []

    def __getattr__(self, name: str):
        def skill(*args):
            self.calls.append(name)
            return SkillResult(name, args, True, f"did {name}")

        return skill


def test_good_plan(server):
    server.enqueue(json.dumps(GOOD_PLAN))
    plan = brain(server).plan("Put all the fruits on the red plate.", observation())
    assert [s.skill for s in plan.steps] == ["pick_place", "pick_place"]
    assert plan.steps[1].args == ("banana", "red plate")
    assert plan.expected_outcome == "The apple and the banana are on the red plate."
    assert not plan.refused
    system, user = sent(server)
    assert system["role"] == "system" and user["role"] == "user"
    assert "Put all the fruits on the red plate." in text_of(user)
    assert "apple: fruit, red" in text_of(user)


def test_plan_read_from_fences_and_prose(server):
    server.enqueue("Sure! Here is the plan:\n```json\n" + json.dumps(GOOD_PLAN) + "\n```\nDone.")
    assert len(brain(server).plan("fruits on the plate", observation()).steps) == 2


def test_refusal_plan_carries_the_message(server):
    server.enqueue('{"objects": [], "steps": [], "expected_outcome": "", '
                   '"message": "I don\'t see a pear."}')  # fmt: skip
    plan = brain(server).plan("Put the pear in the bowl", observation())
    assert plan.refused and plan.message == "I don't see a pear."


def test_malformed_json_then_good_is_retried_with_the_reason(server):
    server.enqueue('{"steps": [ {"text": "Put the apple')
    server.enqueue(json.dumps(GOOD_PLAN))
    plan = brain(server).plan("fruits on the plate", observation())
    assert len(plan.steps) == 2
    retry = sent(server)
    assert [m["role"] for m in retry] == ["system", "user", "assistant", "user"]
    assert retry[2]["content"] == '{"steps": [ {"text": "Put the apple'
    assert "invalid JSON" in retry[3]["content"] and "starting with {" in retry[3]["content"]


def test_wrong_shape_then_good(server):
    server.enqueue('{"steps": [{"text": "Fly away.", "skill": "teleport", "args": []}], '
                   '"expected_outcome": "gone"}')  # fmt: skip
    server.enqueue(json.dumps(GOOD_PLAN))
    brain(server).plan("fruits on the plate", observation())
    assert '"teleport" is not a skill' in sent(server)[3]["content"]


def test_malformed_twice_is_a_brain_error(server):
    server.enqueue("I think you should move the apple.")
    server.enqueue("{not json either")
    with pytest.raises(BrainError) as info:
        brain(server).plan("fruits on the plate", observation())
    message = str(info.value)
    assert "planner" in message and "unusable twice" in message and "\n" not in message
    assert len(server.requests) == 2


def test_http_500_then_good_plan(server):
    server.enqueue_status(500)
    server.enqueue(json.dumps(GOOD_PLAN))
    assert len(brain(server).plan("fruits on the plate", observation()).steps) == 2
    assert len(server.requests) == 2


def test_timeouts_end_in_llm_unavailable(server):
    server.enqueue_delay(1.0)
    server.enqueue_delay(1.0)
    with pytest.raises(LlmUnavailable) as info:
        brain(server, timeout_s=0.2, max_retries=1).plan("fruits on the plate", observation())
    assert isinstance(info.value, BrainError)
    assert len(server.requests) == 2


@pytest.mark.parametrize("vision", [True, False])
def test_image_attached_iff_vision(server, vision):
    b = brain(server, vision=vision)
    server.enqueue(json.dumps(GOOD_PLAN))
    b.plan("fruits on the plate", observation())
    assert has_image(sent(server)) is vision
    server.enqueue('{"complete": true, "reason": "both are on the plate"}')
    b.evaluate(Plan(steps=(STEP,), expected_outcome="both on the plate"), observation())
    assert has_image(sent(server)) is vision
    server.enqueue('{"code": "vlamove.home()", "reply": "ok"}')
    b.convert(Step("Go home."), 0, observation())
    assert not has_image(sent(server))  # the converter is text-only


def test_no_image_when_observation_has_none(server):
    server.enqueue(json.dumps(GOOD_PLAN))
    brain(server, vision=True).plan("fruits on the plate", observation(with_image=False))
    assert not has_image(sent(server))


def test_prompted_includes_examples_unprompted_does_not(server):
    server.enqueue(json.dumps(GOOD_PLAN))
    server.enqueue(json.dumps(GOOD_PLAN))
    brain(server, prompted=True).plan("fruits on the plate", observation())
    brain(server, prompted=False).plan("fruits on the plate", observation())
    assert "## Examples" in prompt_of(server, 0)
    assert "## Examples" not in prompt_of(server, 1)


def test_convert_good_program(server):
    server.enqueue('{"code": "vlamove.pick_place(\\"apple\\", \\"red plate\\")", '
                   '"reply": "I put the apple on the red plate."}')  # fmt: skip
    program = brain(server).convert(WORDS, 3, observation(), feedback="the apple rolled off")
    assert program.step_index == 3
    assert program.source == 'vlamove.pick_place("apple", "red plate")'
    assert program.reply == "I put the apple on the red plate."
    prompt = prompt_of(server)
    assert "the apple rolled off" in prompt and "## Step 4" in prompt


@pytest.mark.parametrize(
    "reply",
    [
        '```python\nvlamove.pick_place("apple", "red plate")\n```',
        'Here you go:\n```python\nvlamove.pick_place("apple", "red plate")\n```\nThat is all.',
        'vlamove.pick_place("apple", "red plate")',
    ],
)
def test_convert_accepts_a_bare_program(server, reply):
    server.enqueue(reply)
    program = brain(server).convert(WORDS, 0, observation())
    assert program.source == 'vlamove.pick_place("apple", "red plate")'
    assert program.reply == ""


@pytest.mark.parametrize("code", HOSTILE_CODE)
def test_hostile_code_is_rejected_and_nothing_runs(server, code):
    server.enqueue(json.dumps({"code": code, "reply": "done"}))
    server.enqueue(json.dumps({"code": code, "reply": "done"}))
    skills = RecordingSkills()
    with pytest.raises(BrainError, match="converter"):
        program = brain(server).convert(WORDS, 0, observation())
        run_program(program.source, skills)  # the loop's next move; never reached
    assert skills.calls == []
    assert "the code was rejected" in sent(server)[3]["content"]


def test_hostile_code_then_good_code_runs_only_the_good_one(server):
    server.enqueue(json.dumps({"code": HOSTILE_CODE[0], "reply": "done"}))
    server.enqueue(json.dumps({"code": 'vlamove.pick_place("apple", "red plate")',
                               "reply": "I put the apple on the red plate."}))  # fmt: skip
    program = brain(server).convert(WORDS, 0, observation())
    skills = RecordingSkills()
    results = run_program(program.source, skills)
    assert skills.calls == ["pick_place"] and results[0].ok


def test_evaluate_not_complete_with_reason(server):
    server.enqueue('Looking at the image: {"complete": "false", '
                   '"reason": "the banana is still on the table"}')  # fmt: skip
    plan = Plan(steps=(STEP,), expected_outcome="The banana is on the red plate.")
    verdict = brain(server).evaluate(plan, observation())
    assert verdict.success is False and verdict.reason == "the banana is still on the table"
    assert "## Expected outcome\nThe banana is on the red plate." in prompt_of(server)


def test_evaluate_malformed_then_good(server):
    server.enqueue('{"complete": "maybe"}')
    server.enqueue('{"complete": true, "reason": "it is on the plate"}')
    plan = Plan(steps=(STEP,), expected_outcome="The apple is on the red plate.")
    assert brain(server).evaluate(plan, observation()).success is True
    assert '"complete" must be true or false' in sent(server)[3]["content"]


def test_extract_json_skips_braces_in_prose():
    assert extract_json('Use {braces} wisely: {"complete": true}') == {"complete": True}


def test_from_config_names_the_missing_key_variable(monkeypatch):
    monkeypatch.delenv("PFEA_LLM_API_KEY", raising=False)
    with pytest.raises(BrainError, match="PFEA_LLM_API_KEY"):
        OpenAIBrain.from_config(Config())  # default base_url is Zhipu's remote API
