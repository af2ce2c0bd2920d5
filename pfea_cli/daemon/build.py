"""One wiring of the voice pipeline for `pfea listen` and `pfea replay`:

    source -> endpointer -> transcriber -> agent session -> speech queue -> sink

listen reads the microphone (or a WAV in real time) and plays to the speaker; replay reads a WAV
as fast as the pipeline goes, one command at a time, and writes what pfea says to a WAV.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pfea_cli.config import Config
from pfea_cli.daemon.control import socket_path
from pfea_cli.daemon.loop import Daemon
from pfea_cli.daemon.status import Status


@dataclass(frozen=True)
class Wiring:
    """Where audio comes from and goes to."""

    wav: Path | None = None
    """Read this WAV instead of the microphone."""
    out: Path | None = None
    """Write what pfea says to this WAV (replay: instead of playing it)."""
    replay: bool = False
    """WAV replay: as fast as possible, each command and its replies before reading on."""
    frames: str | None = None
    """Real arm: the camera's published frames directory (else a RealSense)."""
    control_socket: bool = True
    """Serve `pfea send/status/stop/shutdown` on the control socket."""


def open_handler(cfg: Config, scene: int, seed: int, frames: str | None = None) -> Any:
    """The agent session commands go to (the rig `[arm] kind` names)."""
    from pfea_cli.rigs.open import open_session

    return open_session(cfg, scene, seed, frames=frames)


def build_daemon(
    cfg: Config,
    handler: Any,
    wiring: Wiring,
    on_status: Callable[[Status], None] | None = None,
    on_utterance: Callable[[str], None] | None = None,
) -> Daemon:
    """Load the speech engines and wire every stage to `handler` (an agent session, or any
    CommandHandler). Engines are loaded here, once, before the first word is heard."""
    from pfea_cli.audio.capture import MicSource, WavSource
    from pfea_cli.audio.echo import Reference
    from pfea_cli.audio.playback import SpeakerSink, WavSink, default_sink
    from pfea_cli.speech.asr import build_transcriber
    from pfea_cli.speech.tts import open_speaker

    transcriber = build_transcriber(cfg.asr)
    speaker = open_speaker(cfg.tts.voice, cfg.tts)
    source: Any
    if wiring.replay:
        if wiring.wav is None:
            raise ValueError("replay needs a WAV")
        source = WavSource(
            wiring.wav, cfg.audio.rate, cfg.audio.chunk_s, tail_s=cfg.audio.silence_end_s
        )
        sink: Any = WavSink(wiring.out or Path("replies.wav"), gap_s=cfg.tts.gap_s)
    else:
        if wiring.wav is not None:
            source = WavSource(wiring.wav, cfg.audio.rate, cfg.audio.chunk_s, speed=1.0, tail_s=3.0)
        else:
            source = MicSource(cfg.audio.device, cfg.audio.rate, cfg.audio.chunk_s)
            source.open()
        sink = default_sink(cfg.audio.output_device, wiring.out, gap_s=cfg.tts.gap_s)
        if isinstance(sink, SpeakerSink) and cfg.audio.barge_in and cfg.audio.echo_cancel != "none":
            # played at the microphone's rate, so what is played is the canceller's reference
            sink = SpeakerSink(cfg.audio.output_device, rate=cfg.audio.rate)
            sink.reference = Reference(cfg.audio.rate)
    hints = getattr(handler, "hints", None)
    return Daemon(
        cfg,
        source,
        transcriber,
        speaker,
        sink,
        handler,
        socket_path=socket_path(cfg.daemon) if wiring.control_socket else None,
        on_status=on_status,
        hints=hints if callable(hints) else None,
        sequential=wiring.replay,
        on_utterance=on_utterance,
    )
