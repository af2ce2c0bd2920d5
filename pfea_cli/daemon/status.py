"""What the daemon is doing, as `pfea status` shows it."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any


@dataclass
class Status:
    state: str = "starting"
    """calibrating / listening / hearing / thinking / acting / speaking / asking / stopped."""
    audio: str = "ok"
    """'ok', or what went wrong with the microphone or speaker (being reopened)."""
    noise_dbfs: float | None = None
    threshold_dbfs: float | None = None
    level_dbfs: float = -120.0
    heard: str = ""
    """Last transcript."""
    command: str = ""
    """Command being (or last) carried out."""
    last_reply: str = ""
    question: str = ""
    """The question waiting for an answer; empty when none."""
    utterances: int = 0
    commands: int = 0
    errors: int = 0
    last_error: str = ""
    latency_s: dict[str, float] = field(default_factory=dict)
    """Last per-stage latencies, seconds: transcribe, handle, endpoint_to_reply (endpoint fired ->
    first reply audible), speech_end_to_reply (the same plus the endpoint's silence)."""

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)
