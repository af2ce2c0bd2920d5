"""End-of-speech -> transcript latency: Whisper in-process against the same model behind
wyoming-faster-whisper on loopback (a benchmark that prints numbers, not a test).

    python -m tests.support.wyoming_latency [--model tiny.en|base] [--n 20]

End of speech is when the endpointer hands the utterance over: the daemon then calls
`transcribe(utterance)`, so the latency is that call's wall time. Both engines run the same
CTranslate2 weights with int8, 2 threads, beam 1, language en; the calls are interleaved so
machine load hits both alike. The load average is printed with the numbers.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

from pfea_cli.config import AsrSettings
from pfea_cli.language.bias import asr_hints
from pfea_cli.speech.asr import build_transcriber
from pfea_cli.speech.whisper import resolve_model_dir
from tests.support.voice import CACHE, instruction, utterance
from tests.support.wyoming_servers import Server, asr_command, free_port

COMMANDS = (
    "Put the apple on the red plate.",
    "Place all the fruits onto the plate.",
    "Stack the blocks from largest to smallest.",
    "Move the lemon next to the white plate.",
    "Put the bar of soap in the box.",
    "Stop.",
    "Pick up the strawberry.",
    "Sort the fruits by colour.",
    "Put the orange in the bowl.",
    "Place the pear on the plate.",
)
SCENE = ("apple", "lemon", "strawberry", "orange", "red plate", "white plate", "bar of soap")


def ms(xs: list[float]) -> str:
    q = [x * 1000 for x in statistics.quantiles(xs, n=10)]
    return f"median {statistics.median(xs) * 1000:.0f} ms (p10 {q[0]:.0f}, p90 {q[-1]:.0f})"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--model", default="tiny.en")
    ap.add_argument("--n", type=int, default=20, help="calls per engine")
    args = ap.parse_args()
    local = AsrSettings(model=args.model, threads=2, cache_dir=str(CACHE))
    model_dir = resolve_model_dir(local)
    utts = [
        utterance(instruction(c, lead_s=0.3, trail_s=0.3, seed=i)) for i, c in enumerate(COMMANDS)
    ]
    hints = asr_hints(SCENE)
    tmp = Path(tempfile.mkdtemp(prefix="pfea-wy-latency-"))
    port = free_port()
    cmd = asr_command(f"tcp://127.0.0.1:{port}", tmp, model=model_dir)
    with Server(cmd, port, tmp / "server.log") as server:
        server.start()
        inproc = build_transcriber(local)
        wy = build_transcriber(AsrSettings(engine="wyoming", uri=server.uri, timeout_s=120.0))
        for t in (inproc, wy):  # warm up: first calls allocate
            t.transcribe(utts[0])
        got: dict[str, list[float]] = {"wyoming": [], "wait": [], "local": [], "local+bias": []}
        load0 = os.getloadavg()[0]
        for i in range(args.n):
            u = utts[i % len(utts)]
            for name, call in (
                ("wyoming", lambda: wy.transcribe(u)),
                ("local", lambda: inproc.transcribe(u)),
                ("local+bias", lambda: inproc.transcribe(u, hints)),
            ):
                t0 = time.perf_counter()
                call()
                got[name].append(time.perf_counter() - t0)
                if name == "wyoming":
                    got["wait"].append(wy.last_wait_s)
        load1 = os.getloadavg()[0]
    audio = statistics.mean(u.seconds for u in utts)
    print(
        f"Whisper {args.model} int8, 2 threads, beam 1; {args.n} calls each, interleaved; "
        f"utterances {audio:.1f} s on average; load average {load0:.1f} -> {load1:.1f} "
        f"on {os.cpu_count()} CPUs"
    )
    print(f"  in-process, no prompt:       {ms(got['local'])}")
    print(f"  in-process, scene prompt:    {ms(got['local+bias'])}")
    print(f"  Wyoming (whole call):        {ms(got['wyoming'])}")
    print(f"  Wyoming (audio-stop -> transcript): {ms(got['wait'])}")
    diffs = [a - b for a, b in zip(got["wyoming"], got["local"])]
    print(f"  Wyoming - in-process, paired: median {statistics.median(diffs) * 1000:+.0f} ms")


if __name__ == "__main__":
    main()
