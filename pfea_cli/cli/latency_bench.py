"""`pfea latency-bench`: seconds from the end of speech to each stage and to pfea's first reply,
through the real daemon in real time (bench/latency.py measures; this wires and renders)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.table import Table

from pfea_cli import config as config_mod
from pfea_cli.cli import common as cli_common
from pfea_cli.cli.common import JsonFlag, console

Wavs = Annotated[
    list[Path] | None, typer.Option("--wav", help="also play this WAV (one command each)")
]


def latency_bench(
    n: Annotated[int, typer.Option("--n", min=0, help="generated commands to play")] = 8,
    wav: Wavs = None,
    scene: Annotated[int, typer.Option("--scene", help="sim scene the commands are said in")] = 4,
    ahead: Annotated[
        bool,
        typer.Option(
            "--ahead/--no-ahead",
            help="hear ahead in the trailing silence ([audio] speculate_after_s); --no-ahead "
            "waits for the endpoint as pfea did before",
        ),
    ] = True,
    window: Annotated[
        int | None, typer.Option("--window", help="Whisper window seconds ([asr] window_s)")
    ] = None,
    model: Annotated[str | None, typer.Option("--model", help="ASR model ([asr] model)")] = None,
    as_json: JsonFlag = False,
) -> None:
    """Play spoken commands into the daemon in real time; per stage p50/p95 after the end of
    speech (endpoint, transcript, plan, first reply audio) and endpoint -> first audio."""
    from pfea_cli.bench import latency as bench
    from pfea_cli.cli.voice import VOICE_ERRORS
    from pfea_cli.speech.whisper import cache_root

    cfg = _cfg(cli_common.load_config(), ahead, window, model)
    with cli_common.user_errors(*VOICE_ERRORS):
        clips = bench.generated_clips(cfg, cache_root(cfg.asr) / "asr-bench", n)
        clips += [bench.wav_clip(p) for p in wav or []]
        if not clips:
            cli_common.fail("nothing to play: give --n > 0 or --wav FILE")
        shown = cli_common.console_err if as_json else console
        with shown.status("loading the agent and the speech models ..."):
            rows, out = _measure(cfg, scene, clips)
    out.update(model=cfg.asr.model, window_s=cfg.asr.window_s, ahead=ahead, scene=scene)
    if as_json:
        typer.echo(cli_common.strict_json({**out, "turns": rows}))
        return
    _render(out, rows)


def _cfg(cfg: config_mod.Config, ahead: bool, window: int | None, model: str | None) -> Any:
    audio = cfg.audio if ahead else dataclasses.replace(cfg.audio, speculate_after_s=0.0)
    asr = cfg.asr
    if window is not None:
        asr = dataclasses.replace(asr, window_s=window)
    if model:
        asr = dataclasses.replace(asr, model=model)
    return dataclasses.replace(cfg, audio=audio, asr=asr)


def _measure(cfg: Any, scene: int, clips: list) -> tuple[list[dict], dict]:
    from pfea_cli.audio.playback import WavSink
    from pfea_cli.bench import latency as bench
    from pfea_cli.daemon import turns
    from pfea_cli.daemon.build import open_handler
    from pfea_cli.daemon.loop import Daemon
    from pfea_cli.rigs.open import OpenError
    from pfea_cli.sim.banner import quiet_stdout
    from pfea_cli.speech.asr import build_transcriber
    from pfea_cli.speech.tts import open_speaker

    probe = bench.Probe()
    with quiet_stdout(), cli_common.user_errors(OpenError):
        session = open_handler(cfg, scene, cfg.daemon.seed)
    handler = probe.handler(session)
    holder: dict[str, Any] = {}
    source = bench.PacedSource(clips, lambda: holder["d"].idle, cfg.audio.chunk_s)
    out_wav = Path(cfg.bench.out_dir) / "latency-replies.wav"
    d = Daemon(
        cfg,
        source,
        probe.transcriber(build_transcriber(cfg.asr)),
        open_speaker(cfg.tts.voice, cfg.tts),
        probe.sink(WavSink(out_wav, gap_s=cfg.tts.gap_s)),
        handler,
        hints=session.hints,
    )
    holder["d"] = d
    turns.warm_up(d)
    probe.hear(d)
    d.run()
    rows = bench.turn_times(probe, source, clips)
    return rows, bench.summary(rows)


def _render(out: dict, rows: list[dict]) -> None:
    table = Table("stage (after the end of speech)", "p50 s", "p95 s", "n")
    for name, st in out["stages"].items():
        table.add_row(cli_common.plain(name), f"{st['p50']:.2f}", f"{st['p95']:.2f}", str(st["n"]))
    e = out["endpoint_to_first_audio_s"]
    table.add_row(
        "endpoint -> first reply audio", f"{e['p50']:.2f}", f"{e['p95']:.2f}", str(e["n"])
    )
    console.print(table)
    load = ", ".join(f"{x:.2f}" for x in out["load_avg"])
    console.print(
        cli_common.plain(
            f"{out['heard']}/{out['commands']} commands heard; {out['model']}, window "
            f"{out['window_s']} s, hearing ahead {'on' if out['ahead'] else 'off'}; "
            f"{out['cpus']} CPUs, load average {load}"
        )
    )
