"""LLM: the `[llm]` endpoint the `openai` brain talks to. Its API key, its model list, a 1-token
round trip with its latency and, with `[llm] vision`, whether it takes an image.

The requests are our own (urllib, not the agent's client): a doctor must see the raw status and
message, and it retries nothing. The smallest possible requests: max_tokens = 1.
"""

from __future__ import annotations

import base64
import json
import time
import urllib.error
import urllib.request
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from pfea_cli.agent.llm import LOCAL_PLACEHOLDER_KEY, is_loopback
from pfea_cli.config import LlmSettings
from pfea_cli.doctor.report import Check, Context, fail, ok, skip, warn

AREA = "llm"
TIMEOUT_S = 20.0
"""Longest wait for one reply (or `[llm] timeout_s` when shorter), seconds."""
VISION_FIX = "set [llm] vision = false, or set [llm] model to a model that reads images"


class Down(Exception):
    """Nothing answered (refused, unresolvable, timed out)."""


@dataclass(frozen=True)
class Reply:
    status: int
    body: Any
    """Parsed JSON, or None."""
    detail: str
    """The error message in the body (or its first characters)."""
    seconds: float


def checks(ctx: Context) -> list[Check]:
    from pfea_cli.agent.llm_wire import llm_configured

    brain = ctx.cfg.agent.brain
    needed = brain == "openai"
    used = needed or (brain == "auto" and llm_configured(ctx.cfg.llm, ctx.env))
    if not (used or ctx.wants(AREA, needed)):
        why = " and [llm] is not configured (the rules brain plans)" if brain == "auto" else ""
        return [
            skip(
                AREA,
                "endpoint",
                f'not used: [agent] brain = "{brain}"{why}',
                'set [agent] brain = "openai" and [llm] base_url / model',
            )
        ]
    s = ctx.cfg.llm
    key, key_check = api_key(s, ctx.env, needed)
    out = [key_check]
    if ctx.quick or key is None:
        return out
    models = _models(s, key, needed)
    out.append(models)
    if models.data.get("down"):
        out.append(skip(AREA, "round trip", "not tried: nothing answers"))
        return out
    chat = _round_trip(s, key, needed)
    if models.data.get("unlisted") and chat.status == "ok":
        out[-1] = warn(AREA, models.name, models.found + ", but it answers", "", needed)
    out.append(chat)
    if not s.vision:
        out.append(skip(AREA, "image", "not used: [llm] vision = false"))
    elif chat.status != "ok":
        out.append(skip(AREA, "image", "not tried: the round trip failed"))
    else:
        out.append(_image(s, key, needed))
    return out


def api_key(s: LlmSettings, env: Any, needed: bool) -> tuple[str | None, Check]:
    """The key to send (None: none can be sent) and the check saying where it came from."""
    name = s.api_key_env
    key = str(env.get(name, "")).strip() if name else ""
    if key:
        return key, ok(AREA, "api key", f"${name} is set ({len(key)} characters)", needed)
    if is_loopback(s.base_url):
        return LOCAL_PLACEHOLDER_KEY, ok(
            AREA, "api key", f"none needed: {s.base_url} is this machine", needed
        )
    if not name:
        return None, fail(
            AREA,
            "api key",
            f"[llm] api_key_env is empty, and {s.base_url} needs a key",
            "set [llm] api_key_env to the name of the variable that holds the key",
            needed,
        )
    return None, fail(
        AREA,
        "api key",
        f"${name} is not set",
        f"export {name}=<your API key for {s.base_url}>",
        needed,
    )


def request(s: LlmSettings, key: str, path: str, body: dict[str, Any] | None = None) -> Reply:
    """One GET (body None) or POST to base_url + path; Down when nothing answers."""
    url = s.base_url.rstrip("/") + path
    data = json.dumps(body).encode() if body is not None else None
    req = urllib.request.Request(url, data=data, method="POST" if body is not None else "GET")
    req.add_header("Authorization", f"Bearer {key}")
    if data is not None:
        req.add_header("Content-Type", "application/json")
    # loopback servers are never reached through a proxy
    handlers = [urllib.request.ProxyHandler({})] if is_loopback(url) else []
    opener = urllib.request.build_opener(*handlers)
    t0 = time.perf_counter()
    try:
        with opener.open(req, timeout=min(TIMEOUT_S, s.timeout_s)) as resp:
            status, raw = resp.status, resp.read()
    except urllib.error.HTTPError as exc:
        status, raw = exc.code, exc.read()
    except urllib.error.URLError as exc:
        raise Down(str(exc.reason)) from None
    except TimeoutError:
        raise Down(f"no reply within {min(TIMEOUT_S, s.timeout_s):g} s") from None
    except (ConnectionError, OSError) as exc:
        raise Down(str(exc)) from None
    took = time.perf_counter() - t0
    try:
        parsed = json.loads(raw)
    except ValueError:
        parsed = None
    return Reply(status, parsed, _detail(parsed, raw), took)


def _detail(parsed: Any, raw: bytes) -> str:
    if isinstance(parsed, dict) and "error" in parsed:
        inner = parsed["error"]
        message = inner.get("message") if isinstance(inner, dict) else inner
        return " ".join(str(message).split())[:200]
    return " ".join(raw[:200].decode(errors="replace").split())


def _down(s: LlmSettings, why: str, name: str, needed: bool) -> Check:
    return fail(
        AREA,
        name,
        f"nothing answers at {s.base_url} ({why})",
        "start the server, or fix [llm] base_url",
        needed,
        down=True,
    )


def _rejected(s: LlmSettings, r: Reply, name: str, needed: bool) -> Check:
    """An HTTP error from the endpoint, with the fix its status points at."""
    text = f"HTTP {r.status} {r.detail}".strip()
    if r.status in (401, 403):
        return fail(AREA, name, text, f"check the API key in ${s.api_key_env}", needed)
    if r.status in (404, 400, 422) and "model" in r.detail.lower():
        return fail(AREA, name, f"model {s.model!r} refused: {text}", "set [llm] model", needed)
    if r.status == 404:
        return fail(
            AREA, name, text, "check [llm] base_url (most end in /v1 or the vendor's path)", needed
        )
    if r.status == 429:
        return fail(AREA, name, text, "wait, or check the account's quota", needed)
    if r.status >= 500:
        return fail(AREA, name, text, "the server failed: check its logs, or retry", needed)
    return fail(AREA, name, text, "check [llm] model and base_url", needed)


def _models(s: LlmSettings, key: str, needed: bool) -> Check:
    name = "models"
    try:
        r = request(s, key, "/models")
    except Down as exc:
        return _down(s, str(exc), name, needed)
    if r.status in (404, 405, 501):
        return warn(AREA, name, f"{s.base_url} lists no models (HTTP {r.status})", "", needed)
    if r.status != 200:
        return _rejected(s, r, name, needed)
    data = r.body.get("data") if isinstance(r.body, dict) else None
    if not isinstance(data, list):
        return warn(AREA, name, "the model list is not OpenAI's {data: [...]}", "", needed)
    ids = [str(m.get("id")) for m in data if isinstance(m, dict)]
    shown = ", ".join(ids[:8]) + (f" (+{len(ids) - 8} more)" if len(ids) > 8 else "")
    if s.model in ids:
        found = f"{len(ids)} models ({shown}); {s.model!r} among them"
        return ok(AREA, name, found, needed, models=ids)
    return fail(
        AREA,
        name,
        f"{s.model!r} is not among the {len(ids)} models listed: {shown}",
        f"set [llm] model to one of: {', '.join(ids[:8])}",
        needed,
        models=ids,
        unlisted=True,
    )


def _chat(s: LlmSettings, content: Any) -> dict[str, Any]:
    return {
        "model": s.model,
        "messages": [{"role": "user", "content": content}],
        "max_tokens": 1,
        "temperature": 0,
    }


def _round_trip(s: LlmSettings, key: str, needed: bool) -> Check:
    name = "round trip"
    try:
        r = request(s, key, "/chat/completions", _chat(s, "Reply with the word OK."))
    except Down as exc:
        return _down(s, str(exc), name, needed)
    if r.status != 200:
        return _rejected(s, r, name, needed)
    choices = r.body.get("choices") if isinstance(r.body, dict) else None
    if not choices:
        return fail(
            AREA,
            name,
            f"HTTP 200 without choices: {r.detail[:80]}",
            "check [llm] base_url: it must be an OpenAI-compatible chat-completions endpoint",
            needed,
        )
    found = f"1-token reply from {s.model} in {_took(r.seconds)}"
    return ok(AREA, name, found, needed, latency_s=round(r.seconds, 3))


def _took(seconds: float) -> str:
    return f"{seconds * 1000:.0f} ms" if seconds < 1.0 else f"{seconds:.2f} s"


def probe_image() -> str:
    """A 16 x 16 PNG as a data URL: red on the left, blue on the right."""
    img = np.zeros((16, 16, 3), np.uint8)
    img[:, :8] = (0, 0, 255)  # BGR red
    img[:, 8:] = (255, 0, 0)
    _, png = cv2.imencode(".png", img)
    return "data:image/png;base64," + base64.b64encode(png.tobytes()).decode("ascii")


def _image(s: LlmSettings, key: str, needed: bool) -> Check:
    name = "image"
    content = [
        {"type": "text", "text": "What colour is the left half? One word."},
        {"type": "image_url", "image_url": {"url": probe_image()}},
    ]
    try:
        r = request(s, key, "/chat/completions", _chat(s, content))
    except Down as exc:
        return _down(s, str(exc), name, needed)
    if r.status != 200:
        return fail(AREA, name, f"refuses an image: HTTP {r.status} {r.detail}", VISION_FIX, needed)
    found = f"takes an image ([llm] vision = true): 1-token reply in {_took(r.seconds)}"
    return ok(AREA, name, found, needed, latency_s=round(r.seconds, 3))
