"""Hearing ahead of the endpoint: the work of a turn done while the user is still quiet.

The paper's trigger waits 2 s of silence before an utterance ends. That wait is spent here, on
one background thread, driven by the endpointer's events:

    start        speech began: take the camera frame now (the scene vocabulary biases the ASR,
                 and the same look serves the command: perception once per command)
    stop-check   a short burst has been quiet for a moment: recognise it; 'stop' acts at once
    spot         pfea is talking (barge-in): the last second or so, recognised for 'stop' with
                 pfea's own words taken out, whether or not the echo canceller isolated it
    speculate    quiet for `speculate_after_s`: recognise, judge, plan the command and
                 synthesise the first reply, so all is ready when the endpoint fires

If speech resumes, the endpointer starts a new segment and the guess for the old one is never
used. A guess is matched to the final utterance by its bounds (start_s, end_s): equal bounds mean
the same audio.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from pfea_cli.audio.endpoint import Event
from pfea_cli.messages import Transcript, Utterance
from pfea_cli.speech import gate

log = logging.getLogger(__name__)

LOOK_WAIT_S = 2.0
"""How long recognition waits for the camera frame taken at speech start (its vocabulary)."""


@dataclass
class Guess:
    """What was made of an utterance before its endpoint."""

    key: tuple[float, float]
    kind: str
    done: threading.Event = field(default_factory=threading.Event)
    transcript: Transcript | None = None
    verdict: gate.Judgement | None = None
    prepared: Any = None
    """The handler's plan made ahead (agent.loop.Prepared), when it has one."""
    stopped: bool = False
    """It was 'stop', and the arm has been stopped already."""
    error: str = ""


def key_of(utt: Utterance) -> tuple[float, float]:
    return (round(utt.start_s, 4), round(utt.end_s, 4))


class Hearing:
    def __init__(
        self,
        transcribe: Callable[[Utterance], Transcript],
        judge: Callable[[Transcript], gate.Judgement],
        is_stop: Callable[[str], bool],
        on_stop: Callable[[str], None],
        look: Callable[[], None] | None = None,
        prepare: Callable[[str], Any] | None = None,
        ready: Callable[[], bool] = lambda: True,
    ) -> None:
        """`transcribe(utt)` and `judge(t)` as for a final utterance; `on_stop(text)` halts;
        `look()` takes the camera frame; `prepare(text)` plans ahead and synthesises the first
        reply (returns what the handler takes back); `ready()`: the agent is free to plan now."""
        self._transcribe = transcribe
        self._judge = judge
        self._is_stop = is_stop
        self._on_stop = on_stop
        self._look = look
        self._prepare = prepare
        self._ready = ready
        self._jobs: queue.Queue[tuple[Event, Guess | None] | None] = queue.Queue()
        self._lock = threading.Lock()
        self._guesses: dict[tuple[tuple[float, float], str], Guess] = {}
        self._segment = 0
        self._looked = threading.Event()
        self._spotting = threading.Event()
        self._thread = threading.Thread(target=self._run, name="pfea-hearing", daemon=True)
        self._thread.start()

    @property
    def alive(self) -> bool:
        return self._thread.is_alive()

    def on_event(self, ev: Event) -> None:
        """From the audio thread: queue the work an endpointer event calls for."""
        if ev.kind == "spot":  # listening for 'stop' while pfea talks: one at a time
            if self._spotting.is_set():
                return
            self._spotting.set()
            self._jobs.put((ev, None))
            return
        with self._lock:
            self._segment = max(self._segment, ev.segment)
            guess = None
            if ev.utterance is not None:
                guess = Guess(key_of(ev.utterance), ev.kind)
                self._guesses[(guess.key, ev.kind)] = guess
                # keep the last few: the final utterance takes its own, the rest are stale
                for old in list(self._guesses)[:-6]:
                    del self._guesses[old]
        if ev.kind == "start":
            self._looked.clear()
        self._jobs.put((ev, guess))

    def take(self, utt: Utterance, timeout_s: float) -> Guess | None:
        """The finished guess for this final utterance (waiting for it), or None."""
        with self._lock:
            spec = self._guesses.pop((key_of(utt), "speculate"), None)
            check = self._guesses.pop((key_of(utt), "stop-check"), None)
        if check is not None and check.done.wait(timeout_s) and check.stopped:
            return check
        if spec is None or not spec.done.wait(timeout_s):
            return None
        return spec if spec.transcript is not None else None

    def close(self) -> None:
        self._jobs.put(None)
        self._thread.join(timeout=5.0)

    def _run(self) -> None:
        while (job := self._jobs.get()) is not None:
            ev, guess = job
            try:
                if ev.kind == "start":
                    self._take_look()
                elif ev.kind == "spot":
                    self._spot(ev)
                elif guess is not None:
                    self._guess(ev, guess)
            except Exception as exc:  # a failed guess only means the endpoint does the work
                log.debug("guess failed", exc_info=True)
                if guess is not None:
                    guess.error = str(exc)
            finally:
                if guess is not None:
                    guess.done.set()

    def _spot(self, ev: Event) -> None:
        try:
            if ev.utterance is not None:
                t = self._transcribe(ev.utterance)
                if self._is_stop(t.text):
                    log.info("stop heard while pfea spoke: %r", t.text)
                    self._on_stop(t.text)
        finally:
            self._spotting.clear()

    def _take_look(self) -> None:
        t0 = time.perf_counter()
        try:
            if self._look is not None and self._ready():
                self._look()
        finally:
            self._looked.set()
            log.debug("looked in %.2f s", time.perf_counter() - t0)

    def _guess(self, ev: Event, guess: Guess) -> None:
        with self._lock:  # speech went on since: the guess is wasted work (a stop never is)
            stale = ev.segment < self._segment and ev.kind == "speculate"
        if stale or ev.utterance is None:
            return
        self._looked.wait(LOOK_WAIT_S)
        t0 = time.perf_counter()
        t = self._transcribe(ev.utterance)
        log.debug("%s: heard %r in %.2f s", ev.kind, t.text, time.perf_counter() - t0)
        guess.transcript = t
        guess.verdict = self._judge(t)
        if guess.verdict.action == gate.DROP:
            return
        if self._is_stop(t.text):
            if ev.kind == "stop-check":
                log.info("stop heard before the endpoint: %r", t.text)
                guess.stopped = True
                self._on_stop(t.text)
            return
        if ev.kind == "speculate" and guess.verdict.action == gate.ACT and self._prepare:
            if self._ready():
                t0 = time.perf_counter()
                guess.prepared = self._prepare(t.text)
                log.debug("prepared %r in %.2f s", t.text, time.perf_counter() - t0)
