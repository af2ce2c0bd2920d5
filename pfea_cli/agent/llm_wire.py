"""What goes over the wire to an OpenAI-compatible server and comes back: messages (with PNG
images), the API key, and a reply read defensively (a server may answer HTTP 200 with any shape:
no choices, a null message, content as a list of parts or as a number)."""

from __future__ import annotations

import base64
import ipaddress
import logging
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any
from urllib.parse import urlparse

import numpy as np

from pfea_cli.agent.brain import BrainError
from pfea_cli.config import LlmSettings

log = logging.getLogger(__name__)

LOCAL_PLACEHOLDER_KEY = "EMPTY"
"""Sent to loopback servers (Ollama, vLLM, llama.cpp) when no key is set; they ignore it."""


class LlmError(BrainError):
    """The LLM endpoint rejected the request or answered with something unusable."""


@dataclass(frozen=True)
class ChatMessage:
    role: str
    """'system', 'user' or 'assistant'."""
    text: str
    images: tuple[np.ndarray, ...] = ()
    """H x W x 3 uint8 RGB images sent after the text (vision models only)."""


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


def llm_configured(settings: LlmSettings, env: Mapping[str, str] | None = None) -> bool:
    """[llm] counts as configured when pfea could send a request: `base_url` is a loopback
    server (which needs no key) or the variable `api_key_env` names is set. (Whether it answers
    is found out by asking.)"""
    try:
        resolve_api_key(settings, env)
    except LlmError:
        return False
    return bool(settings.base_url and settings.model)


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


def _field(obj: Any, name: str) -> Any:
    if isinstance(obj, Mapping):
        return obj.get(name)
    return getattr(obj, name, None)


def reply_text(response: Any, base_url: str) -> tuple[str, str]:
    """(the assistant's text, finish_reason) of a chat completion of whatever shape; LlmError
    with one line when it holds no usable message."""
    where = f"reply from {base_url}"
    choices = _field(response, "choices")
    if not isinstance(choices, Sequence) or isinstance(choices, (str, bytes)) or not choices:
        raise LlmError(f"{where} has no choices; is [llm] base_url a chat-completions endpoint?")
    choice = choices[0]
    message = _field(choice, "message")
    if message is None or isinstance(message, (str, int, float, bool, list)):
        raise LlmError(f"{where} has no message in its first choice; is [llm] base_url a "
                       f"chat-completions endpoint?")  # fmt: skip
    content = _field(message, "content")
    if content is None:
        text = ""
    elif isinstance(content, str):
        text = content
    elif isinstance(content, list):
        parts = [_field(p, "text") for p in content]
        text = "".join(p for p in parts if isinstance(p, str))
    else:
        raise LlmError(f"{where}: the message content is a {type(content).__name__}, not text")
    finish = _field(choice, "finish_reason")
    return text, finish if isinstance(finish, str) else ""


def _int(value: Any) -> int | None:
    return value if isinstance(value, int) and not isinstance(value, bool) else None


def usage_of(response: Any) -> tuple[int | None, int | None, int | None]:
    """(prompt, completion, cached prompt tokens) as the server reports them. Cached tokens come
    from usage.prompt_tokens_details.cached_tokens (OpenAI, vLLM, llama.cpp's server) or
    llama.cpp's timings.cache_n; None where the server does not say."""
    usage = _field(response, "usage")
    prompt = _int(_field(usage, "prompt_tokens")) if usage is not None else None
    completion = _int(_field(usage, "completion_tokens")) if usage is not None else None
    details = _field(usage, "prompt_tokens_details") if usage is not None else None
    cached = _int(_field(details, "cached_tokens")) if details is not None else None
    if cached is None:
        extra = getattr(response, "model_extra", None) or {}
        timings = extra.get("timings") if isinstance(extra, Mapping) else None
        cached = _int(_field(timings, "cache_n")) if timings is not None else None
    return prompt, completion, cached


def error_detail(exc: Any) -> str:
    """The server's error message, on one line, at most 200 characters."""
    body = getattr(exc, "body", None)
    if isinstance(body, dict):
        inner = body.get("error", body)
        message = inner.get("message") if isinstance(inner, dict) else inner
        if message:
            return " ".join(str(message).split())[:200]
    return " ".join(str(getattr(exc, "message", "") or "").split())[:200]
