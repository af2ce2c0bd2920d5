"""`pfea asr-bench`: WER, right-action share and real-time factor, scene biasing on and off
(bench/asr.py measures; this module parses flags and renders)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.table import Table

from pfea_cli import config as config_mod
from pfea_cli.cli import common as cli_common
from pfea_cli.cli.common import default, plain

console = cli_common.console

COLUMNS = (
    "bias",
    "voice",
    "SNR dB",
    "n",
    "WER",
    "right",
    "asked (ok)",
    "wrong",
    "refused",
    "dropped",
    "RTF",
)

Quick = Annotated[bool, typer.Option("--quick", help="six commands, to try it (~1 min)")]
Model = Annotated[
    str | None, typer.Option("--model", help=f"ASR model ({default('asr', 'model')})")
]
Snr = Annotated[list[float], typer.Option("--snr", help="noise levels, dB SNR")]
Noise = Annotated[str, typer.Option("--noise", help="'pink' or 'white'")]
Voices = Annotated[
    list[str] | None,
    typer.Option("--voice", help="only these voices (piper-joe, espeak-0.8x, espeak-1.3x)"),
]
Cache = Annotated[
    Path | None,
    typer.Option("--cache", help="synthesised speech (default: <asr cache>/asr-bench)"),
]
Json = Annotated[bool, typer.Option("--json", help="print the rows as JSON")]
Misheard = Annotated[bool, typer.Option("--misheard", help="list each wrong plan")]


def asr_bench(
    quick: Quick = False,
    model: Model = None,
    snr: Snr = [20.0, 5.0],  # noqa: B006 - typer copies it; never mutated
    noise: Noise = "pink",
    voice: Voices = None,
    cache: Cache = None,
    as_json: Json = False,
    show_misheard: Misheard = False,
) -> None:
    """Spoken-command suite: the paper's instructions and paraphrases in several voices and
    noise levels, transcribed with and without the scene's vocabulary."""
    from pfea_cli.bench import asr as bench
    from pfea_cli.cli.voice import VOICE_ERRORS
    from pfea_cli.speech.asr import build_transcriber
    from pfea_cli.speech.whisper import cache_root

    if noise not in ("pink", "white"):
        raise typer.BadParameter("--noise must be 'pink' or 'white'")
    cfg = cli_common.load_config()
    if model:
        cfg = config_mod.replace(cfg, "asr", model=model)
    voices = [v for v in bench.VOICES if not voice or v.name in voice]
    if not voices:
        known = ", ".join(v.name for v in bench.VOICES)
        cli_common.fail(f"no voice among {voice}; known: {known}")
    cache_dir = cache or cache_root(cfg.asr) / "asr-bench"
    commands = bench.suite(quick)
    with cli_common.user_errors(*VOICE_ERRORS):
        with cli_common.console_err.status("loading the ASR ..."):
            transcriber = build_transcriber(cfg.asr)
        shown = cli_common.console_err if as_json else console  # --json: stdout is JSON
        with shown.status("transcribing ...") as live:

            def progress(line: str) -> None:
                shown.log(plain(line))
                live.update(plain(line))

            rows = bench.run(cfg, transcriber, commands, voices, snr, noise, cache_dir, progress)
    examples = bench.gate_examples(cfg)
    if as_json:
        out = [r.to_json() for r in bench.iter_table(rows)]
        gates = [{"text": t, "avg_logprob": lp, "gate": a, "reason": r} for t, lp, a, r in examples]
        said = {"model": cfg.asr.model, "noise": noise, "rows": out, "gate": gates}
        typer.echo(cli_common.strict_json(said))
        return
    _print(cfg, rows, len(commands), noise, examples, show_misheard)


def _print(cfg: Any, rows: Any, n: int, noise: str, examples: Any, show_misheard: bool) -> None:
    from pfea_cli.bench import asr as bench

    console.print(
        f"{n} commands, {plain(cfg.asr.engine)} {plain(cfg.asr.model)}, {noise} noise, "
        f"{bench.LEAD_S} s lead / {bench.TRAIL_S} s trail; WER of what passes the gate; "
        "right = acted with the clean text's plan; wrong = acted on another plan; refused = "
        "no steps, nothing moved; asked (ok) = asked back (and a yes would be right)"
    )
    console.print(_table(bench.iter_table(rows)))
    for text, lp, action, reason in examples:
        why = f" ({plain(reason)})" if reason else ""
        console.print(plain(f"gate: {text} at log-prob {lp:.2f} -> {action}") + why)
    if show_misheard:
        _print_misheard(rows)


def _table(rows: Any) -> Table:
    table = Table(*COLUMNS)
    for r in rows:
        table.add_row(
            "on" if r.bias else "off",
            plain(r.voice),
            "all" if math.isnan(r.snr_db) else f"{r.snr_db:.0f}",
            str(r.n),
            f"{r.wer:.1%}",
            f"{r.right / max(1, r.n):.0%}",
            f"{r.asked} ({r.asked_right})",
            str(r.wrong),
            str(r.refused),
            str(r.dropped),
            f"{r.rtf:.3f}",
        )
    return table


def _print_misheard(rows: Any) -> None:
    for r in rows:
        for cid, text, heard in r.misheard:
            bias = "on" if r.bias else "off"
            console.print(
                f"[dim]{bias} {plain(r.voice)} {r.snr_db:.0f} dB {plain(cid)}:[/dim] "
                f"{plain(text)} -> {plain(heard)}",
                highlight=False,
            )
