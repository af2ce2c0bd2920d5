"""OpenAIChat against a loopback chat-completions server: replies, images, retries, failures."""

from __future__ import annotations

import base64
import json
import time

import cv2
import numpy as np
import pytest

from pfea_cli.agent.brain import BrainError
from pfea_cli.agent.llm import (
    ChatMessage,
    LlmCancelled,
    LlmError,
    LlmUnavailable,
    OpenAIChat,
    image_data_url,
    is_loopback,
    llm_configured,
    resolve_api_key,
    server_caps,
)
from pfea_cli.config import LlmSettings
from tests.support.chat_server import ChatServer


def settings(server: ChatServer, **changes) -> LlmSettings:
    base = dict(
        base_url=server.base_url,
        model="glm-4v-plus",
        api_key_env="PFEA_TEST_LLM_KEY",
        timeout_s=2.0,
        max_retries=2,
        backoff_s=0.01,
    )
    base.update(changes)
    return LlmSettings(**base)


def chat(server: ChatServer, env=None, **changes) -> tuple[OpenAIChat, list[float]]:
    waits: list[float] = []
    return OpenAIChat(settings(server, **changes), env=env or {}, sleep=waits.append), waits


def test_reply_text_and_request_shape(server):
    server.enqueue('{"ok": true}')
    model, _ = chat(server, env={"PFEA_TEST_LLM_KEY": "sk-test"})
    text = model.complete([ChatMessage("user", "hello")], json_mode=True)
    assert text == '{"ok": true}'
    (req,) = server.requests
    assert req["path"] == "/v1/chat/completions"
    assert req["headers"]["authorization"] == "Bearer sk-test"
    body = req["body"]
    assert body["model"] == "glm-4v-plus"
    assert body["messages"] == [{"role": "user", "content": "hello"}]
    assert body["response_format"] == {"type": "json_object"}
    assert body["temperature"] == 0.0


def test_no_response_format_unless_json_mode(server):
    server.enqueue("hi")
    model, _ = chat(server)
    model.complete([ChatMessage("user", "hello")])
    assert "response_format" not in server.requests[0]["body"]


def test_image_is_sent_as_png_data_url(server):
    rgb = np.zeros((8, 12, 3), np.uint8)
    rgb[..., 0] = 255  # pure red in RGB order
    server.enqueue("seen")
    model, _ = chat(server)
    model.complete([ChatMessage("user", "what is this?", images=(rgb,))])
    content = server.requests[0]["body"]["messages"][0]["content"]
    assert content[0] == {"type": "text", "text": "what is this?"}
    url = content[1]["image_url"]["url"]
    assert url.startswith("data:image/png;base64,")
    png = np.frombuffer(base64.b64decode(url.split(",", 1)[1]), np.uint8)
    decoded = cv2.cvtColor(cv2.imdecode(png, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
    assert decoded.shape == (8, 12, 3)
    assert (decoded == rgb).all()


def test_image_data_url_rejects_non_images():
    with pytest.raises(ValueError, match="uint8"):
        image_data_url(np.zeros((4, 4), np.float32))


def test_http_500_then_good_reply_is_retried(server):
    server.enqueue_status(500)
    server.enqueue_status(503)
    server.enqueue("recovered")
    model, waits = chat(server, backoff_s=0.5)
    assert model.complete([ChatMessage("user", "x")]) == "recovered"
    assert len(server.requests) == 3
    assert waits == [0.5, 1.0]  # exponential backoff


def test_timeouts_exhaust_retries_then_unavailable(server):
    for _ in range(3):
        server.enqueue_delay(1.5)
    model, waits = chat(server, timeout_s=0.3, max_retries=2)
    started = time.perf_counter()
    with pytest.raises(LlmUnavailable) as info:
        model.complete([ChatMessage("user", "x")])
    assert time.perf_counter() - started < 5
    message = str(info.value)
    assert "3 attempt(s)" in message and "no reply within 0.3s" in message
    assert "\n" not in message
    assert len(waits) == 2
    assert isinstance(info.value, BrainError)


def test_dropped_connection_is_retried(server):
    server.enqueue_drop()
    server.enqueue("after drop")
    model, _ = chat(server)
    assert model.complete([ChatMessage("user", "x")]) == "after drop"


def test_unreachable_server_is_unavailable(server):
    port = server.base_url.rsplit(":", 1)[1].split("/")[0]
    server.__exit__()
    model = OpenAIChat(
        settings(server, base_url=f"http://127.0.0.1:{port}/v1", max_retries=1),
        env={},
        sleep=lambda s: None,
    )
    with pytest.raises(LlmUnavailable, match="cannot connect"):
        model.complete([ChatMessage("user", "x")])


def test_client_errors_are_not_retried_and_name_the_fix(server):
    server.enqueue_status(401, "invalid api key")
    model, waits = chat(server, env={"PFEA_TEST_LLM_KEY": "bad"})
    with pytest.raises(LlmError) as info:
        model.complete([ChatMessage("user", "x")])
    assert not isinstance(info.value, LlmUnavailable)
    assert "HTTP 401" in str(info.value) and "PFEA_TEST_LLM_KEY" in str(info.value)
    assert waits == [] and len(server.requests) == 1


def test_image_rejection_suggests_turning_vision_off(server):
    server.enqueue_status(400, "model does not support image input")
    model, _ = chat(server)
    with pytest.raises(LlmError, match="vision = false"):
        model.complete([ChatMessage("user", "x")])  # no image sent: nothing to drop, a rejection


def test_garbage_body_is_an_error(server):
    server.enqueue_raw(b"<html>not json</html>")
    model, _ = chat(server)
    with pytest.raises(LlmError):
        model.complete([ChatMessage("user", "x")])


def test_empty_queue_fails_loudly(server):
    model, _ = chat(server)
    with pytest.raises(LlmError, match="no reply queued"):
        model.complete([ChatMessage("user", "x")])


def test_missing_key_names_the_variable_for_remote_servers():
    s = LlmSettings(base_url="https://open.bigmodel.cn/api/paas/v4/", api_key_env="MY_GLM_KEY")
    with pytest.raises(LlmError) as info:
        resolve_api_key(s, env={})
    assert "MY_GLM_KEY" in str(info.value) and "\n" not in str(info.value)
    assert resolve_api_key(s, env={"MY_GLM_KEY": " k "}) == "k"


@pytest.mark.parametrize(
    "url",
    ["http://127.0.0.1:11434/v1", "http://localhost:8080/v1", "http://[::1]:8000/v1"],
)
def test_local_servers_need_no_key(url):
    assert is_loopback(url)
    assert resolve_api_key(LlmSettings(base_url=url, api_key_env="UNSET_KEY_VAR"), env={})


def test_remote_hosts_are_not_loopback():
    assert not is_loopback("https://api.deepseek.com/v1")
    assert not is_loopback("http://10.0.0.5:8000/v1")


def test_request_json_is_what_the_sdk_sent(server):
    # the recorded body is the parsed JSON the server received, not a client-side copy
    server.enqueue("x")
    model, _ = chat(server)
    model.complete([ChatMessage("system", "be brief"), ChatMessage("user", "x")])
    assert json.dumps(server.requests[0]["body"]["messages"]) == json.dumps(
        [{"role": "system", "content": "be brief"}, {"role": "user", "content": "x"}]
    )


# ------------------------------------------------------------------ structured output, per server

SCHEMA = {"type": "object", "properties": {"ok": {"type": "boolean"}}, "required": ["ok"]}


def formats(server: ChatServer) -> list:
    return [r["body"].get("response_format") for r in server.requests]


def test_json_schema_is_sent_when_the_server_takes_it(server):
    server.enqueue('{"ok": true}')
    model, _ = chat(server)
    assert (
        model.complete([ChatMessage("user", "x")], schema=SCHEMA, role="planner") == '{"ok": true}'
    )
    (fmt,) = formats(server)
    assert fmt == {"type": "json_schema", "json_schema": {"name": "pfea_planner", "schema": SCHEMA}}
    assert server.requests[0]["body"]["max_tokens"] == 512  # [llm] max_reply_tokens
    assert server_caps(model.settings).confirmed
    assert model.calls[0].structured == "json_schema" and model.calls[0].role == "planner"


def test_llama_cpp_python_rejection_falls_back_to_its_schema_form_once_per_server(server):
    server.reject_formats({"json_schema"})  # HTTP 500 "literal_error ... response_format"
    server.enqueue('{"ok": true}')
    server.enqueue('{"ok": false}')
    model, waits = chat(server)
    assert model.complete([ChatMessage("user", "x")], schema=SCHEMA) == '{"ok": true}'
    assert [f["type"] for f in formats(server)] == ["json_schema", "json_object"]
    assert formats(server)[1]["schema"] == SCHEMA and waits == []  # no back-off, no retry spent
    again, _ = chat(server)  # a new client for the same server: no second detection
    again.complete([ChatMessage("user", "y")], schema=SCHEMA)
    assert formats(server)[2] == {"type": "json_object", "schema": SCHEMA}
    assert len(server.requests) == 3


def test_a_server_without_structured_output_gets_plain_requests(server):
    server.reject_formats({"json_schema", "json_object+schema", "json_object"}, 400,
                          "response_format is not supported")  # fmt: skip
    server.enqueue("plain")
    model, _ = chat(server)
    assert model.complete([ChatMessage("user", "x")], schema=SCHEMA) == "plain"
    assert formats(server) == [
        formats(server)[0],
        formats(server)[1],
        {"type": "json_object"},
        None,
    ]
    assert server_caps(model.settings).structured == "off"


def test_a_forced_format_is_not_downgraded(server):
    server.reject_formats({"json_schema"}, 400, "response_format json_schema unsupported")
    model, _ = chat(server, structured="json_schema")
    with pytest.raises(LlmError, match="HTTP 400"):
        model.complete([ChatMessage("user", "x")], schema=SCHEMA)
    assert len(server.requests) == 1


def test_off_sends_no_response_format(server):
    server.enqueue("x")
    model, _ = chat(server, structured="off")
    model.complete([ChatMessage("user", "x")], schema=SCHEMA)
    assert formats(server) == [None]


def test_unknown_structured_value_names_the_choices(server):
    with pytest.raises(LlmError, match="auto, json_schema, json_object, off"):
        chat(server, structured="grammar")


def test_a_rejected_image_is_dropped_once_per_server(server, caplog):
    server.reject_images()
    server.enqueue("seen as text")
    server.enqueue("second")
    rgb = np.zeros((4, 4, 3), np.uint8)
    model, _ = chat(server)
    with caplog.at_level("WARNING"):
        assert model.complete([ChatMessage("user", "look", (rgb,))]) == "seen as text"
    assert isinstance(server.requests[0]["body"]["messages"][0]["content"], list)
    assert server.requests[1]["body"]["messages"][0]["content"] == "look"
    notes = [r.message for r in caplog.records if "does not take images" in r.message]
    assert len(notes) == 1 and "\n" not in notes[0]
    model.complete([ChatMessage("user", "again", (rgb,))])
    assert len(server.requests) == 3  # the second call went text-only at once
    assert server.requests[2]["body"]["messages"][0]["content"] == "again"


# ------------------------------------------------------------------ deadline, cancel, shapes


def test_a_trickling_server_cannot_outlast_the_deadline(server):
    server.enqueue_trickle(30.0, every_s=0.2)  # a byte every 0.2 s: no read ever times out
    model, _ = chat(server, timeout_s=1.0, deadline_s=1.5, max_retries=0)
    started = time.perf_counter()
    with pytest.raises(LlmUnavailable, match="deadline_s = 1.5s"):
        model.complete([ChatMessage("user", "x")])
    assert time.perf_counter() - started < 3.0


def test_retries_stop_at_the_deadline(server):
    for _ in range(5):
        server.enqueue_delay(2.0)
    model, waits = chat(server, timeout_s=0.4, deadline_s=1.0, max_retries=4, backoff_s=0.1)
    started = time.perf_counter()
    with pytest.raises(LlmUnavailable):
        model.complete([ChatMessage("user", "x")])
    assert time.perf_counter() - started < 2.0
    assert len(server.requests) <= 3


def test_cancel_ends_a_call_in_flight(server):
    import threading

    server.enqueue_delay(5.0)
    model, _ = chat(server, timeout_s=10.0)
    threading.Timer(0.3, model.cancel).start()
    started = time.perf_counter()
    with pytest.raises(LlmCancelled):
        model.complete([ChatMessage("user", "x")])
    assert time.perf_counter() - started < 2.0


def completion(**fields) -> bytes:
    body = {"id": "x", "object": "chat.completion", "created": 0, "model": "m"}
    return json.dumps({**body, **fields}).encode()


@pytest.mark.parametrize(
    "body",
    [
        completion(choices="abc"),
        completion(choices=[]),
        completion(choices=[{"index": 0, "finish_reason": "stop"}]),
        completion(choices=[{"index": 0, "message": None, "finish_reason": "stop"}]),
        completion(choices=[{"index": 0, "message": {"role": "assistant", "content": 12345}}]),
        completion(choices=[{"index": 0, "message": "hello"}]),
        completion(),
    ],
)
def test_replies_of_the_wrong_shape_are_one_line_errors(server, body):
    server.enqueue_raw(body)
    model, _ = chat(server)
    with pytest.raises(LlmError) as info:
        model.complete([ChatMessage("user", "x")])
    assert "\n" not in str(info.value) and len(str(info.value)) < 300


def test_content_as_a_list_of_parts_is_joined(server):
    parts = [{"type": "text", "text": '{"ok": '}, {"type": "text", "text": "true}"}]
    message = {"role": "assistant", "content": parts}
    server.enqueue_raw(completion(choices=[{"index": 0, "message": message}]))
    model, _ = chat(server)
    assert model.complete([ChatMessage("user", "x")]) == '{"ok": true}'


def test_null_content_is_an_empty_reply(server):
    message = {"role": "assistant", "content": None}
    server.enqueue_raw(completion(choices=[{"index": 0, "message": message}]))
    model, _ = chat(server)
    assert model.complete([ChatMessage("user", "x")]) == ""


def test_cached_tokens_are_read_from_usage_or_llama_cpp_timings(server):
    server.enqueue("a", usage={"prompt_tokens": 900, "completion_tokens": 5,
                               "prompt_tokens_details": {"cached_tokens": 700}})  # fmt: skip
    server.enqueue("b", extra={"timings": {"cache_n": 650, "prompt_n": 250}})
    server.enqueue("c")
    model, _ = chat(server)
    for _ in range(3):
        model.complete([ChatMessage("user", "x")])
    assert [c.cached_tokens for c in model.calls] == [700, 650, None]
    assert model.calls[0].prompt_tokens == 900 and model.calls[0].completion_tokens == 5


def test_llm_configured_means_a_request_could_be_sent():
    assert llm_configured(LlmSettings(base_url="http://127.0.0.1:8765/v1"), env={})
    remote = LlmSettings(base_url="https://open.bigmodel.cn/api/paas/v4/")
    assert not llm_configured(remote, env={})
    assert llm_configured(remote, env={"PFEA_LLM_API_KEY": "k"})
