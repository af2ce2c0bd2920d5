"""The ChatModel protocol and one OpenAI-compatible client for every hosted or local LLM/VLM.

`OpenAIChat` speaks chat completions through the `openai` SDK to any compatible endpoint: Zhipu
GLM-4V (the paper's model), DeepSeek, OpenAI, Gemini's compatibility endpoint, Ollama, vLLM,
llama.cpp server. Retries are ours, not the SDK's, so their number and backoff come from
`[llm]`, and every call has a total deadline (`deadline_s`, retries included) and can be
cancelled (`cancel()`, a spoken "stop"). Every failure ends as one of three errors with a one-line
message: `LlmUnavailable` (unreachable, kept failing, or past the deadline; the loop may fall back
to another brain), `LlmError` (it answered, but refused the request or sent something unusable:
fix the key, model or settings) and `LlmCancelled`.

What a server accepts is found once per server (base_url + model) and remembered for the process
(`server_caps`): the strongest structured-output form it takes (response_format json_schema,
llama-cpp-python's json_object + schema, json_object, none) and whether it reads images. A
rejection of either is not an error: the request is sent again in the weaker form, once.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

from pfea_cli.agent.brain import BrainError
from pfea_cli.agent.llm_wire import (
    LOCAL_PLACEHOLDER_KEY,
    ChatMessage,
    LlmError,
    error_detail,
    image_data_url,
    is_loopback,
    llm_configured,
    reply_text,
    resolve_api_key,
    to_openai_messages,
    usage_of,
)
from pfea_cli.config import LlmSettings

__all__ = [
    "LOCAL_PLACEHOLDER_KEY", "STRUCTURED", "CallStats", "ChatMessage", "ChatModel", "LlmCancelled",
    "LlmError", "LlmUnavailable", "OpenAIChat", "image_data_url", "is_loopback", "llm_configured",
    "forget_servers", "resolve_api_key", "server_caps", "to_openai_messages", "usage_summary",
]  # fmt: skip

log = logging.getLogger(__name__)

MAX_BACKOFF_S = 30.0
"""Upper bound on one wait between retries, however many retries are configured."""
POLL_S = 0.05
"""How often a waiting call looks at its deadline and the cancel flag, seconds."""
STRUCTURED = ("auto", "json_schema", "json_object", "off")
"""Values of [llm] structured."""
LADDER = ("json_schema", "json_object+schema", "json_object", "off")
"""What 'auto' tries, strongest first: OpenAI, vLLM, llama.cpp's server and Ollama >= 0.5 take
response_format json_schema; llama-cpp-python's server takes a schema inside json_object."""
_FORMAT_WORDS = ("response_format", "json_schema", "schema", "grammar", "json_object")
_IMAGE_WORDS = ("image", "vision", "multimodal", "multi-modal")


class LlmUnavailable(LlmError):
    """The LLM endpoint could not be reached, or kept timing out / failing, after every retry."""


class LlmCancelled(BrainError):
    """The call was cancelled before the model answered (the user said stop)."""


@dataclass(frozen=True)
class CallStats:
    """One completed LLM call, for the benchmark's per-episode numbers."""

    role: str
    seconds: float
    prompt_tokens: int | None
    completion_tokens: int | None
    cached_tokens: int | None
    """Prompt tokens the server reused from its cache, when it says (None: not reported)."""
    structured: str
    """The response_format form the call used (see LADDER)."""


def usage_summary(calls: Sequence[CallStats]) -> dict[str, Any]:
    """Calls, tokens and seconds of `calls`, in all and per role (a count is None when a
    server did not report it for some call)."""

    def total(some: Sequence[CallStats]) -> dict[str, Any]:
        def add(key: str) -> int | None:
            values = [getattr(c, key) for c in some]
            return None if any(v is None for v in values) else sum(values)

        return {
            "calls": len(some),
            "prompt_tokens": add("prompt_tokens"),
            "completion_tokens": add("completion_tokens"),
            "cached_tokens": add("cached_tokens"),
            "seconds": round(sum(c.seconds for c in some), 2),
        }

    roles = sorted({c.role for c in calls})
    return {**total(calls), "by_role": {r: total([c for c in calls if c.role == r]) for r in roles}}


@dataclass
class ServerCaps:
    """What one server (base_url + model) was found to accept."""

    structured: str
    confirmed: bool = False
    """A call in the current structured form succeeded: later rejections are real errors."""
    vision: bool = True
    lock: threading.Lock = field(default_factory=threading.Lock, repr=False)


_SERVERS: dict[tuple[str, str, str], ServerCaps] = {}
_SERVERS_LOCK = threading.Lock()


def server_caps(settings: LlmSettings) -> ServerCaps:
    """The capabilities found so far for this server; detection happens once per process."""
    key = (settings.base_url.rstrip("/"), settings.model, settings.structured)
    with _SERVERS_LOCK:
        if key not in _SERVERS:
            start = "json_schema" if settings.structured == "auto" else settings.structured
            _SERVERS[key] = ServerCaps(structured=start, confirmed=settings.structured != "auto")
        return _SERVERS[key]


def forget_servers() -> None:
    """Forget what every server was found to accept (a server on a reused port may differ)."""
    with _SERVERS_LOCK:
        _SERVERS.clear()


class ChatModel(Protocol):
    def complete(
        self,
        messages: Sequence[ChatMessage],
        *,
        json_mode: bool = False,
        schema: dict[str, Any] | None = None,
        role: str = "reply",
    ) -> str:
        """The assistant's reply text to `messages`, held to `schema` when the server can.
        Raises LlmError / LlmUnavailable / LlmCancelled."""


def response_format(mode: str, schema: dict[str, Any] | None, name: str) -> dict[str, Any] | None:
    """The request's response_format for a structured-output form (None: send none)."""
    if schema is None or mode == "off":
        return None
    if mode == "json_schema":
        return {"type": "json_schema", "json_schema": {"name": name, "schema": schema}}
    if mode == "json_object+schema":
        return {"type": "json_object", "schema": schema}
    return {"type": "json_object"}


class _Retry(Exception):
    """A failure worth another attempt (timeout, dropped connection, 5xx)."""


class _Deadline(Exception):
    """The call's total deadline passed."""


class OpenAIChat:
    """ChatModel over any OpenAI-compatible chat-completions endpoint."""

    def __init__(
        self,
        settings: LlmSettings,
        *,
        env: Mapping[str, str] | None = None,
        sleep: Callable[[float], None] | None = None,
    ) -> None:
        import openai

        if settings.structured not in STRUCTURED:
            raise LlmError(f"[llm] structured = {settings.structured!r} is not one of "
                           f"{', '.join(STRUCTURED)}")  # fmt: skip
        self.settings = settings
        self._cancel = threading.Event()
        self._sleep = sleep or self._cancel.wait
        self._openai = openai
        self._key = resolve_api_key(settings, env)
        self._client = self._new_client()
        self.calls: list[CallStats] = []
        """Every completed call, in order (the brain's usage numbers)."""

    def _new_client(self) -> Any:
        s = self.settings
        return self._openai.OpenAI(
            base_url=s.base_url, api_key=self._key, timeout=s.timeout_s, max_retries=0
        )

    def cancel(self) -> None:
        """End the call in progress (and the next, until one starts) with LlmCancelled."""
        self._cancel.set()

    def complete(
        self,
        messages: Sequence[ChatMessage],
        *,
        json_mode: bool = False,
        schema: dict[str, Any] | None = None,
        role: str = "reply",
    ) -> str:
        s = self.settings
        self._cancel.clear()
        deadline = time.monotonic() + s.deadline_s
        caps = server_caps(s)
        attempts = 1 + max(0, s.max_retries)
        failures, last = 0, ""
        while True:
            mode = caps.structured
            request = self._request(messages, caps, schema, role, json_mode)
            started = time.perf_counter()
            try:
                response = self._send(request, deadline)
            except _Deadline:
                last = f"no complete reply within deadline_s = {s.deadline_s:g}s"
                break
            except _Retry as exc:
                failures, last = failures + 1, str(exc)
                if failures >= attempts or not self._back_off(failures, attempts, last, deadline):
                    break
                continue
            except self._openai.APIStatusError as exc:
                detail = error_detail(exc)
                if self._degrade(caps, exc.status_code, detail, request):
                    continue
                if exc.status_code >= 500 or exc.status_code in (408, 429):
                    failures, last = failures + 1, f"HTTP {exc.status_code} {detail}".strip()
                    if failures < attempts and self._back_off(failures, attempts, last, deadline):
                        continue
                    break
                raise LlmError(_rejection(exc.status_code, detail, s)) from None
            if "response_format" in request:
                with caps.lock:
                    caps.confirmed = caps.confirmed or caps.structured == mode
            else:
                mode = "off"
            return self._finish(response, mode, role, time.perf_counter() - started)
        raise LlmUnavailable(
            f"LLM at {s.base_url} unavailable after {failures or 1} attempt(s): {last}; check "
            f"that the server is running and reachable, or raise [llm] timeout_s / deadline_s"
        )

    def _back_off(self, failures: int, attempts: int, last: str, deadline: float) -> bool:
        """Wait before the next attempt; False when the deadline leaves no time for it."""
        wait = min(MAX_BACKOFF_S, self.settings.backoff_s * 2 ** (failures - 1))
        if time.monotonic() + wait >= deadline:
            return False
        log.warning("LLM attempt %d/%d failed (%s); retrying in %.2fs",
                    failures, attempts, last, wait)  # fmt: skip
        self._sleep(wait)
        if self._cancel.is_set():
            raise LlmCancelled("cancelled: the user said stop")
        return True

    def _request(
        self,
        messages: Sequence[ChatMessage],
        caps: ServerCaps,
        schema: dict[str, Any] | None,
        role: str,
        json_mode: bool = False,
    ) -> dict[str, Any]:
        s = self.settings
        if not caps.vision:
            messages = [ChatMessage(m.role, m.text) for m in messages]
        request: dict[str, Any] = {
            "model": s.model,
            "messages": to_openai_messages(messages),
            "temperature": s.temperature,
            "max_tokens": s.max_reply_tokens,
        }
        fmt = response_format(caps.structured, schema, f"pfea_{role}")
        if fmt is None and json_mode and caps.structured != "off":
            fmt = {"type": "json_object"}
        if fmt is not None:
            request["response_format"] = fmt
        return request

    def _send(self, request: dict[str, Any], deadline: float) -> Any:
        """One HTTP request in a worker thread, so that neither a server trickling bytes past
        every read timeout nor a stop request has to wait for the socket."""
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            raise _Deadline()
        client, box, done = self._client, {}, threading.Event()

        def work() -> None:
            try:
                timeout = min(self.settings.timeout_s, remaining)
                box["reply"] = client.chat.completions.create(**request, timeout=timeout)
            except BaseException as exc:  # noqa: BLE001 - handed to the waiting thread
                box["error"] = exc
            finally:
                done.set()

        threading.Thread(target=work, name="pfea-llm", daemon=True).start()
        while not done.wait(POLL_S):
            if self._cancel.is_set() or time.monotonic() >= deadline:
                self._abandon(client)
                if self._cancel.is_set():
                    raise LlmCancelled("cancelled: the user said stop")
                raise _Deadline()
        error = box.get("error")
        if error is None:
            return box["reply"]
        return self._map_error(error)

    def _map_error(self, error: BaseException) -> Any:
        s, openai = self.settings, self._openai
        if isinstance(error, openai.APITimeoutError):
            raise _Retry(f"no reply within {s.timeout_s:g}s")
        if isinstance(error, openai.APIConnectionError):
            raise _Retry(f"cannot connect: {error}")
        if isinstance(error, openai.APIStatusError):
            raise error
        if isinstance(error, (openai.OpenAIError, ValueError, RecursionError)):  # deep JSON
            raise LlmError(
                f"unusable reply from {s.base_url} ({type(error).__name__}: "
                f"{str(error)[:200]}); check that [llm] base_url is an OpenAI-compatible "
                f"chat-completions endpoint"
            ) from None
        raise error

    def _abandon(self, client: Any) -> None:
        """Give up on the request in flight: its thread may linger until its read times out,
        but its socket is closed and later calls use a new client."""
        self._client = self._new_client()
        try:
            client.close()
        except Exception:  # noqa: BLE001 - closing under a reading thread may complain
            log.debug("closing the abandoned LLM client failed", exc_info=True)

    def _degrade(self, caps: ServerCaps, status: int, detail: str, request: dict) -> bool:
        """A rejection of images or of the structured-output form: remember the weaker form
        for this server and say so once; True when the request should be sent again."""
        if status not in (400, 415, 422, 500, 501):
            return False
        low = detail.lower()
        has_images = any(isinstance(m["content"], list) for m in request["messages"])
        with caps.lock:
            if has_images and caps.vision and any(w in low for w in _IMAGE_WORDS):
                caps.vision = False
                log.warning(
                    "the model at %s does not take images (HTTP %d %s); sending the scene as "
                    "text only from now on (set [llm] vision = false to skip this check)",
                    self.settings.base_url, status, detail[:120],
                )  # fmt: skip
                return True
            fmt_words = any(w in low for w in _FORMAT_WORDS) or status in (400, 422)
            if "response_format" not in request or caps.confirmed or not fmt_words:
                return False
            weaker = LADDER[LADDER.index(caps.structured) + 1]
            log.warning(
                "%s does not take response_format %s (HTTP %d %s); using %s from now on",
                self.settings.base_url, caps.structured, status, detail[:120], weaker,
            )  # fmt: skip
            caps.structured = weaker
            caps.confirmed = weaker == "off"
            return True

    def _finish(self, response: Any, mode: str, role: str, secs: float) -> str:
        text, finish = reply_text(response, self.settings.base_url)
        prompt, completion, cached = usage_of(response)
        self.calls.append(CallStats(role, secs, prompt, completion, cached, mode))
        log.debug(
            "LLM %s %s replied in %.2fs (finish=%s, tokens in/out/cached %s/%s/%s): %d chars",
            self.settings.model, role, secs, finish, prompt, completion, cached, len(text),
        )  # fmt: skip
        if finish == "length":
            log.warning("LLM reply was cut off at [llm] max_reply_tokens; it may be incomplete")
        return text


def _rejection(status: int, detail: str, settings: LlmSettings) -> str:
    where = f"{settings.base_url} (model {settings.model})"
    if status in (401, 403):
        fix = f"check the API key in ${settings.api_key_env}"
    elif status == 404:
        fix = "check [llm] base_url and model"
    elif status in (400, 422):
        fix = (
            "check [llm] model; if it cannot read images set [llm] vision = false"
            if "image" in detail.lower()
            else "check [llm] model and that the server supports this request"
        )
    else:
        fix = "check [llm] settings"
    return f"LLM request rejected by {where}: HTTP {status} {detail}; {fix}"
