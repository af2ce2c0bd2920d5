"""Voice commands: `pfea say | devices | listen | replay | status | send | stop | shutdown`."""

from __future__ import annotations

import json
import signal
import time
from pathlib import Path
from typing import Any

import typer
from rich.markup import escape

from pfea_cli import config as config_mod
from pfea_cli.audio.capture import AudioError
from pfea_cli.cli import asr_bench as cli_asr_bench
from pfea_cli.cli import common as cli_common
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
    "stopped": "dim",
}


def _status_line(s: Any) -> str:
    style = _STATE_STYLE.get(s.state, "white")
    thr = f"{s.threshold_dbfs:.0f}" if s.threshold_dbfs is not None else "?"
    noise = f"{s.noise_dbfs:.0f}" if s.noise_dbfs is not None else "?"
    line = f"[{style}]{s.state:<11}[/{style}] noise {noise} dBFS, gate {thr} dBFS"
    if s.heard:
        line += f" | heard: [italic]{s.heard[:60]}[/italic]"
    if s.last_reply:
        line += f" | said: {s.last_reply[:60]}"
    return line


# One-line errors, escaped (UserError is turned into one by cli.py's guard on every command).
_stdout_to_stderr = quiet_stdout


def _agent(cfg: config_mod.Config, scene: int, seed: int, frames: str = "") -> Any:
    """The agent session the daemon hands commands to."""
    from pfea_cli.daemon.build import open_handler
    from pfea_cli.rigs.open import OpenError

    with _stdout_to_stderr(), cli_common.user_errors(OpenError):
        return open_handler(cfg, scene, seed, frames or None)


def _cfg_with(cfg: config_mod.Config, device: str, output_device: str, voice: str):
    if device:
        cfg = config_mod.replace(cfg, "audio", device=device)
    if output_device:
        cfg = config_mod.replace(cfg, "audio", output_device=output_device)
    if voice:
        cfg = config_mod.replace(cfg, "tts", voice=voice)
    return cfg


def register(app: typer.Typer) -> None:
    cli_asr_bench.register(app)

    @app.command()
    def say(
        text: str = typer.Argument(..., help="what to say"),
        voice: str = typer.Option("", "--voice", help="voices/NAME.toml (default: [tts] voice)"),
        out: Path = typer.Option(None, "--out", help="write a WAV instead of playing it"),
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
            f"{speaker.name}: {audio.seconds:.2f} s of speech in {took:.2f} s "
            f"({audio.seconds / max(took, 1e-6):.0f}x real time){where}"
        )

    @app.command()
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
                str(d.index), d.name, str(d.inputs), str(d.outputs), f"{d.default_rate:.0f}", mark
            )
        console.print(table)

    @app.command()
    def listen(
        scene: int = typer.Option(-1, "--scene", help="sim scene (default: [daemon] scene)"),
        seed: int = typer.Option(-1, "--seed", help="scene seed (default: [daemon] seed)"),
        device: str = typer.Option("", "--device", help="input device name or index"),
        output_device: str = typer.Option("", "--output-device", help="output device"),
        voice: str = typer.Option("", "--voice", help="voices/NAME.toml"),
        wav: Path = typer.Option(None, "--wav", help="listen to a WAV in real time, not the mic"),
        out: Path = typer.Option(None, "--out", help="write what pfea says to a WAV"),
        frames: str = typer.Option(
            "", "--frames", help="[arm] kind = jaka: camera frames from DIR (else a RealSense)"
        ),
    ) -> None:
        """Run the voice daemon until `pfea shutdown`, Ctrl-C or SIGTERM."""
        from pfea_cli.daemon.build import Wiring, build_daemon
        from pfea_cli.daemon.control import socket_path

        cfg = _cfg_with(cli_common.load_config(), device, output_device, voice)
        with cli_common.user_errors(*VOICE_ERRORS):
            handler = _agent(
                cfg,
                cfg.daemon.scene if scene < 0 else scene,
                cfg.daemon.seed if seed < 0 else seed,
                frames,
            )
            with console.status("loading speech models ...") as live:
                daemon = build_daemon(
                    cfg,
                    handler,
                    Wiring(wav=wav, out=out, frames=frames or None),
                    on_status=lambda s: live.update(_status_line(s)),
                )
                previous = {
                    sig: signal.signal(sig, lambda *_: daemon.shutdown())
                    for sig in (signal.SIGINT, signal.SIGTERM)
                }
                console.print(
                    f"control socket {socket_path(cfg.daemon)}; "
                    "`pfea send TEXT`, `pfea stop`, `pfea shutdown`"
                )
                try:
                    status = daemon.run()  # a microphone never ends; a --wav does
                finally:
                    for sig, handler_ in previous.items():
                        signal.signal(sig, handler_)
        console.print(f"stopped: {status.commands} commands, {status.errors} errors")

    @app.command()
    def replay(
        file: Path = typer.Argument(..., help="WAV with one or more spoken commands"),
        scene: int = typer.Option(-1, "--scene", help="sim scene (default: [daemon] scene)"),
        seed: int = typer.Option(-1, "--seed", help="scene seed (default: [daemon] seed)"),
        out: Path = typer.Option(Path("replies.wav"), "--out", help="WAV of what pfea says"),
        voice: str = typer.Option("", "--voice", help="voices/NAME.toml"),
        as_json: bool = typer.Option(False, "--json", help="print the result as JSON"),
    ) -> None:
        """One WAV through endpoint -> ASR -> agent -> TTS, replies written to --out."""
        from pfea_cli.daemon.build import Wiring, build_daemon

        cfg = _cfg_with(cli_common.load_config(), "", "", voice)
        with cli_common.user_errors(*VOICE_ERRORS):
            handler = _agent(
                cfg, cfg.daemon.scene if scene < 0 else scene, cfg.daemon.seed if seed < 0 else seed
            )
            daemon = build_daemon(
                cfg, handler, Wiring(wav=file, out=out, replay=True, control_socket=False)
            )
            status = daemon.run()
        rec = daemon.record
        result = {
            "file": str(file),
            "out": str(out),
            "transcripts": [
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
            ],
            "questions": rec.questions,
            "replies": rec.replies,
            "results": rec.results,
            "success": bool(rec.results) and all(rec.results),
            "errors": status.errors,
            "last_error": status.last_error,
        }
        if as_json:
            console.print_json(json.dumps(result))
        else:
            for t, j in zip(rec.transcripts, rec.judgements):
                why = f" [dim]({j.action}: {escape(j.reason)})[/dim]" if j.reason else ""
                console.print(f"heard: [italic]{escape(t.text)}[/italic]{why}")
            for q in rec.questions:
                console.print(f"asked: {escape(q)}")
            for r in rec.replies:
                console.print(f"said:  {r}")
            console.print(f"{'success' if result['success'] else 'not done'}; replies in {out}")
        if not result["success"]:
            raise typer.Exit(1)

    def _ask(message: dict[str, Any]) -> dict[str, Any]:
        from pfea_cli.daemon.control import request, socket_path

        cfg = cli_common.load_config()
        with cli_common.user_errors(ControlError):
            return request(socket_path(cfg.daemon), message, cfg.daemon.socket_timeout_s)
        raise AssertionError("unreachable")

    @app.command()
    def status(as_json: bool = typer.Option(False, "--json", help="print JSON")) -> None:
        """What the running daemon is doing."""
        s = _ask({"cmd": "status"})["status"]
        if as_json:
            console.print_json(json.dumps(s))
            return
        from types import SimpleNamespace

        console.print(_status_line(SimpleNamespace(**s)))
        lat = ", ".join(f"{k} {v:.2f} s" for k, v in s["latency_s"].items())
        console.print(
            f"{s['commands']} commands, {s['utterances']} utterances, "
            f"{s['errors']} errors" + (f"; latency: {lat}" if lat else "")
        )

    @app.command()
    def send(text: str = typer.Argument(..., help="a typed command, as if spoken")) -> None:
        """Give the running daemon a command."""
        reply = _ask({"cmd": "send", "text": text})
        if not reply.get("accepted"):
            cli_common.fail(f"not accepted: {reply.get('reason', '?')}")
        console.print("stopping" if reply.get("stopped") else "accepted")

    @app.command()
    def stop() -> None:
        """Halt the arm's current motion now."""
        _ask({"cmd": "stop"})
        console.print("stop sent")

    @app.command()
    def shutdown() -> None:
        """Stop the running daemon (arm stopped, streams closed)."""
        _ask({"cmd": "shutdown"})
        console.print("shutting down")
