"""`pfea doctor`'s LLM checks against the loopback chat-completions server: a model list, a
1-token round trip and an image that go through, and each way it fails (down, 401, unknown
model, image refused, no key)."""

from __future__ import annotations

import socket

from pfea_cli.config import Config, replace
from pfea_cli.doctor import llm
from pfea_cli.doctor.report import Context


def _cfg(base_url: str, **llm_changes) -> Config:
    cfg = replace(Config(), "agent", brain="openai")
    return replace(cfg, "llm", base_url=base_url, model="scripted", **llm_changes)


def _by_name(checks):
    return {c.name: c for c in checks}


def test_a_working_endpoint_lists_models_answers_and_takes_an_image(server) -> None:
    server.models = ["other", "scripted"]
    server.enqueue("OK")
    server.enqueue("red")
    c = _by_name(llm.checks(Context(_cfg(server.base_url), env={})))
    assert [x.status for x in c.values()] == ["ok"] * 4, c
    assert "this machine" in c["api key"].found
    assert "2 models (other, scripted); 'scripted' among them" in c["models"].found
    assert c["round trip"].found.startswith("1-token reply from scripted in ")
    assert c["round trip"].data["latency_s"] > 0
    chat, image = server.requests
    assert chat["body"]["max_tokens"] == 1 and image["body"]["max_tokens"] == 1
    parts = image["body"]["messages"][0]["content"]
    assert parts[1]["image_url"]["url"].startswith("data:image/png;base64,")


def test_the_key_is_sent_and_a_wrong_one_is_a_401_naming_the_variable(server) -> None:
    server.api_key = "sk-right"
    cfg = _cfg(server.base_url, api_key_env="MY_KEY")
    c = _by_name(llm.checks(Context(cfg, env={"MY_KEY": "sk-wrong"})))
    assert c["api key"].status == "ok" and "$MY_KEY is set (8 characters)" in c["api key"].found
    assert "sk-wrong" not in c["api key"].found
    assert c["models"].status == "fail" and "HTTP 401" in c["models"].found
    assert c["models"].fix == "check the API key in $MY_KEY"
    assert c["round trip"].status == "fail" and c["round trip"].fix == c["models"].fix

    server.enqueue("OK")
    server.enqueue("OK")
    c = _by_name(llm.checks(Context(cfg, env={"MY_KEY": "sk-right"})))
    assert c["models"].status == "ok" and c["round trip"].status == "ok"
    assert server.requests[-1]["headers"]["authorization"] == "Bearer sk-right"


def test_an_unknown_model_is_a_cross_naming_the_ones_there_are(server) -> None:
    server.models = ["glm-4v-plus", "glm-4-flash"]
    server.enqueue_status(404, "The model `scripted` does not exist")
    c = _by_name(llm.checks(Context(_cfg(server.base_url), env={})))
    assert c["models"].status == "fail"
    assert c["models"].fix == "set [llm] model to one of: glm-4v-plus, glm-4-flash"
    assert c["round trip"].status == "fail" and "does not exist" in c["round trip"].found
    assert c["round trip"].fix == "set [llm] model"
    assert c["image"].status == "skip"


def test_a_model_missing_from_the_list_that_answers_is_only_a_warning(server) -> None:
    server.models = ["something-else"]
    server.enqueue("OK")
    c = _by_name(llm.checks(Context(_cfg(server.base_url, vision=False), env={})))
    assert c["models"].status == "warn" and "but it answers" in c["models"].found
    assert c["round trip"].status == "ok" and c["image"].status == "skip"


def test_an_endpoint_that_refuses_images(server) -> None:
    server.enqueue("OK")
    server.enqueue_status(400, "this model does not support image input")
    c = _by_name(llm.checks(Context(_cfg(server.base_url), env={})))
    assert c["round trip"].status == "ok"
    assert c["image"].status == "fail" and "does not support image" in c["image"].found
    assert "[llm] vision = false" in c["image"].fix


def test_a_server_that_is_down() -> None:
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    c = _by_name(llm.checks(Context(_cfg(f"http://127.0.0.1:{port}/v1"), env={})))
    assert c["models"].status == "fail" and "nothing answers at" in c["models"].found
    assert "refused" in c["models"].found.lower()
    assert c["models"].fix == "start the server, or fix [llm] base_url"
    assert c["round trip"].status == "skip"


def test_no_key_for_a_hosted_endpoint_sends_nothing() -> None:
    cfg = replace(Config(), "agent", brain="openai")  # the default: open.bigmodel.cn, GLM-4V
    (c,) = llm.checks(Context(cfg, env={}))
    assert c.status == "fail" and c.fix.startswith("export PFEA_LLM_API_KEY=<your API key")


def test_the_rules_brain_needs_no_llm_unless_asked(server) -> None:
    (c,) = llm.checks(Context(replace(Config(), "agent", brain="rules"), env={}))
    assert c.status == "skip" and '[agent] brain = "rules"' in c.found
    (c,) = llm.checks(Context(Config(), env={}))  # auto, and no key for the hosted default
    assert c.status == "skip" and "[llm] is not configured" in c.found
    cfg = replace(Config(), "llm", base_url=server.base_url, model="scripted")
    asked = llm.checks(Context(cfg, explicit=frozenset({"llm"}), env={}))
    assert [c.needed for c in asked] == [False] * len(asked)
    assert not any(c.status == "fail" for c in asked)  # unused: a failure is only a '!'
