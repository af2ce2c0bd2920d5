"""The ChatModel protocol and one OpenAI-compatible client for every hosted or local LLM/VLM.

`OpenAIChat` speaks chat completions through the `openai` SDK to any compatible endpoint: Zhipu
GLM-4V (the paper's model), DeepSeek, OpenAI, Gemini's compatibility endpoint, Ollama, vLLM,
llama.cpp server. Retries are ours, not the SDK's, so their number and backoff come from
`[llm]` and every failure ends as one of two errors with a one-line message: `LlmUnavailable`
(the endpoint could not be reached or kept failing; the loop may fall back to another brain) or
`LlmError` (it answered, but refused the request: fix the key, model or settings).
"""

from __future__ import annotations

import base64
import ipaddress
import logging
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol
from urllib.parse import urlparse

import numpy as np

from pfea_cli.agent.brain import BrainError
from pfea_cli.config import LlmSettings

log = logging.getLogger(__name__)

LOCAL_PLACEHOLDER_KEY = "EMPTY"
"""Sent to loopback servers (Ollama, vLLM, llama.cpp) when no key is set; they ignore it."""
MAX_BACKOFF_S = 30.0
"""Upper bound on one wait between retries, however many retries are configured."""


class LlmError(BrainError):
    """The LLM endpoint rejected the request or answered with something unusable."""


class LlmUnavailable(LlmError):
    """The LLM endpoint could not be reached, or kept timing out / failing, after every retry."""


@dataclass(frozen=True)
class ChatMessage:
    role: str
    """'system', 'user' or 'assistant'."""
    text: str
    images: tuple[np.ndarray, ...] = ()
    """H x W x 3 uint8 RGB images sent after the text (vision models only)."""


class ChatModel(Protocol):
    def complete(self, messages: Sequence[ChatMessage], *, json_mode: bool = False) -> str:
        """The assistant's reply text to `messages`. Raises LlmError / LlmUnavailable."""


def is_loopback(url: str) -> bool:
    """True when `url` points at this machine (a local server that needs no API key)."""
    host = urlparse(url).hostname or ""
    if host == "localhost" or host.endswith(".localhost"):
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def resolve_api_key(settings: LlmSettings, env: Mapping[str, str] | None = None) -> str:
    """The key from the variable `settings.api_key_env` names; loopback servers may go without."""
    env = os.environ if env is None else env
    name = settings.api_key_env
    key = env.get(name, "").strip() if name else ""
    if key:
        return key
    if is_loopback(settings.base_url):
        log.debug("no API key in $%s; %s is local, sending a placeholder", name, settings.base_url)
        return LOCAL_PLACEHOLDER_KEY
    if not name:
        raise LlmError(
            f"[llm] api_key_env is empty; set it to the name of the environment variable "
            f"that holds the API key for {settings.base_url}"
        )
    raise LlmError(
        f"environment variable {name} is not set; export {name}=<your API key for "
        f"{settings.base_url}> (or point [llm] api_key_env at the variable that holds it)"
    )


def image_data_url(rgb: np.ndarray) -> str:
    """An RGB uint8 image as a base64 PNG data URL, the form chat-completions accepts."""
    import cv2

    image = np.asarray(rgb)
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] not in (3, 4):
        raise ValueError(f"expected an H x W x 3 uint8 RGB image, got {image.dtype} {image.shape}")
    # OpenCV encodes BGR(A); the camera gives RGB(A).
    code = cv2.COLOR_RGB2BGR if image.shape[2] == 3 else cv2.COLOR_RGBA2BGRA
    ok, png = cv2.imencode(".png", cv2.cvtColor(image, code))
    if not ok:
        raise ValueError("cv2.imencode could not encode the image as PNG")
    return "data:image/png;base64," + base64.b64encode(png.tobytes()).decode("ascii")


def to_openai_messages(messages: Sequence[ChatMessage]) -> list[dict[str, Any]]:
    """Chat-completions message dicts; text-only messages stay plain strings (some servers
    reject the list form), messages with images use text + image_url parts."""
    out: list[dict[str, Any]] = []
    for msg in messages:
        if not msg.images:
            out.append({"role": msg.role, "content": msg.text})
            continue
        parts: list[dict[str, Any]] = [{"type": "text", "text": msg.text}]
        for image in msg.images:
            parts.append({"type": "image_url", "image_url": {"url": image_data_url(image)}})
        out.append({"role": msg.role, "content": parts})
    return out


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


class OpenAIChat:
    """ChatModel over any OpenAI-compatible chat-completions endpoint."""

    def __init__(
        self,
        settings: LlmSettings,
        *,
        env: Mapping[str, str] | None = None,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        import openai

        self.settings = settings
        self._sleep = sleep
        self._openai = openai
        self._client = openai.OpenAI(
            base_url=settings.base_url,
            api_key=resolve_api_key(settings, env),
            timeout=settings.timeout_s,
            max_retries=0,
        )

    def complete(self, messages: Sequence[ChatMessage], *, json_mode: bool = False) -> str:
        s = self.settings
        request: dict[str, Any] = {
            "model": s.model,
            "messages": to_openai_messages(messages),
            "temperature": s.temperature,
        }
        if json_mode:
            request["response_format"] = {"type": "json_object"}
        attempts = 1 + max(0, s.max_retries)
        last = ""
        for attempt in range(attempts):
            if attempt:
                wait = min(MAX_BACKOFF_S, s.backoff_s * 2 ** (attempt - 1))
                log.warning(
                    "LLM attempt %d/%d failed (%s); retrying in %.2fs",
                    attempt,
                    attempts,
                    last,
                    wait,
                )
                self._sleep(wait)
            started = time.perf_counter()
            try:
                response = self._client.chat.completions.create(**request)
            except self._openai.APITimeoutError:
                last = f"no reply within {s.timeout_s:g}s"
                continue
            except self._openai.APIConnectionError as exc:
                last = f"cannot connect: {exc}"
                continue
            except self._openai.APIStatusError as exc:
                detail = _error_detail(exc)
                if exc.status_code >= 500 or exc.status_code in (408, 429):
                    last = f"HTTP {exc.status_code} {detail}".strip()
                    continue
                raise LlmError(_rejection(exc.status_code, detail, s)) from None
            except (self._openai.OpenAIError, ValueError) as exc:
                raise LlmError(
                    f"unusable reply from {s.base_url} ({type(exc).__name__}: {exc}); check that "
                    f"[llm] base_url is an OpenAI-compatible chat-completions endpoint"
                ) from None
            return self._text(response, time.perf_counter() - started)
        raise LlmUnavailable(
            f"LLM at {s.base_url} unavailable after {attempts} attempt(s): {last}; check that "
            f"the server is running and reachable, or raise [llm] timeout_s / max_retries"
        )

    def _text(self, response: Any, seconds: float) -> str:
        choices = getattr(response, "choices", None) or []
        if not choices:
            raise LlmError(
                f"reply from {self.settings.base_url} has no choices; is it a "
                f"chat-completions endpoint?"
            )
        choice = choices[0]
        text = choice.message.content or ""
        usage = getattr(response, "usage", None)
        log.debug(
            "LLM %s replied in %.2fs (finish=%s, tokens in/out %s/%s): %d chars",
            self.settings.model,
            seconds,
            getattr(choice, "finish_reason", None),
            getattr(usage, "prompt_tokens", "?"),
            getattr(usage, "completion_tokens", "?"),
            len(text),
        )
        if getattr(choice, "finish_reason", None) == "length":
            log.warning("LLM reply was cut off at the token limit; it may be incomplete")
        return text


def _error_detail(exc: Any) -> str:
    body = getattr(exc, "body", None)
    if isinstance(body, dict):
        inner = body.get("error", body)
        message = inner.get("message") if isinstance(inner, dict) else inner
        if message:
            return " ".join(str(message).split())[:200]
    return " ".join(str(getattr(exc, "message", "") or "").split())[:200]
