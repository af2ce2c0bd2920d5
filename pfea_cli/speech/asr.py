"""Speech to text: the Transcriber protocol and the registry of engines.

Engines are found by name (`[asr] engine`) and their modules imported only when chosen, so
`pfea say` never pays for torch or funasr.
"""

from __future__ import annotations

import importlib
import importlib.util
import logging
from typing import Protocol

from pfea_cli.config import AsrSettings
from pfea_cli.messages import AsrHints, Transcript, Utterance

log = logging.getLogger(__name__)


class AsrError(RuntimeError):
    """The engine cannot load or transcribe; the message says how to fix it."""


class Transcriber(Protocol):
    name: str

    def transcribe(self, utterance: Utterance, hints: AsrHints | None = None) -> Transcript:
        """Text of one utterance. `hints`: words likely to be said, from the caller (engines
        that take no prompt ignore them)."""


# name -> (module, class, the packages it needs)
ENGINES: dict[str, tuple[str, str, tuple[str, ...]]] = {
    "faster-whisper": ("pfea_cli.speech.whisper", "WhisperTranscriber", ("faster_whisper",)),
    "sensevoice": ("pfea_cli.speech.sensevoice", "SenseVoiceTranscriber", ("funasr", "torch")),
    "wyoming": ("pfea_cli.speech.wyoming", "WyomingTranscriber", ("wyoming",)),
}


def build_transcriber(settings: AsrSettings) -> Transcriber:
    """The engine named in `settings`, loaded and ready (weights read once, here)."""
    if settings.engine not in ENGINES:
        raise AsrError(
            f"unknown asr.engine '{settings.engine}'; known engines: {', '.join(sorted(ENGINES))}"
        )
    module_name, cls_name, needs = ENGINES[settings.engine]
    for pkg in needs:
        if importlib.util.find_spec(pkg) is None:
            raise AsrError(
                f"asr.engine '{settings.engine}' needs the '{pkg}' package; "
                f"install it with `pip install {pkg.replace('_', '-')}`"
            )
    cls = getattr(importlib.import_module(module_name), cls_name)
    return cls(settings)


def realtime_factor(t: Transcript) -> float:
    """Compute seconds per second of audio (< 1 is faster than real time)."""
    return t.compute_s / t.audio_s if t.audio_s > 0 else 0.0
