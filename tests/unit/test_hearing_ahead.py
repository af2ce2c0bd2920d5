"""The endpointer's events and hearing ahead, without models: hysteresis, the VAD's veto, early
audio with the final utterance's bounds, a resumption that makes the guess stale, pfea's own
words taken out, the acknowledgement, garbled transcripts asked back, Whisper's loops cut."""

from __future__ import annotations

import dataclasses
import threading

import numpy as np
import pytest

from pfea_cli.audio.endpoint import Endpointer
from pfea_cli.config import AsrSettings, AudioSettings
from pfea_cli.daemon.hearing import Hearing, key_of
from pfea_cli.daemon.replies import Replies
from pfea_cli.language.dialog import acknowledge, own_words, stop_over_speech
from pfea_cli.messages import AudioChunk, Said, Transcript
from pfea_cli.speech import gate
from pfea_cli.speech.whisper import cut_repeats
from tests.unit.test_endpoint import noise, speechlike

RATE = 16000


def feed(ep: Endpointer, signal: np.ndarray, chunk: int = 512):
    utts, events = [], []
    for i in range(0, len(signal), chunk):
        for u in ep.feed(AudioChunk(signal[i : i + chunk], RATE, start_s=i / RATE)):
            utts.append(((i + chunk) / RATE, u))
        events += [((i + chunk) / RATE, e) for e in ep.take_events()]
    return utts, events


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(3)


def test_noise_at_the_threshold_does_not_restart_the_silence(rng) -> None:
    # calibrated on digital silence: the gate sits at the -50 dBFS floor; then background
    # frames at -49 dBFS come and go in the trailing silence
    quiet = np.zeros(RATE, np.float32)
    tail = np.concatenate([noise(0.032, -49, rng) if k % 4 == 0 else np.zeros(512, np.float32)
                           for k in range(100)])  # fmt: skip
    sig = np.concatenate([quiet, speechlike(1.2, -20, rng), tail])
    ((fired, utt),) = feed(Endpointer(AudioSettings(vad="none")), sig)[0]
    assert 2.0 <= fired - utt.end_s <= 2.05  # the paper's 2 s, to a frame


def test_a_vad_veto_keeps_loud_noise_from_starting_or_deafening(rng) -> None:
    fan = noise(30.0, -25, rng)
    talk = speechlike(1.5, -20, rng)
    sig = np.concatenate([noise(1.0, -60, rng), fan, talk, noise(3.0, -60, rng)])
    n_fan = RATE + len(fan)
    calls = {"i": 0}

    def prob(frame: np.ndarray) -> float:  # a VAD that knows the fan from the voice
        calls["i"] += len(frame)
        return 1.0 if n_fan <= calls["i"] <= n_fan + len(talk) else 0.0

    utts, _ = feed(Endpointer(AudioSettings(), prob), sig)
    assert len(utts) == 1  # the fan started nothing; the voice right after it was heard
    assert utts[0][1].start_s == pytest.approx(n_fan / RATE, abs=0.35)


def test_events_hand_the_final_audio_on_early_and_a_resumption_makes_them_stale(rng) -> None:
    s = AudioSettings(vad="none")
    sig = np.concatenate([noise(1.0, -60, rng), speechlike(0.6, -20, rng), noise(0.8, -60, rng),
                          speechlike(1.0, -20, rng), noise(3.0, -60, rng)])  # fmt: skip
    utts, events = feed(Endpointer(s), sig)
    assert [e.kind for _, e in events] == ["start", "stop-check", "speculate", "speculate"]
    ((fired, final),) = utts
    spec = events[-1][1]
    assert key_of(spec.utterance) == key_of(final)
    assert np.array_equal(spec.utterance.samples, final.samples)
    assert fired - events[-1][0] == pytest.approx(s.silence_end_s - s.speculate_after_s, abs=0.04)
    assert events[1][1].segment < spec.segment  # the first guess is for a stale segment


class Script:
    name = "script"

    def __init__(self, texts: dict[int, str]) -> None:
        self.texts = texts
        self.calls = 0

    def __call__(self, utt) -> Transcript:
        self.calls += 1
        text = self.texts.get(len(utt.samples), "put the apple on the plate")
        return Transcript(text, "script", "en", avg_logprob=-0.2, no_speech_prob=0.01)


def test_hearing_ahead_guesses_once_and_stops_early(rng) -> None:
    s = AudioSettings(vad="none")
    sig = np.concatenate([noise(1.0, -60, rng), speechlike(0.5, -20, rng), noise(3.0, -60, rng),
                          speechlike(1.5, -20, rng), noise(3.0, -60, rng)])  # fmt: skip
    ep = Endpointer(s)
    utts, events = feed(ep, sig)
    stop_check = events[1][1].utterance
    script = Script({len(stop_check.samples): "Stop!"})
    stopped: list[str] = []
    prepared: list[str] = []
    h = Hearing(script, lambda t: gate.judge(t, AsrSettings()), lambda t: "stop" in t.lower(),
                stopped.append, prepare=lambda t: prepared.append(t) or t)  # fmt: skip
    for _, ev in events:
        h.on_event(ev)
    first = h.take(utts[0][1], timeout_s=5.0)
    assert first is not None and first.stopped and stopped == ["Stop!"]
    second = h.take(utts[1][1], timeout_s=5.0)
    assert second is not None and second.transcript.text == "put the apple on the plate"
    assert second.prepared == "put the apple on the plate" == prepared[0]
    calls = script.calls
    assert h.take(utts[1][1], timeout_s=0.1) is None  # taken once
    assert script.calls == calls
    h.close()


def test_own_words_are_taken_out_but_an_answer_is_kept() -> None:
    said = ["Done: the apple is on the plate; the banana stays where it is."]
    assert own_words("Done, the apple is on the plate. Stop!", said) == "Stop!"
    assert own_words("Done, yeah.", said, strict=True) == "yeah."
    assert own_words("the white one", ["Which plate: the red plate or the white plate?"],
                     min_run=3) == "the white one"  # fmt: skip


def test_acknowledgement_and_replies_say_less() -> None:
    assert acknowledge("put the apple on the plate", ["Put the apple on the plate."]) == (
        "Putting the apple on the plate."
    )
    assert acknowledge("Could you put every piece of fruit on the plate?", ["a", "b"]) == (
        "Putting every piece of fruit on the plate."
    )
    said: list[str] = []
    r = Replies(said.append, verbose=False)
    r.begin("Putting the apple on the plate.")
    r.report(
        Said("Plan: 1) Put the apple on the plate.", "plan", ack="Putting the apple on the plate.")
    )
    r.report(Said("Step 1 of 1: Placed the apple on the plate.", "step"))
    r.report(Said("Done: the apple is on the plate.", "done"))
    assert said == ["Putting the apple on the plate.", "Done: the apple is on the plate."]


def test_garbled_transcripts_are_asked_back() -> None:
    s = AsrSettings()
    heard = Transcript("Pudiple on a plate.", "x", "en", avg_logprob=-0.83, no_speech_prob=0.01)
    assert gate.judge(heard, s).action == gate.CONFIRM  # sure, but not a command
    fine = dataclasses.replace(heard, text="Put the apple on the plate.")
    assert gate.judge(fine, s).action == gate.ACT
    assert gate.judge(dataclasses.replace(heard, text="Stop!"), s).action == gate.ACT


def test_whisper_loops_are_cut_at_the_repeat() -> None:
    assert cut_repeats("Put the lemon in the box. Put the lemon in the box. Put the") == (
        "Put the lemon in the box."
    )
    text = "Put the apple on the plate and put the pear in the bowl"
    assert cut_repeats(text) == text


@pytest.mark.filterwarnings("ignore::pytest.PytestUnhandledThreadExceptionWarning")
def test_speech_queue_threads_that_die_are_restarted() -> None:
    from pfea_cli.speech.tts import SpeechQueue

    class Quiet:
        name = "quiet"

        def synthesize(self, text: str) -> AudioChunk:
            return AudioChunk(np.zeros(160, np.float32), RATE)

    class Sink:
        def play(self, audio) -> None:
            if played.is_set():
                raise SystemExit  # what no `except Exception` catches: the thread dies
            played.set()

        def interrupt(self) -> None: ...

        def close(self) -> None: ...

    played = threading.Event()
    q = SpeechQueue(Quiet(), Sink())
    q.say("one")
    assert played.wait(2.0)
    q.say("two")
    q._threads[1].join(2.0)
    assert q.revive() and q.restarts == 1
    played.clear()
    q.say("three")
    assert played.wait(2.0)
    q.close(1.0)


def test_a_stop_among_the_echos_leftovers_is_heard_unless_pfea_said_one() -> None:
    stops = ("stop", "halt", "freeze")
    plan = ["Plan: 1) Put the apple on the plate. 2) Put the banana on the plate."]
    # what Whisper made of 'Stop!' over pfea's voice, once pfea's own words are out
    assert stop_over_speech(own_words("Playing stop.", plan, strict=True), plan, stops)
    assert stop_over_speech(own_words("Plan, stop it, you have", plan, strict=True), plan, stops)
    # pfea said 'step' (or 'stop') itself: its own echo may be what was heard
    said = ["Step 1 of 3: Placed the apple on the plate."]
    assert not stop_over_speech("playing stop", said, stops)
    assert not stop_over_speech("say stop at any time", ["Say stop at any time."], stops)
    # a long leftover is somebody talking, not a barge-in 'stop'
    assert not stop_over_speech("stop putting the pear on the cup now please", plan, stops)
    assert not stop_over_speech("put the banana away", plan, stops)
