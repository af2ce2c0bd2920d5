"""A loopback server speaking OpenAI chat completions, with scripted replies and recorded requests.

    with ChatServer() as server:
        server.enqueue('{"complete": true, "reason": "the apple is on the plate"}')
        server.enqueue_status(500)
        server.enqueue_delay(2.0)          # the client times out first
        server.enqueue_drop()              # close the socket without answering
        server.enqueue_trickle(10.0, 0.5)  # one byte every 0.5 s for 10 s (past any read timeout)
        server.reject_formats({"json_schema"})   # like llama-cpp-python's server: HTTP 500
        server.reject_images()             # like a text-only model: HTTP 400 naming the image
        ... point the client at server.base_url ...
        server.requests[0]["body"]["messages"]

Replies are served in the order queued, one per POST /v1/chat/completions. An empty queue answers
HTTP 418 so a test that forgot a reply fails loudly instead of retrying. A request the server
rejects for what it asks (a response_format type, an image) takes no reply off the queue, as a
real server validates a request before it generates anything. GET /v1/models lists
`server.models`; with `server.api_key` set, a request without `Authorization: Bearer <that key>`
is answered 401, as hosted endpoints do.
"""

from __future__ import annotations

import json
import threading
import time
from collections import deque
from dataclasses import dataclass
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any


@dataclass
class _Reply:
    status: int = 200
    content: str | None = None
    body: bytes | None = None
    delay_s: float = 0.0
    drop: bool = False
    finish_reason: str = "stop"
    trickle_s: float = 0.0
    """Send the body one byte every `trickle_every_s` for this long (then the rest)."""
    trickle_every_s: float = 0.5
    usage: dict[str, Any] | None = None
    extra: dict[str, Any] | None = None


class _Server(ThreadingHTTPServer):
    daemon_threads = True

    def handle_error(self, request: Any, client_address: Any) -> None:
        import sys

        if not isinstance(sys.exc_info()[1], ConnectionError):  # a client that gave up is normal
            super().handle_error(request, client_address)


class ChatServer:
    def __init__(self) -> None:
        self._queue: deque[_Reply] = deque()
        self._lock = threading.Lock()
        self.requests: list[dict[str, Any]] = []
        self.rejected_formats: set[str] = set()
        """response_format kinds answered with an error: 'json_schema', 'json_object+schema',
        'json_object'."""
        self.format_error = (500, "")
        self.images_rejected: tuple[int, str] | None = None
        self.models: list[str] = ["scripted"]
        """What GET /v1/models lists."""
        self.api_key = ""
        """When set, requests must carry `Authorization: Bearer <api_key>` (else HTTP 401)."""
        self._httpd = _Server(("127.0.0.1", 0), self._handler())
        self._thread = threading.Thread(
            target=self._httpd.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True
        )

    @property
    def base_url(self) -> str:
        host, port = self._httpd.server_address[:2]
        return f"http://{host}:{port}/v1"

    def __enter__(self) -> ChatServer:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._httpd.shutdown()
        self._httpd.server_close()
        self._thread.join(timeout=5)

    # --- scripting -------------------------------------------------------------------------

    def enqueue(
        self,
        text: str,
        *,
        finish_reason: str = "stop",
        usage: dict[str, Any] | None = None,
        extra: dict[str, Any] | None = None,
    ) -> None:
        """Answer the next request with an assistant message whose content is `text`; `usage`
        replaces the usage object, `extra` adds top-level fields (llama.cpp's `timings`)."""
        self._push(_Reply(content=text, finish_reason=finish_reason, usage=usage, extra=extra))

    def enqueue_trickle(self, seconds: float, every_s: float = 0.5, text: str = "{}") -> None:
        """Answer with headers at once, then one body byte every `every_s` for `seconds`."""
        self._push(_Reply(content=text, trickle_s=seconds, trickle_every_s=every_s))

    def reject_formats(self, kinds: set[str], status: int = 500, message: str = "") -> None:
        """From now on, answer requests whose response_format is one of `kinds` with an error
        (the default is llama-cpp-python's HTTP 500 for response_format json_schema)."""
        self.rejected_formats = set(kinds)
        self.format_error = (status, message)

    def reject_images(self, status: int = 400, message: str = "") -> None:
        """From now on, answer requests that carry an image with an error."""
        self.images_rejected = (status, message or "this model does not support image input")

    def enqueue_status(self, status: int, message: str = "scripted failure") -> None:
        """Answer the next request with HTTP `status` and an OpenAI-style error body."""
        body = {"error": {"message": message, "type": "server_error", "code": status}}
        self._push(_Reply(status=status, body=json.dumps(body).encode()))

    def enqueue_delay(self, seconds: float, text: str = '{"late": true}') -> None:
        """Wait `seconds`, then answer with `text` (longer than the client's timeout: a timeout)."""
        self._push(_Reply(content=text, delay_s=seconds))

    def enqueue_raw(self, body: bytes, status: int = 200) -> None:
        """Answer with these exact bytes (garbage, truncated JSON ...)."""
        self._push(_Reply(status=status, body=body))

    def enqueue_drop(self) -> None:
        """Close the connection without a response."""
        self._push(_Reply(drop=True))

    @property
    def pending(self) -> int:
        with self._lock:
            return len(self._queue)

    def _push(self, reply: _Reply) -> None:
        with self._lock:
            self._queue.append(reply)

    def _pop(self) -> _Reply | None:
        with self._lock:
            return self._queue.popleft() if self._queue else None

    def _refusal(self, body: Any) -> tuple[int, str] | None:
        """The error a real server gives for what this request asks, before any reply."""
        if not isinstance(body, dict):
            return None
        fmt = body.get("response_format")
        if isinstance(fmt, dict):
            kind = fmt.get("type", "")
            if kind == "json_object" and "schema" in fmt:
                kind = "json_object+schema"
            if kind in self.rejected_formats:
                status, message = self.format_error
                return status, message or (
                    "1 validation error: {'type': 'literal_error', 'loc': ('body', "
                    f"'response_format', 'type'), 'msg': \"Input should be 'text' or "
                    f"'json_object'\", 'input': '{kind}'}}"
                )
        if self.images_rejected is not None:
            for message in body.get("messages") or []:
                content = message.get("content") if isinstance(message, dict) else None
                if isinstance(content, list) and any(
                    isinstance(p, dict) and p.get("type") == "image_url" for p in content
                ):
                    return self.images_rejected
        return None

    # --- protocol --------------------------------------------------------------------------

    def _handler(self) -> type[BaseHTTPRequestHandler]:
        server = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"

            def log_message(self, format: str, *args: Any) -> None:  # noqa: A002
                pass

            def _unauthorized(self) -> bool:
                if not server.api_key:
                    return False
                if self.headers.get("Authorization", "") == f"Bearer {server.api_key}":
                    return False
                body = {"error": {"message": "Incorrect API key provided", "code": 401}}
                self._send(401, json.dumps(body).encode())
                return True

            def do_GET(self) -> None:  # noqa: N802
                if self._unauthorized():
                    return
                if self.path.rstrip("/") != "/v1/models":
                    self._send(404, json.dumps({"error": {"message": "unknown path"}}).encode())
                    return
                listed = [
                    {"id": m, "object": "model", "owned_by": "scripted"} for m in server.models
                ]
                self._send(200, json.dumps({"object": "list", "data": listed}).encode())

            def do_POST(self) -> None:  # noqa: N802
                length = int(self.headers.get("Content-Length") or 0)
                raw = self.rfile.read(length)
                try:
                    body = json.loads(raw)
                except ValueError:
                    body = None
                with server._lock:
                    server.requests.append(
                        {
                            "path": self.path,
                            "headers": {k.lower(): v for k, v in self.headers.items()},
                            "body": body,
                        }
                    )
                if self._unauthorized():
                    return
                if self.path.rstrip("/") != "/v1/chat/completions":
                    self._send(404, json.dumps({"error": {"message": "unknown path"}}).encode())
                    return
                refusal = server._refusal(body)
                if refusal is not None:
                    self._send(refusal[0], json.dumps({"error": {"message": refusal[1]}}).encode())
                    return
                reply = server._pop()
                if reply is None:
                    msg = {"error": {"message": "chat_server: no reply queued for this request"}}
                    self._send(418, json.dumps(msg).encode())
                    return
                if reply.delay_s:
                    time.sleep(reply.delay_s)
                if reply.drop:
                    self.close_connection = True
                    self.connection.close()
                    return
                if reply.body is not None:
                    self._send(reply.status, reply.body)
                    return
                payload = json.dumps(_completion(body, reply)).encode()
                self._send(reply.status, payload, reply.trickle_s, reply.trickle_every_s)

            def _send(
                self, status: int, payload: bytes, trickle_s: float = 0.0, every_s: float = 0.5
            ) -> None:
                try:
                    self.send_response(status)
                    self.send_header("Content-Type", "application/json")
                    self.send_header("Content-Length", str(len(payload)))
                    self.end_headers()
                    sent, until = 0, time.monotonic() + trickle_s
                    while time.monotonic() < until and sent < len(payload) - 1:
                        self.wfile.write(payload[sent : sent + 1])
                        self.wfile.flush()
                        sent += 1
                        time.sleep(every_s)
                    self.wfile.write(payload[sent:])
                except (BrokenPipeError, ConnectionResetError, OSError):
                    pass  # the client gave up (timeout) before the scripted delay ended

        return Handler


def _completion(request: Any, reply: _Reply) -> dict[str, Any]:
    model = request.get("model", "scripted") if isinstance(request, dict) else "scripted"
    content = reply.content or ""
    usage = reply.usage or {
        "prompt_tokens": 10,
        "completion_tokens": max(1, len(content) // 4),
        "total_tokens": 10 + max(1, len(content) // 4),
    }
    return {
        "id": "chatcmpl-scripted",
        "object": "chat.completion",
        "created": int(time.time()),
        "model": model,
        "choices": [
            {
                "index": 0,
                "message": {"role": "assistant", "content": content},
                "finish_reason": reply.finish_reason,
            }
        ],
        "usage": usage,
        **(reply.extra or {}),
    }
