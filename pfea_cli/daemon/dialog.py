"""The question turn: pfea asks, and the next thing heard (or typed) is the answer.

One question waits at a time. Both of pfea's ask-backs go through here: "Did you mean: ...?" for
an unsure transcript (the daemon's), and the agent's "Which plate: ...?" (the handler's `ask`).
Answers are read with the one dialog vocabulary (language/dialog.py).
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable

from pfea_cli.language.dialog import read_answer

log = logging.getLogger(__name__)


class Dialog:
    def __init__(
        self,
        say: Callable[[str], None],
        wait_said: Callable[[float], bool],
        answer_timeout_s: float,
        say_timeout_s: float,
        hearing: Callable[[], bool],
        ended: Callable[[], bool],
        on_question: Callable[[str], None],
    ) -> None:
        """`say` queues speech and `wait_said(timeout)` waits until it has been played;
        `hearing()`: an answer is being spoken or transcribed right now (wait for it);
        `ended()`: no answer can come any more (shutdown, or the audio ran out);
        `on_question(text)`: the question shown ('' once it is over)."""
        self._say = say
        self._wait_said = wait_said
        self.answer_timeout_s = answer_timeout_s
        self.say_timeout_s = say_timeout_s
        self._hearing = hearing
        self._ended = ended
        self._on_question = on_question
        self._lock = threading.Lock()
        self._answers: queue.Queue[str | None] | None = None

    @property
    def waiting(self) -> bool:
        """A question waits for its answer."""
        with self._lock:
            return self._answers is not None

    def answer(self, text: str | None) -> bool:
        """Hand `text` to the question waiting for it (None: cancel); False when none waits."""
        with self._lock:
            answers = self._answers
        if answers is None:
            return False
        answers.put(text)
        return True

    def ask(self, question: str) -> str | None:
        """Speak `question` and return the next utterance's transcript. None when nothing was
        said within `answer_timeout_s` of the question's end, or no answer can come: cancel."""
        answers: queue.Queue[str | None] = queue.Queue()
        log.info("asking: %s", question)
        # Queued before the answer slot opens: replay reads on once both are true, and the
        # echo gate must already be holding for the question when the answer's audio comes.
        self._say(question)
        with self._lock:
            self._answers = answers
        self._on_question(question)
        try:
            self._wait_said(self.say_timeout_s)  # the clock starts once it has been said
            return self._await(answers)
        finally:
            with self._lock:
                self._answers = None
            self._on_question("")

    def _await(self, answers: queue.Queue[str | None]) -> str | None:
        deadline = time.monotonic() + self.answer_timeout_s
        while True:
            try:
                answer = answers.get(timeout=0.05)
                log.info("answer: %r", answer)
                return answer
            except queue.Empty:
                pass
            if self._ended() or (time.monotonic() >= deadline and not self._hearing()):
                break
        try:
            return answers.get_nowait()
        except queue.Empty:
            log.info("no answer within %.1f s; cancelled", self.answer_timeout_s)
            return None

    def confirm(self, text: str) -> str | None:
        """Ask back an unsure transcript: the command to run, or None (no, or no answer)."""
        said = text.rstrip(".?! ")
        said = said[:1].lower() + said[1:] if said[:2] != "I " else said
        kind, rest = read_answer(self.ask(f"Did you mean: {said}?"))
        if kind == "yes":
            return text
        if kind == "other" and rest:
            return rest
        return None
