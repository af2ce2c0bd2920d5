"""Voice commands: `pfea say | devices | listen | replay | status | send | stop | shutdown`."""

from __future__ import annotations

import signal
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from types import SimpleNamespace
from typing import Annotated, Any

import typer

from pfea_cli import config as config_mod
from pfea_cli.audio.capture import AudioError
from pfea_cli.cli import common as cli_common
from pfea_cli.cli.common import JsonFlag, default, plain
from pfea_cli.daemon.control import ControlError
from pfea_cli.sim.banner import quiet_stdout
from pfea_cli.speech.asr import AsrError
from pfea_cli.speech.tts import TtsError

console = cli_common.console
VOICE_ERRORS = (AudioError, AsrError, TtsError, ControlError)

_STATE_STYLE = {
    "calibrating": "yellow",
    "listening": "green",
    "hearing": "bold green",
    "thinking": "cyan",
    "acting": "bold magenta",
    "speaking": "blue",
    "asking": "bold yellow",
    "stopped": "dim",
}

Voice = Annotated[
    str | None, typer.Option("--voice", help=f"voices/NAME.toml ({default('tts', 'voice')})")
]
Scene = Annotated[
    int | None, typer.Option("--scene", help=f"sim scene ({default('daemon', 'scene')})")
]
Seed = Annotated[
    int | None, typer.Option("--seed", help=f"scene seed ({default('daemon', 'seed')})")
]
Device = Annotated[
    str | None,
    typer.Option(
        "--device", help=f"input device name or index ({default('audio', 'device')}, the system's)"
    ),
]
OutputDevice = Annotated[
    str | None,
    typer.Option(
        "--output-device",
        help=f"output device name or index ({default('audio', 'output_device')}, the system's)",
    ),
]
Frames = Annotated[
    str | None,
    typer.Option("--frames", help="[arm] kind = jaka: camera frames from DIR (else a RealSense)"),
]


def status_line(s: Any) -> str:
    """One line of the daemon's state, noise level and what it last heard and said."""
    style = _STATE_STYLE.get(s.state, "white")
    thr = f"{s.threshold_dbfs:.0f}" if s.threshold_dbfs is not None else "?"
    noise = f"{s.noise_dbfs:.0f}" if s.noise_dbfs is not None else "?"
    line = f"[{style}]{plain(s.state):<11}[/{style}] noise {noise} dBFS, gate {thr} dBFS"
    if s.heard:
        line += f" | heard: [italic]{plain(s.heard[:60])}[/italic]"
    if s.last_reply:
        line += f" | said: {plain(s.last_reply[:60])}"
    return line


def _agent(cfg: config_mod.Config, scene: int, seed: int, frames: str | None = None) -> Any:
    """The agent session the daemon hands commands to."""
    from pfea_cli.daemon.build import open_handler
    from pfea_cli.rigs.open import OpenError

    with quiet_stdout(), cli_common.user_errors(OpenError):
        return open_handler(cfg, scene, seed, frames or None)


def _cfg_with(
    cfg: config_mod.Config,
    device: str | None = None,
    output_device: str | None = None,
    voice: str | None = None,
) -> config_mod.Config:
    if device:
        cfg = config_mod.replace(cfg, "audio", device=device)
    if output_device:
        cfg = config_mod.replace(cfg, "audio", output_device=output_device)
    if voice:
        cfg = config_mod.replace(cfg, "tts", voice=voice)
    return cfg


def say(
    text: Annotated[str, typer.Argument(help="what to say")],
    voice: Voice = None,
    out: Annotated[
        Path | None, typer.Option("--out", help="write a WAV instead of playing it")
    ] = None,
) -> None:
    """Speak TEXT with a voice (Piper by default, offline)."""
    from pfea_cli.audio.playback import SpeakerSink, write_wav
    from pfea_cli.speech.tts import open_speaker

    cfg = cli_common.load_config()
    with cli_common.user_errors(*VOICE_ERRORS):
        speaker = open_speaker(voice or cfg.tts.voice, cfg.tts)
        t0 = time.perf_counter()
        audio = speaker.synthesize(text)
        took = time.perf_counter() - t0
        if out:
            write_wav(out, audio.samples, audio.rate)
        else:
            sink = SpeakerSink(cfg.audio.output_device)
            try:
                sink.play(audio)
            finally:
                sink.close()
    where = f" -> {out}" if out else ""
    console.print(
        f"{plain(speaker.name)}: {audio.seconds:.2f} s of speech in {took:.2f} s "
        f"({audio.seconds / max(took, 1e-6):.0f}x real time){plain(where)}"
    )


def devices() -> None:
    """List audio devices (pass a name or index to --device / --output-device)."""
    from rich.table import Table

    from pfea_cli.audio.capture import list_devices

    with cli_common.user_errors(*VOICE_ERRORS):
        found = list_devices()
    table = Table("#", "name", "in", "out", "rate", "default")
    for d in found:
        mark = ", ".join(
            k for k, v in (("input", d.is_default_input), ("output", d.is_default_output)) if v
        )
        table.add_row(
            str(d.index),
            plain(d.name),
            str(d.inputs),
            str(d.outputs),
            f"{d.default_rate:.0f}",
            mark,
        )
    console.print(table)


@contextmanager
def _shutdown_on_signals(daemon: Any) -> Iterator[None]:
    """Ctrl-C and SIGTERM shut the daemon down cleanly while it runs."""
    previous = {
        sig: signal.signal(sig, lambda *_: daemon.shutdown())
        for sig in (signal.SIGINT, signal.SIGTERM)
    }
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def listen(
    scene: Scene = None,
    seed: Seed = None,
    device: Device = None,
    output_device: OutputDevice = None,
    voice: Voice = None,
    wav: Annotated[
        Path | None, typer.Option("--wav", help="listen to a WAV in real time, not the mic")
    ] = None,
    out: Annotated[Path | None, typer.Option("--out", help="write what pfea says to a WAV")] = None,
    frames: Frames = None,
) -> None:
    """Run the voice daemon until `pfea shutdown`, Ctrl-C or SIGTERM."""
    from pfea_cli.cli.doctor import preflight
    from pfea_cli.daemon.build import Wiring, build_daemon
    from pfea_cli.daemon.control import socket_path

    preflight(device, output_device, voice, wav, out)  # `pfea doctor`'s quick checks, one line
    cfg = _cfg_with(cli_common.load_config(), device, output_device, voice)
    scene = cfg.daemon.scene if scene is None else scene
    seed = cfg.daemon.seed if seed is None else seed
    with cli_common.user_errors(*VOICE_ERRORS):
        handler = _agent(cfg, scene, seed, frames)
        with console.status("loading speech models ...") as live:
            daemon = build_daemon(
                cfg,
                handler,
                Wiring(wav=wav, out=out, frames=frames or None),
                on_status=lambda s: live.update(status_line(s)),
                on_utterance=None if console.is_terminal else _log_line,
            )
            with _shutdown_on_signals(daemon):
                console.print(
                    f"control socket {plain(str(socket_path(cfg.daemon)))}; "
                    "`pfea send TEXT`, `pfea stop`, `pfea shutdown`"
                )
                status = daemon.run()  # a microphone never ends; a --wav does
    console.print(f"stopped: {status.commands} commands, {status.errors} errors")


def _log_line(line: str) -> None:
    """A service or a log file: one timestamped plain line per utterance (no markup)."""
    typer.echo(f"{time.strftime('%Y-%m-%d %H:%M:%S')} {line}")


def replay(
    file: Annotated[Path, typer.Argument(help="WAV with one or more spoken commands")],
    scene: Scene = None,
    seed: Seed = None,
    out: Annotated[Path, typer.Option("--out", help="WAV of what pfea says")] = Path("replies.wav"),
    voice: Voice = None,
    as_json: Annotated[bool, typer.Option("--json", help="print the result as JSON")] = False,
) -> None:
    """One WAV through endpoint -> ASR -> agent -> TTS, replies written to --out."""
    from pfea_cli.daemon.build import Wiring, build_daemon

    cfg = _cfg_with(cli_common.load_config(), voice=voice)
    scene = cfg.daemon.scene if scene is None else scene
    seed = cfg.daemon.seed if seed is None else seed
    with cli_common.user_errors(*VOICE_ERRORS):
        handler = _agent(cfg, scene, seed)
        wiring = Wiring(wav=file, out=out, replay=True, control_socket=False)
        daemon = build_daemon(cfg, handler, wiring)
        status = daemon.run()
    result = _replay_result(file, out, daemon.record, status)
    if as_json:
        cli_common.print_json(result)
    else:
        _print_replay(daemon.record, result, out)
    if not result["success"]:
        raise typer.Exit(1)


def _replay_result(file: Path, out: Path, rec: Any, status: Any) -> dict[str, Any]:
    transcripts = [
        {
            "text": t.text,
            "engine": t.engine,
            "language": t.language,
            "audio_s": round(t.audio_s, 3),
            "compute_s": round(t.compute_s, 3),
            "avg_logprob": t.avg_logprob,
            "gate": j.action,
            "gate_reason": j.reason,
        }
        for t, j in zip(rec.transcripts, rec.judgements)
    ]
    return {
        "file": str(file),
        "out": str(out),
        "transcripts": transcripts,
        "questions": rec.questions,
        "replies": rec.replies,
        "results": rec.results,
        "success": bool(rec.results) and all(rec.results),
        "errors": status.errors,
        "last_error": status.last_error,
    }


def _print_replay(rec: Any, result: dict[str, Any], out: Path) -> None:
    for t, j in zip(rec.transcripts, rec.judgements):
        why = f" [dim]({j.action}: {plain(j.reason)})[/dim]" if j.reason else ""
        console.print(f"heard: [italic]{plain(t.text)}[/italic]{why}")
    for q in rec.questions:
        console.print(f"asked: {plain(q)}")
    for r in rec.replies:
        console.print(f"said:  {plain(r)}")
    done = "success" if result["success"] else "not done"
    console.print(f"{done}; replies in {plain(str(out))}")


def _ask(message: dict[str, Any]) -> dict[str, Any]:
    """One request to the running daemon's control socket."""
    from pfea_cli.daemon.control import request, socket_path

    cfg = cli_common.load_config()
    with cli_common.user_errors(ControlError):
        return request(socket_path(cfg.daemon), message, cfg.daemon.socket_timeout_s)
    raise AssertionError("unreachable")


SnapshotOption = Annotated[
    str | None,
    typer.Option(
        "--snapshot",
        help="also write what the daemon's camera and perception see now to this .png "
        "(between commands)",
    ),
]


def status(as_json: JsonFlag = False, snapshot: SnapshotOption = None) -> None:
    """What the running daemon is doing."""
    if snapshot:
        path = str(Path(snapshot).expanduser().resolve())
        if not path.endswith(".png"):
            cli_common.fail(f"--snapshot {plain(snapshot)}: name a .png file")
        shot = _ask({"cmd": "snapshot", "path": path})
        console.print(f"{plain(shot.get('seen', ''))}; wrote {plain(path)}", highlight=False)
    s = _ask({"cmd": "status"})["status"]
    if as_json:
        cli_common.print_json(s)
        return
    console.print(status_line(SimpleNamespace(**s)))
    lat = plain(", ".join(f"{k} {v:.2f} s" for k, v in s["latency_s"].items()))
    console.print(
        f"{s['commands']} commands, {s['utterances']} utterances, "
        f"{s['errors']} errors" + (f"; latency: {lat}" if lat else "")
    )


def send(text: Annotated[str, typer.Argument(help="a typed command, as if spoken")]) -> None:
    """Give the running daemon a command."""
    reply = _ask({"cmd": "send", "text": text})
    if not reply.get("accepted"):
        cli_common.fail(f"not accepted: {reply.get('reason', '?')}")
    console.print("stopping" if reply.get("stopped") else "accepted")


def stop() -> None:
    """Halt the arm's current motion now."""
    _ask({"cmd": "stop"})
    console.print("stop sent")


def shutdown() -> None:
    """Stop the running daemon (arm stopped, streams closed)."""
    _ask({"cmd": "shutdown"})
    console.print("shutting down")
