"""Asking back by voice in the daemon: an unsure transcript is asked back ("Did you mean: ...?"),
and the agent's own questions are spoken; the next utterance answers (yes / no / a correction),
and no answer cancels without moving. The audio is tone bursts through the real endpointer; a
scripted transcriber says what each burst was."""

from __future__ import annotations

import dataclasses
import threading
import time
from collections.abc import Callable, Iterator

import numpy as np
import pytest

from pfea_cli.audio.capture import WavSource
from pfea_cli.audio.playback import WavSink, write_wav
from pfea_cli.config import Config
from pfea_cli.daemon.loop import Daemon
from pfea_cli.language.bias import asr_hints
from pfea_cli.language.dialog import read_answer
from pfea_cli.messages import AsrHints, AudioChunk, Transcript
from tests.support.voice import RATE, ScriptedHandler, piper

SURE, UNSURE = -0.3, -1.6


class ScriptedTranscriber:
    """Each utterance is heard as the next (text, avg_logprob) of the script."""

    name = "scripted"

    def __init__(self, *script: tuple[str, float]) -> None:
        self.script = list(script)
        self.hints: list[AsrHints | None] = []

    def transcribe(self, utterance, hints=None) -> Transcript:
        self.hints.append(hints)
        text, lp = self.script.pop(0)
        return Transcript(text, self.name, "en", avg_logprob=lp, no_speech_prob=0.01,
                          compression_ratio=1.0, audio_s=utterance.seconds)  # fmt: skip


def bursts_wav(path, n: int) -> str:
    """n tone bursts (0.8 s each), 2.6 s of quiet after each, 1.5 s before the first."""
    rng = np.random.default_rng(0)
    tone = 0.1 * np.sin(2 * np.pi * 300 * np.arange(int(0.8 * RATE)) / RATE)
    parts = [np.zeros(int(1.5 * RATE))]
    for _ in range(n):
        parts += [tone, np.zeros(int(2.6 * RATE))]
    sig = np.concatenate(parts) + rng.standard_normal(sum(map(len, parts))) * 1e-3
    return str(write_wav(path, sig.astype(np.float32), RATE))


class AskingHandler(ScriptedHandler):
    """Asks which plate, like the agent loop does for an ambiguous object."""

    def __init__(self) -> None:
        super().__init__()
        self.answers: list[str | None] = []

    def handle(self, text: str, report: Callable[[str], None], ask=None) -> bool:
        self.commands.append(text)
        answer = ask("Which plate: the red plate or the white plate?") if ask else None
        self.answers.append(answer)
        if answer is None:
            report("Cancelled; nothing moved.")
            return False
        report(f"I put it on the {'white' if 'white' in answer else 'red'} plate.")
        return True


def replay(tmp_path, transcriber, handler, cfg: Config | None = None) -> Daemon:
    n = len(transcriber.script)
    cfg = cfg or Config()
    # tone bursts are no speech to a voice-activity model: the energy trigger alone here
    cfg = dataclasses.replace(cfg, audio=dataclasses.replace(cfg.audio, vad="none"))
    d = Daemon(
        cfg,
        WavSource(bursts_wav(tmp_path / "in.wav", n)),
        transcriber,
        piper(),
        WavSink(tmp_path / "said.wav"),
        handler,
        hints=lambda: ["apple", "pear", "red plate", "white plate"],
        sequential=True,
    )
    d.run()
    return d


def test_read_answer() -> None:
    assert read_answer("Yes.") == ("yes", "")
    assert read_answer("Yes please") == ("yes", "")
    assert read_answer("No.") == ("no", "")
    assert read_answer(None) == ("no", "")
    assert read_answer("No, put the pear on the plate.") == ("other", "put the pear on the plate.")
    assert read_answer("Put the pear on the plate") == ("other", "Put the pear on the plate")


def test_unsure_command_then_yes_runs_it(tmp_path) -> None:
    tr = ScriptedTranscriber(("Put the apple on the plate.", UNSURE), ("Yes.", SURE))
    handler = ScriptedHandler()
    d = replay(tmp_path, tr, handler)
    assert d.record.questions == ["Did you mean: put the apple on the plate?"]
    assert handler.commands == ["Put the apple on the plate."] and d.record.results == [True]
    assert "Did you mean: put the apple on the plate?" in d.speech.spoken
    assert tr.hints[0] == asr_hints(["apple", "pear", "red plate", "white plate"])


def test_unsure_command_then_no_cancels(tmp_path) -> None:
    tr = ScriptedTranscriber(("Put the apple on the plate.", UNSURE), ("No.", SURE))
    handler = ScriptedHandler()
    d = replay(tmp_path, tr, handler)
    assert handler.commands == [] and d.record.results == [False]
    assert d.record.replies == ["Cancelled; nothing moved."]


def test_unsure_command_then_a_correction_runs_the_correction(tmp_path) -> None:
    tr = ScriptedTranscriber(
        ("Put the pair on the plate.", UNSURE), ("No, put the pear on the red plate.", SURE)
    )
    handler = ScriptedHandler()
    replay(tmp_path, tr, handler)
    assert handler.commands == ["put the pear on the red plate."]


def test_unsure_command_and_silence_cancels(tmp_path) -> None:
    tr = ScriptedTranscriber(("Put the apple on the plate.", UNSURE))
    handler = ScriptedHandler()
    d = replay(tmp_path, tr, handler)
    assert d.record.questions and handler.commands == [] and d.record.results == [False]


def test_sure_command_is_not_asked_and_the_agent_question_is_answered_by_voice(tmp_path) -> None:
    tr = ScriptedTranscriber(("Put the apple on the plate.", SURE), ("The white one.", UNSURE))
    handler = AskingHandler()
    d = replay(tmp_path, tr, handler)
    assert d.record.questions == ["Which plate: the red plate or the white plate?"]
    assert handler.answers == ["The white one."]  # an answer is never asked back itself
    assert d.record.replies == ["I put it on the white plate."] and d.record.results == [True]


class QuietSource:
    """Room noise in real time until closed."""

    rate = RATE

    def __init__(self) -> None:
        self._closed = threading.Event()

    def chunks(self) -> Iterator[AudioChunk]:
        rng = np.random.default_rng(0)
        n, t = 512, 0
        while not self._closed.wait(n / RATE):
            yield AudioChunk((rng.standard_normal(n) * 1e-3).astype(np.float32), RATE, t / RATE)
            t += n

    def close(self) -> None:
        self._closed.set()


@pytest.mark.parametrize("answer", [None, "The red plate."])
def test_live_question_times_out_or_takes_a_typed_answer(tmp_path, answer) -> None:
    cfg = Config()
    cfg = dataclasses.replace(cfg, daemon=dataclasses.replace(cfg.daemon, ask_timeout_s=0.6))
    handler = AskingHandler()
    d = Daemon(
        cfg, QuietSource(), ScriptedTranscriber(), piper(), WavSink(tmp_path / "o.wav"), handler
    )
    runner = threading.Thread(target=d.run)
    runner.start()
    try:
        t0 = time.monotonic()
        assert d.submit("Put the apple on the plate.", origin="test")["accepted"]
        if answer:
            deadline = time.monotonic() + 10.0
            while not d.status.question and time.monotonic() < deadline:
                time.sleep(0.02)
            assert d.submit(answer, origin="socket") == {"accepted": True, "answer": True}
        assert d.wait_idle(15.0)
        took = time.monotonic() - t0
    finally:
        d.shutdown()
        runner.join(10.0)
    assert handler.answers == [answer]
    if answer is None:
        assert took >= 0.6 and d.record.results == [False] and d.status.question == ""
    else:
        assert d.record.results == [True] and d.record.replies == ["I put it on the red plate."]
