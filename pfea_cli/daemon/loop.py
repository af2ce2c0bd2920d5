"""The long-running voice loop and the composition of its stages.

    source -> endpointer -> transcriber -> command handler (the agent) -> speech queue -> sink

The audio loop never waits for the arm: commands run on a worker thread, replies are spoken from
a queue, and the microphone keeps being read, so a spoken "stop" reaches `handler.stop()` while
the arm moves. Any single failure is spoken and logged, and the loop goes on listening.

The 2 s of silence that end an utterance are spent hearing ahead (daemon/hearing.py), and with
`[audio] barge_in` the microphone stays open while pfea speaks (daemon/turns.py: its own voice
is never a command, "stop" cuts it short, an answer to its question is kept).

Before a transcript becomes a command it passes the confidence gate (speech/gate.py): noise and
made-up text are dropped, an unsure transcript is asked back ("Did you mean: ...?"). Questions
(that one, and the agent's own "Which plate?") are spoken, and the next utterance is the answer;
no answer within `[daemon] ask_timeout_s` cancels, and nothing moves.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from pfea_cli.audio.capture import Source
from pfea_cli.audio.endpoint import Endpointer, State
from pfea_cli.audio.playback import Sink
from pfea_cli.audio.vad import open_vad
from pfea_cli.config import Config
from pfea_cli.daemon import turns
from pfea_cli.daemon.control import ControlServer
from pfea_cli.daemon.dialog import Dialog
from pfea_cli.daemon.handler import CommandHandler, takes_ask, takes_prepared
from pfea_cli.daemon.hearing import Hearing
from pfea_cli.daemon.record import LISTEN_KEEP, Record
from pfea_cli.daemon.replies import Replies
from pfea_cli.daemon.status import Status
from pfea_cli.language.bias import asr_hints
from pfea_cli.language.dialog import is_stop
from pfea_cli.messages import AudioChunk, Transcript, Utterance
from pfea_cli.speech import gate
from pfea_cli.speech.asr import Transcriber
from pfea_cli.speech.tts import Speaker, SpeechQueue

log = logging.getLogger(__name__)


class Daemon:
    """calibrate -> wait for speech -> transcribe -> handler -> speak -> listen, until shutdown."""

    def __init__(
        self,
        cfg: Config,
        source: Source,
        transcriber: Transcriber,
        speaker: Speaker,
        sink: Sink,
        handler: CommandHandler,
        socket_path: str | Path | None = None,
        on_status: Callable[[Status], None] | None = None,
        hints: Callable[[], Sequence[str]] | None = None,
        sequential: bool = False,
        on_utterance: Callable[[str], None] | None = None,
    ) -> None:
        self.cfg = cfg
        self.sequential = sequential
        """Finish each command and its replies before reading on (WAV replay)."""
        self.source = source
        self.transcriber = transcriber
        self.handler = handler
        self.sink = sink
        self.on_status = on_status or (lambda _s: None)
        self.on_utterance = on_utterance or (lambda line: log.info("%s", line))
        self.hints = hints or (lambda: ())
        self.has_hints = hints is not None
        self._labels: Sequence[str] = ()
        self.endpointer = Endpointer(cfg.audio, open_vad(cfg.audio))
        self.status = Status()
        self._lock = threading.Lock()
        self._shutdown = threading.Event()
        self._busy = threading.Lock()
        self.stop_requested = turns.StopFlag()  # set by stops, cleared on accept (turns.py)
        self._thinking = False
        self._acting = False
        self._worker: threading.Thread | None = None
        self._reply_clock: tuple[float, float, str] | None = None
        self._source_done = threading.Event()
        self._takes_ask = takes_ask(handler)
        self._takes_prepared = takes_prepared(handler)
        self.failure = ""
        """Why the daemon ended itself (a thread that kept dying); empty otherwise."""
        self.record = Record(keep=None if sequential else LISTEN_KEEP)
        self.speech = SpeechQueue(speaker, sink, self._on_speaking, self._on_speech_error)
        self.replies = Replies(self.speech.say, cfg.tts.speak_steps)
        self.hearing = self._hearing_ahead()
        self.dialog = self._dialog()
        turns.watch_devices(self)
        self.echo = turns.echo_canceller(self)
        self.recent_audio: deque[tuple[AudioChunk, bool]] = deque()
        self.spotted_at = -1e9
        self.control = ControlServer(socket_path, self.dispatch) if socket_path else None

    def _hearing_ahead(self) -> Hearing:
        return Hearing(
            self._transcribe,
            lambda t: gate.judge(t, self.cfg.asr),
            lambda text: turns.stop_heard(self, text),
            lambda text: self.stop_motion("voice"),
            look=self._look if self.has_hints else None,
            prepare=(lambda text: turns.prepare(self, text))
            if hasattr(self.handler, "prepare")
            else None,
            ready=lambda: not self._busy.locked() and not self.sequential,
        )

    def _dialog(self) -> Dialog:
        return Dialog(
            say=self.speech.say,
            wait_said=self.speech.wait,
            answer_timeout_s=self.cfg.daemon.ask_timeout_s,
            say_timeout_s=self.cfg.tts.timeout_s,
            hearing=self._hearing,
            ended=lambda: (
                self._shutdown.is_set() or (self._source_done.is_set() and not self._thinking)
            ),
            on_question=self._on_question,
        )

    def audio_state(self, state: str, detail: str) -> None:
        """The microphone or speaker was lost ('lost') or came back ('back')."""
        turns.audio_state(self, state, detail)

    def _wait_turn(self, timeout_s: float) -> None:
        turns.wait_turn(self, timeout_s)

    def _error_quiet(self, message: str) -> None:
        log.error("%s", message)
        with self._lock:
            self.status.errors += 1
            self.status.last_error = message

    # -- status ----------------------------------------------------------------------------------

    def _state(self) -> str:
        if self._shutdown.is_set():
            return "stopped"
        if self.dialog.waiting:
            return "asking"
        if self._acting:
            return "acting"
        if self.speech.speaking:
            return "speaking"
        if self._thinking or self._busy.locked():
            return "thinking"
        return {
            State.CALIBRATING: "calibrating",
            State.SPEAKING: "hearing",
            State.TRAILING: "hearing",
        }.get(self.endpointer.state, "listening")

    def _publish(self, force: bool = False) -> None:
        ep = self.endpointer
        with self._lock:
            state = self._state()
            changed = force or state != self.status.state
            self.status.state = state
            self.status.noise_dbfs = ep.noise_dbfs
            self.status.threshold_dbfs = ep.threshold_dbfs
            self.status.level_dbfs = ep.level
        if changed:
            try:
                self.on_status(self.status)
            except Exception:  # a display's error must never take a thread down
                log.exception("status display failed")

    def _note(self, **changes: Any) -> None:
        with self._lock:
            for k, v in changes.items():
                setattr(self.status, k, v)
        self._publish(force=True)

    def _error(self, message: str) -> None:
        log.error("%s", message)
        with self._lock:
            self.status.errors += 1
            self.status.last_error = message
        self.speech.say(message)
        self._publish(force=True)

    # -- speech callbacks (speech thread) ------------------------------------------------------

    def _on_speaking(self, speaking: bool) -> None:
        turns.on_speaking(self, speaking)

    def _on_speech_error(self, message: str) -> None:
        with self._lock:
            self.status.errors += 1
            self.status.last_error = message

    # -- commands --------------------------------------------------------------------------------
    def report(self, message: str) -> None:
        """Each step the handler reports: shown, recorded, spoken as replies.py says."""
        if getattr(message, "kind", "") in ("plan", "step"):
            self._acting = True
        self._note(last_reply=message)
        self.record.replies.append(message)
        if message.strip():
            self.replies.report(message)

    def submit(
        self, text: str, origin: str = "voice", confirm: bool = False, prepared: Any = None
    ) -> dict[str, Any]:
        """A command heard or typed (`pfea send`): stop words halt, an answer to a waiting
        question goes to it, else it runs on the worker (`confirm`: asked back first;
        `prepared`: the handler's plan made ahead for the same text)."""
        text = text.strip()
        if not text:
            return {"accepted": False, "reason": "empty command"}
        if is_stop(text, self.cfg.daemon.stop_words):
            self.stop_motion(origin)
            self.dialog.answer(None)
            return {"accepted": True, "stopped": True}
        if self.dialog.answer(text):
            return {"accepted": True, "answer": True}
        self._watchdog()
        if not self._busy.acquire(blocking=False):
            busy = self.status.command
            self.speech.say(f"I'm still busy with: {busy}. Say stop to halt.")
            return {"accepted": False, "reason": f"busy with {busy!r}; send stop first"}
        with self._lock:
            self.status.command = text
            self.status.commands += 1
        self.stop_requested.clear()
        log.info("command (%s): %s", origin, text)
        self._worker = threading.Thread(
            target=self._run_command,
            args=(text, confirm, prepared),
            name="pfea-command",
            daemon=True,
        )
        self._worker.start()
        return {"accepted": True}

    # -- questions -------------------------------------------------------------------------------

    def _hearing(self) -> bool:
        return self._thinking or self.endpointer.state in (State.SPEAKING, State.TRAILING)

    def _on_question(self, question: str) -> None:
        if question:
            self.record.questions.append(question)
            self._note(question=question, last_reply=question)
        else:
            self._note(question="")

    def ask(self, question: str) -> str | None:
        """Speak `question`; the next utterance's transcript, or None (no answer: cancel)."""
        return self.dialog.ask(question)

    def _run_command(self, text: str, confirm: bool = False, prepared: Any = None) -> None:
        turns.run_command(self, text, confirm, prepared)

    def _watchdog(self) -> None:
        turns.watchdog(self)

    def stop_motion(self, origin: str = "voice") -> None:
        log.warning("stop requested (%s)", origin)
        self.stop_requested.set()
        try:
            self.handler.stop()
        except Exception as exc:
            self._error(f"Stopping failed: {exc}")
        self.speech.interrupt()
        self.speech.say("Stopping.")

    def dispatch(self, msg: dict[str, Any]) -> dict[str, Any]:
        """Control-socket requests (from the control thread)."""
        cmd = msg["cmd"]
        if cmd == "status":
            self._publish()
            with self._lock:
                return {"status": self.status.to_dict()}
        if cmd == "send":  # a typed command, or the answer to a waiting question
            text = msg.get("text")
            if not isinstance(text, str) or not text.strip():
                raise ValueError('send needs {"text": "..."}')
            if self.failure:
                raise ValueError(f"the daemon is ending: {self.failure}")
            return self.submit(text, origin="socket")
        if cmd == "stop":
            self.stop_motion("socket")
            return {"stopped": True}
        if cmd == "snapshot":  # daemon/turns.py
            return turns.snapshot(self, msg.get("path"))
        self.shutdown()
        return {"shutting_down": True}

    # -- hearing ---------------------------------------------------------------------------------

    def _is_stop(self, text: str) -> bool:
        return is_stop(text, self.cfg.daemon.stop_words)

    def _transcribe(self, utt: Utterance) -> Transcript:
        hints = asr_hints(self._labels) if self.cfg.asr.bias_with_scene else None
        return self.transcriber.transcribe(utt, hints)

    def _look(self) -> None:
        """The camera frame for the utterance being spoken (its labels bias the ASR)."""
        self._labels = list(self.hints())

    def hear(self, utt: Utterance, fired_at: float | None = None) -> None:
        """One endpointed utterance (`fired_at`: the stream time the endpoint fired)."""
        turns.hear(self, utt, fired_at)

    def run(self, exit_at_end: bool = True) -> Status:
        """Listen until shutdown() (or, exit_at_end, until the source and every reply end)."""
        self._publish(force=True)
        turns.open_output(self)
        hold = not self.cfg.audio.barge_in or self.sequential
        checked = time.monotonic()
        try:
            for chunk in self.source.chunks():
                if self._shutdown.is_set():
                    break
                if hold:
                    self.endpointer.hold(self.speech.speaking)
                elif self.echo is not None:
                    chunk = self.echo.cancel(chunk, self.source.captured_at(chunk.start_s))  # type: ignore[attr-defined]
                turns.spot_stop(self, chunk)
                echo = self.echo.residual_dbfs if self.echo is not None else None
                for utt in self.endpointer.feed(chunk, echo):
                    self.hear(utt, fired_at=chunk.start_s + chunk.seconds)
                for ev in self.endpointer.take_events():
                    if not self.sequential:
                        self.hearing.on_event(ev)
                if time.monotonic() - checked > 1.0:
                    checked = time.monotonic()
                    self._watchdog()
                self._publish()
            else:
                tail = self.endpointer.flush()
                if tail is not None:
                    self.hear(tail)
                self._source_done.set()  # nothing more will be heard: questions get no answer
                if not exit_at_end:
                    self._shutdown.wait()
        finally:
            self._source_done.set()
            self._finish()
        return self.status

    @property
    def idle(self) -> bool:
        """No command runs, nothing is being said or waits to be, no utterance under way."""
        return (
            not self._busy.locked()
            and self.speech.wait(0)
            and not self._thinking
            and self.endpointer.state in (State.QUIET, State.CALIBRATING)
        )

    def wait_idle(self, timeout_s: float = 60.0) -> bool:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if (worker := self._worker) is not None:
                worker.join(max(0.0, end - time.monotonic()))
            if self.speech.wait(max(0.0, end - time.monotonic())) and not self._busy.locked():
                return True
        return False

    def shutdown(self) -> None:
        """Thread-safe; also what SIGINT/SIGTERM call."""
        if not self._shutdown.is_set():
            log.info("shutting down")
            self._shutdown.set()
            self.speech.interrupt()  # replies still queued are not worth waiting for
            self.source.close()

    def _finish(self) -> None:
        if self._shutdown.is_set() and self._busy.locked():
            self.stop_motion("shutdown")
        self.wait_idle(timeout_s=30.0)
        self._shutdown.set()
        closer = getattr(self.handler, "close", None)
        if callable(closer):
            try:
                closer()  # the agent homes / stops its arm
            except Exception as exc:
                log.error("closing the handler: %s", exc)
        self.hearing.close()
        self.speech.close()
        self.sink.close()
        self.source.close()
        if self.control is not None:
            self.control.close()
        self._publish(force=True)
