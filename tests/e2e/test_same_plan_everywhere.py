"""The same words give the same plan everywhere: `pfea run`'s session, the benchmark's episode
loop and the daemon (a typed command, as `pfea send` gives it, and `pfea replay` hands its
transcripts to the same session) go through one parse -> ground -> plan path."""

from __future__ import annotations

from typing import Any

import pytest

from pfea_cli.audio.playback import WavSink
from pfea_cli.bench.episode import make_agent_loop
from pfea_cli.config import Config
from pfea_cli.daemon.loop import Daemon
from pfea_cli.messages import Observation, Plan
from pfea_cli.rigs.open import open_session
from pfea_cli.rigs.sim_rig import make_rig
from tests.support.voice import piper, whisper

SAID = [
    "Put the apple and the pear on the plate.",
    "uh could you put the banana next to the cup please",
    "Put the hammer on the floor.",
    "Put the apple on the plate, then do the same with the pear.",
    "put the orange in the cup",
    "Put the round fruits on the plate and leave the rest where they are",
]


class Recorder:
    """Wraps the loop's brain: keeps the first plan, then stops the run (nothing moves)."""

    def __init__(self, brain: Any) -> None:
        self.brain = brain
        self.name = brain.name
        self.plans: list[Plan] = []

    def plan(self, instruction: str, obs: Observation, feedback: str = "") -> Plan:
        self.plans.append(self.brain.plan(instruction, obs, feedback))
        return Plan(steps=(), expected_outcome="", message="recorded")

    def convert(self, *a: Any, **k: Any) -> Any:
        return self.brain.convert(*a, **k)

    def evaluate(self, *a: Any, **k: Any) -> Any:
        return self.brain.evaluate(*a, **k)


def _reading(plan: Plan) -> tuple[Any, ...]:
    goal = tuple(
        tuple(sorted((k, repr(v)) for k, v in clause.items() if k != "at")) for clause in plan.goal
    )
    return tuple((s.skill, s.args) for s in plan.steps), goal, plan.message, plan.choices


def _by_session(text: str) -> Plan:
    with open_session(Config(), 4, 0) as session:
        rec = Recorder(session.loop.brain)
        session.loop.brain = rec
        session.run(text)
    return rec.plans[0]


def _by_bench(text: str) -> Plan:
    cfg = Config()
    with make_rig(cfg, 4, 0) as rig:
        loop = make_agent_loop("pfea", cfg, rig, "rules")
        rec = Recorder(loop.brain)
        loop.brain = rec
        loop.run(text)
    return rec.plans[0]


class _Quiet:
    """A microphone in a silent room, until closed."""

    def __init__(self) -> None:
        import threading

        self._closed = threading.Event()

    def chunks(self):
        import numpy as np

        from pfea_cli.messages import AudioChunk

        t = 0.0
        while not self._closed.wait(0.05):
            yield AudioChunk(np.zeros(800, dtype=np.float32), 16000, t)
            t += 0.05

    def close(self) -> None:
        self._closed.set()


def _by_daemon(text: str, tmp_path) -> Plan:
    cfg = Config()
    session = open_session(cfg, 4, 0)
    rec = Recorder(session.loop.brain)
    session.loop.brain = rec
    daemon = Daemon(
        cfg, _Quiet(), whisper("tiny.en"), piper(), WavSink(tmp_path / "s.wav"), session
    )
    import threading

    runner = threading.Thread(target=daemon.run, daemon=True)
    runner.start()
    try:
        assert daemon.submit(text, origin="socket")["accepted"]
        assert daemon.wait_idle(60.0)
    finally:
        daemon.shutdown()
        runner.join(30.0)
    return rec.plans[0]


@pytest.mark.parametrize("text", SAID)
def test_one_plan_for_the_same_words(text: str, tmp_path) -> None:
    session, bench, daemon = _by_session(text), _by_bench(text), _by_daemon(text, tmp_path)
    assert _reading(session) == _reading(bench) == _reading(daemon)
    assert session.steps or session.message  # each either acts or says why not
