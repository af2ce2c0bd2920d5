"""One turn of the daemon: an utterance heard -> its transcript (or the one heard ahead) ->
the gate -> pfea's own voice taken out -> a command, a stop or an answer."""

from __future__ import annotations

import contextlib
import logging
import threading
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from pfea_cli.audio.capture import AudioError
from pfea_cli.audio.echo import open_canceller
from pfea_cli.audio.endpoint import Event, level_dbfs
from pfea_cli.daemon.hearing import Guess
from pfea_cli.language.dialog import (
    FILLER,
    FIXED_PHRASES,
    NO,
    YES,
    own_words,
    stop_over_speech,
    words,
)
from pfea_cli.messages import AudioChunk, Transcript, Utterance
from pfea_cli.speech import gate

if TYPE_CHECKING:
    from pfea_cli.daemon.loop import Daemon

log = logging.getLogger(__name__)

MAX_RESTARTS = 3
"""A speech thread that dies is started again this many times; then the daemon ends, loudly."""


def warm_up(d: Daemon) -> None:
    """Say the fixed phrases once into the cache and run the ASR once, so the first command
    pays for no first call."""
    t0 = time.perf_counter()
    for phrase in FIXED_PHRASES:
        d.speech.prepare(phrase)

    quiet = np.zeros(d.cfg.audio.rate // 2, np.float32)
    d._transcribe(Utterance(quiet, d.cfg.audio.rate, 0.0, 0.5))
    open_output(d)
    log.info("warmed up in %.2f s", time.perf_counter() - t0)


def open_output(d: Daemon) -> None:
    """With echo cancellation, open the output stream at start: its clock settles over its
    first seconds (PortAudio's first callbacks fill the device queue at once), and opened at
    the first sentence the canceller's reference was out of time just when pfea first spoke."""
    warm = getattr(d.sink, "warm", None)
    if d.echo is not None and callable(warm):
        with contextlib.suppress(AudioError):  # no speaker yet: the first sentence says so
            warm()


def hear(d: Daemon, utt: Utterance, fired_at: float | None = None) -> None:
    """One endpointed utterance: transcribe it (or take what was heard ahead) and act."""
    fired = time.monotonic()
    after_end = (fired_at - utt.end_s) if fired_at is not None else 0.0
    if d.has_hints and (d.sequential or not d.hearing.alive):
        d._look()  # replay: one look per utterance, on this thread
    d._thinking = True
    d._publish()
    t0 = time.perf_counter()
    guess = None if d.sequential else d.hearing.take(utt, timeout_s=10.0)
    try:
        if guess is not None and guess.stopped:
            return  # 'stop', acted on before the endpoint
        t = guess.transcript if guess is not None and guess.transcript else None
        t = t or d._transcribe(utt)
    except Exception as exc:
        d._error(f"I could not transcribe that: {exc}")
        return
    finally:
        d._thinking = False
    took = time.perf_counter() - t0
    log.info("heard %.2f s in %.2f s: %r", utt.seconds, took, t.text)
    with d._lock:
        d.status.utterances += 1
        d.status.latency_s["transcribe"] = round(t.compute_s, 3)
        d.status.latency_s["endpoint_to_transcript"] = round(took, 3)
    _act_on(d, t, utt, guess, (fired, after_end))


def _act_on(d: Daemon, t: Transcript, utt: Utterance, guess: Guess | None, clock: tuple) -> None:
    d.record.transcripts.append(t)
    verdict = gate.judge(t, d.cfg.asr)
    d.record.judgements.append(verdict)
    d._note(heard=t.text)
    line = f"heard {t.text!r} ({verdict.action}{': ' + verdict.reason if verdict.reason else ''})"
    text = not_my_voice(d, t.text, utt, *clock)
    if verdict.action == gate.DROP or not text:
        why = verdict.reason if verdict.action == gate.DROP else "pfea's own voice"
        log.info("ignored (%s): %r", why, t.text)
        d.on_utterance(f"{line} | ignored: {why}")
        return
    if not d._busy.locked():
        d._reply_clock = (clock[0], clock[1], line)
    # An answer is taken as heard: asking back the answer to a question helps nobody.
    unsure = verdict.action == gate.CONFIRM and not d.dialog.waiting
    if unsure:
        log.info("asking back (%s): %r", verdict.reason, t.text)
    prepared = guess.prepared if guess is not None and text == t.text else None
    if d.speech.speaking and not d._is_stop(text) and not d.dialog.waiting:
        # other speech waits its turn: it runs once pfea has finished the sentence
        def later() -> None:
            d.speech.wait(d.cfg.tts.timeout_s)
            d.submit(text, origin="voice", confirm=unsure, prepared=prepared)

        threading.Thread(target=later, name="pfea-waiting", daemon=True).start()
    else:
        d.submit(text, origin="voice", confirm=unsure, prepared=prepared)
    if d.sequential:
        d._wait_turn(timeout_s=600.0)


def not_my_voice(d: Daemon, text: str, utt: Utterance, fired: float, after_end: float) -> str:
    """`text` less what pfea itself said while it was heard; '' when it was only pfea's
    voice, or only filler heard over it. `fired`: time.monotonic() of the endpoint, which came
    `after_end` seconds of stream after the utterance's end."""
    if not d.cfg.audio.barge_in or d.sequential:
        return text
    end = fired - after_end
    start = end - (utt.end_s - utt.start_s)
    said = d.speech.played_between(start - d.cfg.audio.echo_tail_s, end)
    if not said:
        return text
    # an answer may repeat the question's words ('the white one'): only longer runs are echo
    answering = d.dialog.waiting
    rest = own_words(text, said, min_run=3 if answering else 2, strict=not answering)
    if rest != text:
        log.info("heard over pfea's voice: %r -> %r", text, rest)
    if not answering and not d._is_stop(rest):
        # heard over pfea's voice and not 'stop': what is left may be its voice misheard (an
        # echo the canceller left), so it is no command; the user says it again in the quiet
        return ""
    meaningful = set(words(rest)) - FILLER - (set() if answering else YES | NO)
    return rest if meaningful or d._is_stop(rest) else ""


class StopFlag:
    """Set by every stop (with when), cleared when a command is accepted."""

    def __init__(self) -> None:
        self._event = threading.Event()
        self.at = 0.0

    def set(self) -> None:
        self.at = time.monotonic()
        self._event.set()

    def clear(self) -> None:
        self._event.clear()

    def is_set(self) -> bool:
        return self._event.is_set()


STARTING_S = 1.0
"""A stop this soon after the handler started may have come before it cleared its own stop
flag (the agent's run() does that first): it is applied again at the handler's first line."""


def _stop_kept(d: Daemon) -> Callable[[str], None]:
    """The handler's report, which also re-applies a stop that arrived while the handler was
    starting: the first thing it says is its plan, before any motion. A later stop reached
    the handler itself and is not sent twice."""
    first, started = [True], time.monotonic()

    def report(line: str) -> None:
        if first[0]:
            first[0] = False
            flag = d.stop_requested
            if flag.is_set() and flag.at <= started + STARTING_S:
                d.handler.stop()
        d.report(line)

    return report


def run_command(d: Daemon, text: str, confirm: bool = False, prepared: Any = None) -> None:
    t0 = time.perf_counter()
    try:
        first = getattr(prepared, "first_reply", "")
        steps = getattr(getattr(prepared, "plan", None), "steps", ())
        d.replies.begin(first if steps and not confirm else "")
        d._publish(force=True)
        if confirm:
            confirmed = d.dialog.confirm(text)
            if confirmed is None:
                d.report("Cancelled; nothing moved.")
                d.record.results.append(False)
                return
            if confirmed != text:
                log.info("corrected command: %s", confirmed)
                with d._lock:
                    d.status.command = confirmed
                prepared = None
            text = confirmed
        kw: dict[str, Any] = {"ask": d.ask} if d._takes_ask else {}
        if d._takes_prepared and prepared is not None:
            kw["prepared"] = prepared
        # an agent says when it starts acting (its plan); any other handler acts from the start
        d._acting = not d._takes_prepared
        d._publish(force=True)
        if d.stop_requested.is_set():  # 'stop' came before the command began: it never does
            d.report("Stopped; nothing moved.")
            d.record.results.append(False)
            return
        ok = d.handler.handle(text, _stop_kept(d), **kw)
        d.record.results.append(bool(ok))
        d.replies.end()
        log.info(
            "command %s after %.2f s: %s",
            "succeeded" if ok else "failed",
            time.perf_counter() - t0,
            text,
        )
    except Exception as exc:  # the agent's failure is reported; the daemon goes on
        log.debug("handler raised", exc_info=True)
        d.record.results.append(False)
        d._error(f"That failed: {exc}")
    finally:
        with d._lock:
            d.status.latency_s["handle"] = round(time.perf_counter() - t0, 3)
        d._acting = False
        d._busy.release()
        d._publish(force=True)


def watchdog(d: Daemon) -> None:
    """Threads that died are started again, a few times; then the daemon ends, loudly.
    Never a daemon that accepts commands it will not run."""
    if d.speech.revive():
        d._error_quiet("the speech thread died and was restarted")
    worker = d._worker
    if worker is not None and not worker.is_alive() and d._busy.locked():
        d._busy.release()  # the command thread died holding the lock
        d._error_quiet("the command thread died; ready for the next command")
    if d.speech.restarts > MAX_RESTARTS and not d.failure:
        d.failure = f"the speech thread died {d.speech.restarts} times"
        log.critical("%s; shutting down", d.failure)
        d.shutdown()


def audio_state(d: Daemon, state: str, detail: str) -> None:
    """The microphone or speaker was lost ('lost') or came back ('back')."""
    if state == "lost":
        d._error_quiet(detail)
        d._note(audio=detail)
        return
    log.warning("%s", detail)
    was = d.status.audio
    d._note(audio="ok")
    if was != "ok":
        d.speech.say("Sorry, I lost the sound device for a moment. I'm listening again.")


def wait_turn(d: Daemon, timeout_s: float) -> None:
    """Replay: let the command and its replies finish before reading on, or, when it asks a
    question, until the question has been said (the next utterance is the answer)."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if d.dialog.waiting and d.speech.wait(0.05):
            return
        if d.wait_idle(timeout_s=0.05):
            return


def prepare(d: Daemon, text: str) -> Any:
    """Plan `text` ahead and synthesise its first reply (the hearing thread, before the end)."""
    prepared = d.handler.prepare(text)  # type: ignore[attr-defined]
    first = getattr(prepared, "first_reply", "")
    if first:
        d.speech.prepare(first)
    return prepared


def on_speaking(d: Daemon, speaking: bool) -> None:
    """The speech thread starts or stops playing: the first reply after an endpoint closes
    its latency clock and its utterance's log line."""
    clock = d._reply_clock if speaking else None
    if clock is not None:
        d._reply_clock = None
        fired, after_end, line = clock
        waited = time.monotonic() - fired
        with d._lock:
            d.status.latency_s["endpoint_to_reply"] = round(waited, 3)
            d.status.latency_s["speech_end_to_reply"] = round(waited + after_end, 3)
        reply = d.speech.played[-1].text if d.speech.played else ""
        d.on_utterance(
            f"{line} | said {reply!r} {waited + after_end:.2f} s after the end of speech "
            f"({waited:.2f} s after the endpoint)"
        )
    d._publish()


def echo_canceller(d: Daemon) -> Any:
    """Barge-in over a speaker that reports what it plays and a microphone that knows when it
    heard: cancel the echo (else pfea's own words are still taken out by their text)."""
    reference = getattr(d.sink, "reference", None)
    if not d.cfg.audio.barge_in or not callable(getattr(d.source, "captured_at", None)):
        return None
    return open_canceller(d.cfg.audio.echo_cancel, reference)


def watch_devices(d: Daemon) -> None:
    """A microphone or speaker that can go away and come back tells the daemon."""
    for end in (d.source, d.sink):
        if hasattr(end, "on_state"):
            end.on_state = d.audio_state


def stop_heard(d: Daemon, text: str) -> bool:
    """'stop' in what was heard, once pfea's own words of the last seconds are taken out."""
    if d._is_stop(text):
        return True
    now = time.monotonic()
    said = d.speech.played_between(now - 4.0, now)
    if not said:
        return False
    left = own_words(text, said, strict=True)
    return d._is_stop(left) or stop_over_speech(left, said, d.cfg.daemon.stop_words)


SPOT_WINDOW_S = 1.5
"""While pfea talks, this much of the latest audio is recognised for 'stop' ..."""
SPOT_EVERY_S = 0.2
"""... this often (one recognition at a time)."""
SPOT_LEAD_S = 0.5
"""... and from at most this long before it began to speak."""


def spot_stop(d: Daemon, chunk: AudioChunk) -> None:
    """Barge-in: while pfea speaks, listen for 'stop' in the latest audio every few tenths of
    a second, not only when an utterance ends (pfea's voice may hide the pause after it)."""
    if d.echo is None:  # no speaker that reports what it plays: nothing to talk over
        return
    recent = d.recent_audio
    recent.append((chunk, above_echo(d, chunk)))
    # while pfea is quiet only the last moment is kept: the window of its first spot holds no
    # sound from long before it spoke (a reopened PulseAudio monitor hands on its buffer)
    keep = SPOT_WINDOW_S if d.speech.speaking else SPOT_LEAD_S
    while sum(len(c.samples) for c, _ in recent) > keep * chunk.rate:
        recent.popleft()
    if not d.speech.speaking or chunk.start_s - d.spotted_at < SPOT_EVERY_S:
        return
    # only pfea's own residual echo in the window: a recogniser makes words of that distorted
    # voice ('stop' among them), so there is nothing to recognise until someone is louder
    if sum(loud for _, loud in recent) < SPOT_LOUD_CHUNKS:
        return
    d.spotted_at = chunk.start_s
    # and only what is louder than it is recognised: pfea's own words left in the window
    # ('step three') would be read with the user's 'stop' and hide it
    samples = np.concatenate([c.samples if loud else 0.0 * c.samples for c, loud in recent])
    utt = Utterance(samples, chunk.rate, recent[0][0].start_s, chunk.start_s + chunk.seconds)
    d.hearing.on_event(Event("spot", utt, d.endpointer.segment))


SPOT_LOUD_CHUNKS = 3
"""Chunks (32 ms each) above pfea's residual echo that a window needs to be recognised."""


def above_echo(d: Daemon, chunk: AudioChunk) -> bool:
    """Is `chunk` louder than what the canceller leaves of pfea's voice (by the endpointer's
    echo margin)? While the canceller is still learning the echo path (pfea's first words
    after it starts), none is: two of ten probe runs heard 'stop' in pfea's own first words.
    With nothing played every chunk counts."""
    echo = d.echo
    if echo is None or echo.residual_dbfs is None:
        return echo is None or not echo.learning
    return level_dbfs(chunk.samples) > echo.residual_dbfs + d.cfg.audio.echo_margin_db


def snapshot(d: Daemon, path: Any) -> dict[str, Any]:
    """`pfea status --snapshot FILE`: what the rig's camera and perception see now, drawn into
    FILE (between commands: the rig is the command thread's while one runs)."""
    if not isinstance(path, str) or not path.endswith(".png"):
        raise ValueError('snapshot needs {"path": "/absolute/file.png"}')
    take = getattr(d.handler, "snapshot", None)
    if take is None:
        raise ValueError("this daemon's handler has no camera to take a snapshot with")
    if not d._busy.acquire(blocking=False):
        raise ValueError("busy with a command; try again when it is done (or say stop)")
    try:
        return {"snapshot": path, "seen": take(path)}
    except Exception as exc:  # a failed picture is an answer, never the daemon's end
        raise ValueError(f"no snapshot: {exc}") from None
    finally:
        d._busy.release()
