"""The daemon with real audio sources, Whisper and Piper, and a scripted command handler:
replay, spoken stop during motion, the control socket, failures that must not end the loop."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator

import numpy as np
import pytest

from pfea_cli.audio.capture import WavSource, read_wav, resample
from pfea_cli.audio.playback import WavSink
from pfea_cli.config import Config
from pfea_cli.daemon import control
from pfea_cli.daemon.loop import Daemon
from pfea_cli.language.dialog import is_stop
from pfea_cli.messages import AudioChunk
from tests.support.voice import ScriptedHandler, instruction_wav, piper, stems, utterance, whisper


class SilenceSource:
    """Quiet room noise in real time until closed (commands come over the socket)."""

    rate = 16000

    def __init__(self) -> None:
        self._closed = threading.Event()

    def chunks(self) -> Iterator[AudioChunk]:
        rng = np.random.default_rng(0)
        n, t = 512, 0
        while not self._closed.wait(n / self.rate / 4):  # 4x real time
            yield AudioChunk(
                (rng.standard_normal(n) * 1e-3).astype(np.float32), self.rate, t / 16000
            )
            t += n

    def close(self) -> None:
        self._closed.set()


def make_daemon(tmp_path, source, handler, **kw) -> Daemon:
    return Daemon(
        Config(), source, whisper("tiny.en"), piper(), WavSink(tmp_path / "said.wav"), handler, **kw
    )


def test_stop_words() -> None:
    stops = ("stop", "halt", "freeze")
    for text in ("Stop.", "Stop!", "stop now please", "Halt the arm.", "Freeze!", "stop, stop"):
        assert is_stop(text, stops), text
    for text in ("", "Stop the music and pick up the apple.", "Put the stop sign on the plate."):
        assert not is_stop(text, stops), text


def test_replay_runs_each_command_and_speaks_the_replies(tmp_path) -> None:
    wav = instruction_wav(tmp_path / "in.wav", "Place the fruits onto the plate.")
    handler = ScriptedHandler(("I placed the apple on the plate.", "All fruits are on the plate."))
    d = make_daemon(tmp_path, WavSource(wav), handler, sequential=True)
    status = d.run()
    assert len(handler.commands) == 1
    assert stems("place", "fruits", "plate") <= stems(handler.commands[0])
    assert d.record.replies == list(handler.steps) and d.record.results == [True]
    assert status.state == "stopped" and status.errors == 0
    said, rate = read_wav(tmp_path / "said.wav")
    heard = whisper("tiny.en").transcribe(utterance(resample(said, rate, 16000))).text
    assert stems("fruits", "plate") <= stems(heard), heard  # say less: the summary only


def test_spoken_stop_halts_the_motion_and_socket_drives_the_daemon(tmp_path) -> None:
    wav = instruction_wav(tmp_path / "in.wav", "Stack the blocks.", "Stop.")
    handler = ScriptedHandler(("I stacked the blocks.",), move_s=60.0)
    sock = tmp_path / "pfea.sock"
    d = make_daemon(tmp_path, WavSource(wav, speed=3.0, tail_s=1.0), handler, socket_path=sock)
    runner = threading.Thread(target=d.run, kwargs={"exit_at_end": False})
    runner.start()
    try:
        assert handler.started.wait(20.0), "the first command never reached the handler"
        reply = control.request(sock, {"cmd": "status"})
        assert reply["status"]["state"] in ("acting", "hearing")
        deadline = time.monotonic() + 20.0
        while handler.stops == 0 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert handler.stops >= 1, f"spoken stop not acted on; heard {d.status.heard!r}"
        assert stems("blocks") <= stems(handler.commands[0]), handler.commands
        assert d.wait_idle(10.0)
        assert d.record.results == [False]  # the motion was cut short
        assert control.request(sock, {"cmd": "shutdown"}) == {"ok": True, "shutting_down": True}
        runner.join(10.0)
        assert not runner.is_alive()
    finally:
        d.shutdown()
        runner.join(10.0)
    assert not sock.exists()
    with pytest.raises(control.ControlError, match="no pfea daemon"):
        control.request(sock, {"cmd": "status"})


def test_failures_are_spoken_and_the_daemon_goes_on(tmp_path) -> None:
    handler = ScriptedHandler(("Done.",), fail_on="explode")
    sock = tmp_path / "c.sock"
    d = make_daemon(tmp_path, SilenceSource(), handler, socket_path=sock)
    runner = threading.Thread(target=d.run)
    runner.start()
    try:
        assert control.request(sock, {"cmd": "send", "text": "Please explode."})["accepted"]
        assert d.wait_idle(10.0)
        assert control.request(sock, {"cmd": "send", "text": "Pick up the apple."})["accepted"]
        assert d.wait_idle(10.0)
        status = control.request(sock, {"cmd": "status"})["status"]
        assert status["errors"] == 1 and "planner is unreachable" in status["last_error"]
        assert status["commands"] == 2
        assert d.record.results == [False, True]
        assert "That failed: the planner is unreachable" in d.speech.spoken
        with pytest.raises(control.ControlError, match="unknown request"):
            control.request(sock, {"cmd": "dance"})
        with pytest.raises(control.ControlError, match="send needs"):
            control.request(sock, {"cmd": "send"})
        assert control.request(sock, {"cmd": "stop"})["stopped"] is True
        handler.move_s = 30.0
        handler.started.clear()
        assert control.request(sock, {"cmd": "send", "text": "Stack the blocks."})["accepted"]
        assert handler.started.wait(5.0)
        busy = control.request(sock, {"cmd": "send", "text": "Pick up the apple."})
        assert busy["accepted"] is False and "busy" in busy["reason"]
        assert control.request(sock, {"cmd": "send", "text": "Stop!"})["stopped"] is True
        assert d.wait_idle(10.0) and d.record.results == [False, True, False]
    finally:
        d.shutdown()
        runner.join(10.0)
    # each stop reached the handler; one within STARTING_S of a command's start is applied
    # once more at its first line (daemon/turns.py: it may have come before the handler
    # cleared its own flag), which is harmless
    assert 2 <= handler.stops <= 3


def test_asr_error_is_reported_not_fatal(tmp_path) -> None:
    class Broken:
        name = "broken"

        def transcribe(self, utterance, hints=None):
            raise RuntimeError("model file truncated")

    wav = instruction_wav(tmp_path / "in.wav", "Pick up the apple.", "Pick up the pear.")
    handler = ScriptedHandler()
    d = Daemon(
        Config(),
        WavSource(wav),
        Broken(),
        piper(),
        WavSink(tmp_path / "o.wav"),
        handler,
        sequential=True,
    )
    status = d.run()
    assert status.errors == 2 and handler.commands == []
    assert d.speech.spoken == ["I could not transcribe that: model file truncated"] * 2


def test_second_daemon_on_the_same_socket_is_refused(tmp_path) -> None:
    sock = tmp_path / "one.sock"
    server = control.ControlServer(sock, lambda msg: {"pong": msg["cmd"]})
    try:
        assert control.request(sock, {"cmd": "status"})["pong"] == "status"
        with pytest.raises(control.ControlError, match="already running"):
            control.ControlServer(sock, lambda msg: {})
    finally:
        server.close()
    sock.write_text("")  # a file that is not a socket is never deleted (issue 15, item 13)
    with pytest.raises(control.ControlError, match="not a socket"):
        control.ControlServer(sock, lambda msg: {})
    assert sock.is_file()


def test_speak_steps_off_speaks_only_the_summary(tmp_path) -> None:
    import dataclasses

    cfg = Config()
    cfg = dataclasses.replace(cfg, tts=dataclasses.replace(cfg.tts, speak_steps=False))
    handler = ScriptedHandler(("Step one done.", "Step two done.", "All done."))
    d = Daemon(
        cfg, SilenceSource(), whisper("tiny.en"), piper(), WavSink(tmp_path / "o.wav"), handler
    )
    runner = threading.Thread(target=d.run)
    runner.start()
    try:
        assert d.submit("Do three things.", origin="test")["accepted"]
        assert d.wait_idle(10.0)
    finally:
        d.shutdown()
        runner.join(10.0)
    assert d.record.replies == list(handler.steps)
    assert d.speech.spoken == ["All done."]


def test_a_stop_before_the_command_starts_moves_nothing(tmp_path) -> None:
    """'Stop' heard between accepting a command and its handler starting (which clears the
    agent's own stop flag) is not lost: the command never runs, or stops at its plan."""
    from pfea_cli.daemon import turns

    handler = ScriptedHandler(("I stacked the blocks.",))
    d = make_daemon(tmp_path, SilenceSource(), handler)
    d._busy.acquire()
    d.stop_motion("socket")
    turns.run_command(d, "Stack the blocks.")
    assert handler.commands == [] and d.record.results == [False]
    assert not d._busy.locked()

    class PlanFirst(ScriptedHandler):
        def handle(self, text, report) -> bool:  # type: ignore[no-untyped-def]
            self.commands.append(text)
            self._stop.clear()  # as the agent does when it starts
            d.stop_requested.set()  # ... and the stop lands just after
            report("Plan: stack the blocks.")
            return not self._stop.wait(5.0)

    late = PlanFirst()
    d.handler = late
    d.stop_requested.clear()
    d._busy.acquire()
    t0 = time.monotonic()
    turns.run_command(d, "Stack the blocks.")
    assert late.commands == ["Stack the blocks."] and late.stops == 1
    assert d.record.results == [False, False] and time.monotonic() - t0 < 4.0


def test_status_snapshot_draws_what_the_running_rig_sees(tmp_path) -> None:
    """`pfea status --snapshot FILE`: the daemon's own rig (the simulated scene it drives)
    looks once and writes the drawn camera image; refused while a command runs, one line."""
    import cv2

    from pfea_cli.rigs.session import AgentSession

    session = AgentSession(Config(), 5, 0)
    sock = tmp_path / "s.sock"
    d = make_daemon(tmp_path, SilenceSource(), session, socket_path=sock)
    runner = threading.Thread(target=d.run)
    runner.start()
    try:
        out = tmp_path / "now.png"
        reply = control.request(sock, {"cmd": "snapshot", "path": str(out)}, timeout_s=30.0)
        assert reply["snapshot"] == str(out) and "sees 7 object(s)" in reply["seen"]
        image = cv2.imread(str(out))
        assert image is not None and image.shape[1] == Config().camera.width
        with pytest.raises(control.ControlError, match="needs"):
            control.request(sock, {"cmd": "snapshot", "path": "x.jpg"})
        d._busy.acquire()  # a command is running
        try:
            with pytest.raises(control.ControlError, match="busy with a command"):
                control.request(sock, {"cmd": "snapshot", "path": str(out)})
        finally:
            d._busy.release()
    finally:
        d.shutdown()
        runner.join(10.0)
        session.close()
