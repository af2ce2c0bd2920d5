"""`[agent] brain = "auto"`: the rules brain first, the LLM for what its parser cannot read."""

from __future__ import annotations

import json

from pfea_cli.agent.auto_brain import AutoBrain
from pfea_cli.agent.llm import OpenAIChat
from pfea_cli.agent.openai_brain import OpenAIBrain
from pfea_cli.agent.rules import RulesBrain
from pfea_cli.config import Config, LlmSettings, replace
from pfea_cli.messages import ObjectView, Observation
from pfea_cli.rigs.session import make_brain
from tests.support.chat_server import ChatServer

BANANA = ObjectView(
    "banana", "banana", "fruit", "yellow", (0.5, 0.2, 0.02), (0.45, 0.17, 0.0), (0.55, 0.23, 0.04)
)
PLATE = ObjectView("red_plate", "red plate", "plate", "red",
                   (0.4, -0.25, 0.01), (0.3, -0.35, 0.0), (0.5, -0.15, 0.02),
                   attributes={"container": "plate"})  # fmt: skip
SCENE = Observation(objects=(BANANA, PLATE))
PLAN = json.dumps({
    "steps": [{"skill": "pick_place", "args": ["banana", "red plate"]}],
    "goal": [{"pred": "in", "objects": ["banana"], "target": "red plate"}],
    "message": "",
})  # fmt: skip
SLANG = "Yeet the banana onto the red plate"
"""'yeet' is no word the rules parser knows: it cannot account for every phrase."""


def settings(server: ChatServer) -> LlmSettings:
    return LlmSettings(base_url=server.base_url, model="qwen-test", vision=False, timeout_s=2.0,
                       max_retries=0)  # fmt: skip


def auto(server: ChatServer) -> AutoBrain:
    cfg = Config(llm=settings(server))
    return AutoBrain(RulesBrain(), OpenAIBrain(cfg, OpenAIChat(cfg.llm, env={})), "qwen-test")


def test_what_the_rules_understand_never_reaches_the_llm(server):
    brain = auto(server)
    plan = brain.plan("Put the banana on the red plate.", SCENE)
    assert plan.steps and not plan.note
    assert brain.active is brain.rules and server.requests == []


def test_words_the_rules_cannot_read_go_to_the_llm_and_the_reply_says_so(server):
    server.enqueue(PLAN)
    brain = auto(server)
    plan = brain.plan(SLANG, SCENE)
    assert [s.args for s in plan.steps] == [("banana", "red plate")]
    assert "did not understand" in plan.note and "qwen-test planned it" in plan.note
    assert brain.active is brain.llm and len(server.requests) == 1
    program = brain.convert(plan.steps[0], 0, SCENE)  # grounded: still no converter call
    assert program.source == 'vlamove.pick_place("banana", "red plate")'
    assert len(server.requests) == 1


def test_an_unavailable_llm_leaves_the_rules_answer_and_says_so(server):
    server.enqueue_status(503)
    brain = auto(server)
    plan = brain.plan(SLANG, SCENE)
    assert plan.refused and "yeet" in plan.message
    assert plan.note.startswith("The LLM is unavailable")
    assert brain.active is brain.rules
    again = brain.plan(SLANG, SCENE)  # not asked again for a while
    assert again.refused and len(server.requests) == 1


def test_an_llm_without_a_plan_leaves_the_rules_question(server):
    server.enqueue(json.dumps({"steps": [], "goal": [], "message": "I can't do that."}))
    plan = auto(server).plan(SLANG, SCENE)
    assert plan.refused and "yeet" in plan.message and not plan.note


def test_auto_is_the_rules_brain_without_a_configured_llm(monkeypatch):
    monkeypatch.delenv("PFEA_LLM_API_KEY", raising=False)
    assert Config().agent.brain == "auto"
    assert isinstance(make_brain(Config()), RulesBrain)  # remote default, no key: not configured


def test_auto_uses_a_configured_llm(server, monkeypatch):
    cfg = Config(llm=settings(server))
    brain = make_brain(cfg)
    assert isinstance(brain, AutoBrain) and brain.name == "auto"
    monkeypatch.setenv("PFEA_LLM_API_KEY", "sk-test")
    remote = replace(cfg, "llm", base_url="https://api.example.com/v1")
    assert isinstance(make_brain(remote), AutoBrain)
