"""pfea as a Wyoming intent handler (a `handle` program), for Home Assistant.

Home Assistant's Wyoming integration sends each sentence a satellite heard as a `transcript`
event and reads back `handled` (the text to speak) or `not-handled` (why not). Each transcript
becomes one run of the agent session, one command at a time:

- a transcript made of stop words ("stop", "halt the arm") halts the arm at once, even while a
  command runs; the command's own connection still gets its outcome;
- another command while one runs is not handled ("I'm still busy with: ...");
- a question the agent asks ("Which plate: the red plate or the white plate?") is the reply, with
  `continue_conversation`, and the next transcript is its answer (the daemon's question turn,
  daemon/dialog.py). As in the daemon, saying the question may take up to `[tts] timeout_s`
  (here Home Assistant says it) and the answer must come `[daemon] ask_timeout_s` after that;
  no answer cancels and nothing moves;
- `describe` is answered at once whatever runs (Home Assistant waits a second for it).
"""

from __future__ import annotations

import asyncio
import logging
import threading
from collections.abc import Callable
from concurrent.futures import Future, InvalidStateError
from dataclasses import dataclass
from functools import partial
from typing import Any

from pfea_cli.config import Config
from pfea_cli.daemon.dialog import Dialog
from pfea_cli.daemon.handler import CommandHandler, takes_ask
from pfea_cli.language.dialog import is_stop
from pfea_cli.speech.wyoming import check_uri

log = logging.getLogger(__name__)

PROGRAM = "pfea"
"""The handle program's name: what Home Assistant calls the conversation agent."""


class ServeError(RuntimeError):
    """The service cannot listen; the message says how to fix it."""


@dataclass(frozen=True)
class Reply:
    """The answer to one transcript."""

    handled: bool
    text: str
    """What pfea would have said: the step reports and summary, the question, or why not."""
    asks: bool = False
    """`text` is a question; the next transcript is its answer."""

    def event(self, context: dict[str, Any] | None = None) -> Any:
        from wyoming.handle import Handled, NotHandled

        if self.handled:
            keep = True if self.asks else None
            return Handled(text=self.text, context=context, continue_conversation=keep).event()
        return NotHandled(text=self.text, context=context).event()


class Commands:
    """The agent session behind the handle program: one command at a time, stop words, and the
    question turn. `submit()` is called from the event loop and never blocks; the command runs on
    a worker thread and its reply arrives on the returned future."""

    def __init__(
        self,
        handler: CommandHandler,
        cfg: Config,
        on_reply: Callable[[str, Reply], None] | None = None,
    ) -> None:
        self.handler = handler
        self.stop_words = cfg.daemon.stop_words
        self.speak_steps = cfg.tts.speak_steps
        self.on_reply = on_reply or (lambda _text, _reply: None)
        self._takes_ask = takes_ask(handler)
        self._lock = threading.Lock()
        self._waiter: tuple[Future[Reply], str] | None = None
        """The reply the next outcome goes to, and the transcript it answers."""
        self._busy = ""
        self._worker: threading.Thread | None = None
        self._closed = threading.Event()
        self._reports: list[str] = []
        self._sent = 0
        self._stopping = False
        self._answered = threading.Event()
        self.results: list[tuple[str, bool]] = []
        """(command, succeeded) for each command carried out, in order."""
        self.dialog = Dialog(
            say=lambda _question: None,  # the question is the reply (see _on_question)
            wait_said=self._answered.wait,  # Home Assistant says it: up to say_timeout_s
            answer_timeout_s=cfg.daemon.ask_timeout_s,
            say_timeout_s=cfg.tts.timeout_s,
            hearing=lambda: False,
            ended=self._closed.is_set,
            on_question=self._on_question,
        )

    @property
    def busy(self) -> str:
        """The command running now ('' when idle)."""
        with self._lock:
            return self._busy

    def submit(self, text: str) -> Future[Reply]:
        """A transcript: stop words halt, an answer goes to the waiting question, else it runs."""
        text = text.strip()
        reply: Future[Reply] = Future()
        if not text:
            return self._now(reply, text, Reply(False, "I heard nothing."))
        if is_stop(text, self.stop_words):
            self.stop()
            return self._now(reply, text, Reply(True, "Stopping."))
        with self._lock:
            answering = self.dialog.waiting
            if not answering and self._busy:
                busy = self._busy
            else:
                busy = ""
                self._waiter = (reply, text)
                if not answering:
                    self._busy, self._reports, self._sent = text, [], 0
                    self._stopping = False
        if busy:
            return self._now(reply, text, Reply(False, f"I'm still busy with: {busy}. Say stop."))
        if answering:
            log.info("answer: %s", text)
            self._answered.set()
            self.dialog.answer(text)  # if the question just timed out, the outcome replies
        else:
            log.info("command (wyoming): %s", text)
            self._worker = threading.Thread(
                target=self._run, args=(text,), name="pfea-wyoming-command", daemon=True
            )
            self._worker.start()
        return reply

    def _now(self, reply: Future[Reply], text: str, answer: Reply) -> Future[Reply]:
        reply.set_result(answer)
        self.on_reply(text, answer)
        return reply

    def stop(self) -> None:
        """Halt the arm now, and cancel a waiting question."""
        log.warning("stop requested (wyoming)")
        with self._lock:
            self._stopping = bool(self._busy)
        try:
            self.handler.stop()
        except Exception as exc:  # a failed stop is logged; the service goes on
            log.error("stopping failed: %s", exc)
        self._answered.set()
        self.dialog.answer(None)

    def _report(self, message: str) -> None:
        with self._lock:
            self._reports.append(message)
            again, self._stopping = self._stopping, False
        if again:  # a stop that came before the session began acting (it clears old stops)
            self.handler.stop()

    @property
    def reports(self) -> tuple[str, ...]:
        """What the command running (or last run) has reported so far."""
        with self._lock:
            return tuple(self._reports)

    def _said(self, extra: str = "", default: str = "") -> str:
        """What pfea would have said since the last reply (every report with `[tts]
        speak_steps`, else the last), then `extra`. Call with the lock held."""
        new = [r for r in self._reports[self._sent :] if r.strip()]
        self._sent = len(self._reports)
        said = new if self.speak_steps else new[-1:]
        return " ".join([*said, extra]).strip() or default

    def _deliver(self, reply: Reply, done: bool = False) -> None:
        with self._lock:
            waiter, self._waiter = self._waiter, None
            if done:  # before the reply goes out: the next command must not find pfea busy
                self._busy = ""
        if waiter is None or waiter[0].done():
            log.info("no one waits for the reply %r (stopped, or the client went away)", reply)
            return
        self.on_reply(waiter[1], reply)
        try:
            waiter[0].set_result(reply)
        except InvalidStateError:  # cancelled just now: the service is shutting down
            log.info("the reply %r came too late", reply)

    def _on_question(self, question: str) -> None:
        if question:
            self._answered.clear()
            with self._lock:
                text = self._said(extra=question)
            self._deliver(Reply(True, text, asks=True))

    def _run(self, text: str) -> None:
        try:
            if self._takes_ask:
                ok = bool(self.handler.handle(text, self._report, ask=self.dialog.ask))
            else:
                ok = bool(self.handler.handle(text, self._report))
            with self._lock:
                said = self._said(default="Done." if ok else "That did not work.")
            reply = Reply(ok, said)
        except Exception as exc:  # the agent's failure is the reply; the service goes on
            log.debug("handler raised", exc_info=True)
            ok, reply = False, Reply(False, f"That failed: {exc}")
        self.results.append((text, ok))
        log.info("command %s: %s", "succeeded" if ok else "failed", text)
        self._deliver(reply, done=True)

    def close(self, timeout_s: float = 30.0) -> None:
        """Stop what runs, wait for it, and close the session (the arm homes / stops)."""
        self._closed.set()
        if self.busy:
            self.stop()
        worker = self._worker
        if worker is not None:
            worker.join(timeout_s)
        closer = getattr(self.handler, "close", None)
        if callable(closer):
            closer()


def handle_info(brain: str) -> Any:
    """What `describe` answers: one installed handle program, `pfea`, English."""
    from importlib.metadata import PackageNotFoundError, version

    from wyoming.info import Attribution, HandleModel, HandleProgram, Info

    try:
        ver = version("pfea-cli")
    except PackageNotFoundError:
        ver = None
    by = Attribution(name="pfea", url="")
    model = HandleModel(
        name=f"pfea-{brain}",
        languages=["en"],
        attribution=by,
        installed=True,
        description=f"PFEA agent with the {brain} brain: moves objects with a robot arm",
        version=ver,
    )
    program = HandleProgram(
        name=PROGRAM,
        attribution=by,
        installed=True,
        description="Voice commands for a robot arm (put, stack, sort ...)",
        version=ver,
        models=[model],
    )
    return Info(handle=[program])


def _connection(commands: Commands, info: Any, reader: Any, writer: Any) -> Any:
    from wyoming.asr import Transcript
    from wyoming.info import Describe
    from wyoming.server import AsyncEventHandler

    class Connection(AsyncEventHandler):
        async def handle_event(self, event: Any) -> bool:
            if Describe.is_type(event.type):
                await self.write_event(info.event())
                return True
            if Transcript.is_type(event.type):
                heard = Transcript.from_event(event)
                reply = await asyncio.wrap_future(commands.submit(heard.text))
                try:
                    await self.write_event(reply.event(heard.context))
                except OSError as exc:
                    log.info("the client left before the reply (%s)", exc)
                    return False
            return True

    return Connection(reader, writer)


def listen_uri(uri: str) -> str:
    """`uri` if pfea can listen on it, else ServeError naming the form it must have."""
    try:
        return check_uri(uri, "--wyoming")
    except ValueError as exc:
        raise ServeError(str(exc)) from None


class WyomingService:
    """Serves `commands` as a handle program on `uri` (tcp://HOST:PORT or unix:///PATH)."""

    def __init__(self, uri: str, commands: Commands, brain: str = "rules") -> None:
        self.uri = listen_uri(uri)
        self.commands = commands
        self.info = handle_info(brain)
        self.ready = threading.Event()
        """Set once the socket listens (or listening failed: see `error`)."""
        self.error: ServeError | None = None

    def start(self, until: threading.Event) -> threading.Thread:
        """Serve on a thread until `until` is set (from any thread). Returns once the socket
        listens; ServeError when it cannot."""
        thread = threading.Thread(
            target=lambda: asyncio.run(self._main(until)), name="pfea-wyoming", daemon=True
        )
        thread.start()
        self.ready.wait()
        if self.error is not None:
            thread.join()
            raise self.error
        return thread

    async def _main(self, until: threading.Event) -> None:
        from wyoming.server import AsyncServer

        server = AsyncServer.from_uri(self.uri)
        try:
            await server.start(partial(_connection, self.commands, self.info))
        except OSError as exc:
            why = exc.strerror or str(exc)
            self.error = ServeError(
                f"cannot listen on {self.uri} ({why}); is another pfea serve running? "
                "pick another port in --wyoming"
            )
            self.ready.set()
            return
        log.info("Wyoming handle program '%s' on %s", PROGRAM, self.uri)
        self.ready.set()
        try:
            while not until.is_set():
                await asyncio.sleep(0.1)
        finally:
            await server.stop()
