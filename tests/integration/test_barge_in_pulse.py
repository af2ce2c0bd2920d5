"""Barge-in over the PulseAudio null sink, whose monitor is the microphone: everything pfea says
comes straight back into its input, through the echo canceller. A whole task spoken verbosely
must be heard as 0 commands."""

from __future__ import annotations

import threading
import time

from pfea_cli.audio.capture import MicSource
from pfea_cli.audio.echo import Reference
from pfea_cli.audio.playback import SpeakerSink
from pfea_cli.config import Config, TtsSettings
from pfea_cli.daemon.loop import Daemon
from tests.support.voice import PULSE_DEVICE as DEVICE
from tests.support.voice import piper, wait_for, whisper


def daemon(cfg: Config, handler) -> tuple[Daemon, threading.Thread]:
    sink = SpeakerSink(DEVICE, rate=cfg.audio.rate)  # as build_daemon wires it for barge-in
    sink.reference = Reference(cfg.audio.rate)
    d = Daemon(cfg, MicSource(DEVICE).open(), whisper("tiny.en"), piper(), sink, handler)
    t = threading.Thread(target=d.run, name="daemon-under-test")
    t.start()
    wait_for(lambda: d.status.state == "listening", 10.0, "calibration")
    return d, t


class Talker:
    """A handler that tells, step by step, what it is doing (the agent in verbose mode), and
    keeps 'moving' until stopped or `move_s` have passed."""

    def __init__(self, steps: tuple[str, ...], move_s: float) -> None:
        self.steps = steps
        self.move_s = move_s
        self.commands: list[str] = []
        self.stopped_at: float | None = None
        self._stop = threading.Event()

    def handle(self, text: str, report) -> bool:
        self.commands.append(text)
        self._stop.clear()
        for step in self.steps:
            report(step)
            if self._stop.wait(self.move_s / len(self.steps)):
                return False
        return True

    def stop(self) -> None:
        if self.stopped_at is None:
            self.stopped_at = time.monotonic()
        self._stop.set()


STEPS = (
    "Plan: 1) Put the apple on the plate. 2) Put the banana on the plate. 3) Put the pear on "
    "the plate.",
    "Step 1 of 3: Placed the apple on the plate.",
    "Step 2 of 3: Placed the banana on the plate.",
    "Step 3 of 3: Placed the pear on the plate.",
    "Done: the apple, the banana and the pear are on the plate; the cup stays where it is.",
)


def test_a_whole_task_with_its_voice_fed_back_hears_no_command(pulse) -> None:
    cfg = Config(tts=TtsSettings(speak_steps=True))
    handler = Talker(STEPS, move_s=6.0)
    d, runner = daemon(cfg, handler)
    try:
        assert d.submit("Put the fruits on the plate.", origin="typed")["accepted"]
        assert d.wait_idle(60.0)
        time.sleep(3.0)  # long enough for the last echo to end as an utterance
        assert d.speech.spoken == list(STEPS)
        heard = [t.text for t in d.record.transcripts]
        assert heard, "pfea's voice never reached its microphone: the test tests nothing"
        assert handler.commands == ["Put the fruits on the plate."], heard
        assert d.status.commands == 1
        print(f"\nheard its own voice {len(heard)} times, 0 commands: {heard}")
    finally:
        d.shutdown()
        runner.join(15.0)
