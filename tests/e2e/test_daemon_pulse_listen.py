"""`pfea listen` as users run it, in its own process over the PulseAudio null sink (.ci/pulse.sh)
with the real agent in the simulator. Fails under CI=true without the sink; skips elsewhere."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest

from tests.support.cli import cli
from tests.support.voice import PULSE_DEVICE as DEVICE
from tests.support.voice import instruction_wav, play, stems, wait_for


@pytest.mark.slow
def test_pfea_listen_with_the_agent_over_the_null_sink(tmp_path, pulse, cfg_file) -> None:
    """`pfea listen` as users run it (own process, real agent in the simulator): it hears the
    instruction from the sink's monitor, places the fruits, speaks into the sink without hearing
    itself, and stops on `pfea shutdown`."""
    import json
    import os

    pytest.importorskip("pfea_cli.rigs.session")
    wav = instruction_wav(tmp_path / "cmd.wav", "Place the fruits onto the plate.")
    cfg_path = cfg_file  # Whisper tiny.en, the control socket in tmp_path
    cmd = [
        sys.executable,
        "-m",
        "pfea_cli.cli.main",
        "--config",
        str(cfg_path),
        "listen",
        "--scene",
        "4",
        "--device",
        DEVICE,
        "--output-device",
        DEVICE,
    ]
    log = tmp_path / "listen.log"  # a file, not a pipe nobody reads: a full pipe blocks pfea
    with open(log, "w") as out:
        proc = subprocess.Popen(
            cmd, env={**os.environ, **pulse}, stdout=out, stderr=subprocess.STDOUT
        )

    def status() -> dict:
        return json.loads(cli(cfg_path, "status", "--json"))

    def up() -> bool:
        assert proc.poll() is None, log.read_text()
        try:
            return status()["state"] == "listening"
        except AssertionError:
            return False

    try:
        wait_for(up, 60.0, "pfea listen to start")
        play(wav, pulse)
        wait_for(lambda: status()["commands"] == 1, 15.0, "the command")
        wait_for(lambda: status()["state"] == "listening", 60.0, "the task and its replies")
        time.sleep(2.6)  # pfea's own voice went into the sink it records: it must not be a command
        s = status()
        # the microphone stays open while pfea speaks (barge-in): its own voice is heard,
        # and never taken for a command
        assert s["commands"] == 1 and s["utterances"] >= 1 and s["errors"] == 0, s
        assert stems("place", "fruits", "plate") <= stems(s["command"])
        assert "plate" in s["last_reply"]
        print(f"\npfea listen latency: {s['latency_s']}")
        assert "shutting down" in cli(cfg_path, "shutdown")
        t0 = time.monotonic()
        try:
            assert proc.wait(30.0) == 0, log.read_text()
        except subprocess.TimeoutExpired:
            pytest.fail(f"pfea listen still running 30 s after shutdown:\n{log.read_text()}")
        print(f"shutdown took {time.monotonic() - t0:.1f} s")
    finally:
        if proc.poll() is None:
            proc.terminate()
            proc.wait(10.0)
