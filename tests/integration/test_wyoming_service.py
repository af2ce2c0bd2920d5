"""pfea as a Wyoming handle program, driven with the wyoming client library the way Home
Assistant's conversation agent drives it: describe, a transcript carried out in the simulator
(handled), a stop while the arm moves, an unknown command and a busy one (not handled, with the
reason), and a question answered by the next transcript."""

from __future__ import annotations

import threading

import pytest

from pfea_cli.config import Config, replace
from pfea_cli.daemon.wyoming_service import Commands, ServeError, WyomingService
from tests.support.voice import ScriptedHandler, wait_for
from tests.support.wyoming_servers import describe, free_port, handle

pytestmark = pytest.mark.slow


class Served:
    def __init__(self, handler, cfg: Config | None = None) -> None:
        self.cfg = cfg or Config()
        self.seen: list[tuple[str, str]] = []
        self.commands = Commands(
            handler, self.cfg, on_reply=lambda heard, r: self.seen.append((heard, r.text))
        )
        self.port = free_port()
        self.until = threading.Event()
        service = WyomingService(f"tcp://127.0.0.1:{self.port}", self.commands)
        self.thread = service.start(self.until)

    def close(self) -> None:
        self.until.set()
        self.thread.join(10)
        self.commands.close()


@pytest.fixture
def session():
    from pfea_cli.rigs.open import open_session
    from pfea_cli.sim.banner import quiet_stdout

    with quiet_stdout():
        s = open_session(Config(), 5, 0)
    yield s
    s.close()


@pytest.fixture
def served(session):
    srv = Served(session)
    yield srv
    srv.close()


def on(session, obj: str, base: str) -> bool:
    return not session.rig.goal_problems([{"pred": "on", "objects": obj, "base": base}])


def test_describe_offers_the_pfea_handle_program(served) -> None:
    info = describe(served.port)
    assert not info.asr and not info.tts
    (program,) = info.handle
    assert program.name == "pfea" and program.installed
    assert program.models[0].installed and program.models[0].languages == ["en"]


def test_a_transcript_moves_the_arm_and_is_handled(served, session) -> None:
    assert not on(session, "apple", "red_plate")
    kind, text, data = handle(served.port, "Put the apple on the red plate.")
    assert kind == "handled", text
    assert on(session, "apple", "red_plate")
    # what Home Assistant speaks: the outcome (the steps are said only on a long task)
    assert text.startswith("Done: the apple is on the red plate"), text
    assert data["context"] == {"conversation_id": "test"}  # Home Assistant's context comes back
    assert "continue_conversation" not in data
    assert served.commands.results == [("Put the apple on the red plate.", True)]


def test_an_unknown_command_is_not_handled_with_the_reason(served, session) -> None:
    before = [v.position for v in session.rig.truth()]
    kind, text, _ = handle(served.port, "sing a song")
    assert kind == "not-handled"
    assert text.startswith("I can't sing a song; I can put things in, on or next to others")
    assert [v.position for v in session.rig.truth()] == before


def test_stop_halts_the_command_that_runs_and_busy_is_not_handled() -> None:
    handler = ScriptedHandler(steps=("Placed the apple.", "Placed the pear."), move_s=30.0)
    srv = Served(handler)
    try:
        first: dict[str, tuple] = {}
        t = threading.Thread(
            target=lambda: first.update(r=handle(srv.port, "put the fruits on the plate"))
        )
        t.start()
        wait_for(handler.started.is_set, 30, "the command to start")
        kind, text, _ = handle(srv.port, "put the pear in the bowl")
        assert kind == "not-handled" and text.startswith("I'm still busy with: put the fruits")
        assert handle(srv.port, "Stop!")[:2] == ("handled", "Stopping.")
        t.join(10)
        assert handler.stops >= 1 and first["r"][:2] == ("not-handled", "Stopped.")
        assert handler.commands == ["put the fruits on the plate"]  # the busy one never ran
        assert srv.commands.busy == ""
    finally:
        srv.close()


def test_a_real_stop_cuts_a_long_sort_short(served, session) -> None:
    res: dict[str, tuple] = {}
    t = threading.Thread(
        target=lambda: res.update(r=handle(served.port, "put all the fruits on the white plate"))
    )
    t.start()
    wait_for(lambda: served.commands.reports, 30, "the sort's plan")
    assert handle(served.port, "halt the arm please")[:2] == ("handled", "Stopping.")
    t.join(120)
    kind, text, _ = res["r"]
    fruits = ("apple", "lemon", "strawberry", "orange")
    placed = [f for f in fruits if on(session, f, "white_plate")]
    assert kind == "not-handled" and len(placed) < 4, (text, placed)


class LateStart:
    """The session, with the worker thread slow to reach it: a stop comes in between."""

    def __init__(self, session) -> None:
        self.session = session
        self.go = threading.Event()

    def handle(self, text, report, ask=None) -> bool:
        self.go.wait(30)
        return self.session.handle(text, report, ask=ask)  # clears any earlier stop

    def stop(self) -> None:
        self.session.stop()


def test_a_stop_before_the_session_acts_still_stops_it(session) -> None:
    late = LateStart(session)
    srv = Served(late)
    try:
        before = [v.position for v in session.rig.truth()]
        reply = srv.commands.submit("put all the fruits on the white plate")
        assert handle(srv.port, "stop")[:2] == ("handled", "Stopping.")
        late.go.set()
        assert not reply.result(120).handled
        assert [v.position for v in session.rig.truth()] == before  # stopped after the plan
    finally:
        srv.close()


def test_a_question_continues_the_conversation_and_the_answer_finishes_it(served, session):
    kind, text, data = handle(served.port, "Put the apple on the plate.")
    assert kind == "handled" and data["continue_conversation"] is True
    assert text == "Which plate: the red plate or the white plate?"
    assert served.commands.busy  # the command waits for its answer
    kind, text, data = handle(served.port, "the white one")
    assert kind == "handled", text
    assert on(session, "apple", "white_plate") and "continue_conversation" not in data
    assert [heard for heard, _ in served.seen] == ["Put the apple on the plate.", "the white one"]


def test_an_unanswered_question_cancels(session) -> None:
    cfg = replace(replace(Config(), "daemon", ask_timeout_s=0.3), "tts", timeout_s=0.3)
    srv = Served(session, cfg)
    try:
        assert handle(srv.port, "Put the apple on the plate.")[0] == "handled"
        wait_for(lambda: srv.commands.results != [], 30, "the question to time out")
        assert srv.commands.results == [("Put the apple on the plate.", False)]
        kind, text, _ = handle(srv.port, "put the lemon on the red plate")  # a new command
        assert kind == "handled" and on(session, "lemon", "red_plate"), text
        assert not on(session, "apple", "red_plate") and not on(session, "apple", "white_plate")
    finally:
        srv.close()


def test_a_port_in_use_is_one_line(served) -> None:
    with pytest.raises(ServeError, match=rf"cannot listen on tcp://127.0.0.1:{served.port} \("):
        WyomingService(f"tcp://127.0.0.1:{served.port}", served.commands).start(threading.Event())
    with pytest.raises(ServeError, match="--wyoming must look like tcp://HOST:PORT"):
        WyomingService("0.0.0.0:10700", served.commands)
