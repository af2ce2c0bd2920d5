"""`pfea run --arm jaka` end to end against the JAKA emulator backed by the simulator (loopback,
perception from the published sim camera frames): success, calibration refusal, dry-run gating,
stop through the session; and `pfea calibrate --sim`."""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from pfea_cli.cli.main import app
from pfea_cli.config import Config, load, replace
from pfea_cli.emulator.jaka_emulated_arm import MOVE_COMMANDS
from pfea_cli.emulator.jaka_emulator import JakaEmulator
from pfea_cli.emulator.jaka_sim_backend import SimBackedArm, sim_backend
from pfea_cli.knowledge import goals
from pfea_cli.sim.tasks import get_task
from pfea_cli.sim.world import World

CONFIG = """
[jaka]
host = "127.0.0.1"
command_port = {port}
timeout_s = 5.0
poll_interval_s = 0.01
gripper_settle_s = 0.0
"""


@dataclass
class Bench:
    emu: JakaEmulator
    backend: SimBackedArm
    frames: Path
    calibration: Path
    config: Path

    def sent(self, *names: str) -> list[dict]:
        return [r for r in list(self.emu.requests) if r.get("cmdName") in names]

    def run(self, instruction: str, *extra: str) -> tuple[int, str, float]:
        args = ["--config", str(self.config), "run", "--arm", "jaka", "--frames", str(self.frames)]
        t = time.monotonic()
        r = CliRunner().invoke(app, [*args, *extra, instruction])
        return r.exit_code, r.output, time.monotonic() - t


@pytest.fixture
def bench(tmp_path: Path) -> Iterator[Bench]:
    frames = tmp_path / "frames"
    backend, calibration = sim_backend(Config(), 11, 0, frames)
    assert calibration is not None
    emu = JakaEmulator(command_port=0, state_port=-1, arm=backend).start()
    config = tmp_path / "pfea.toml"
    config.write_text(CONFIG.format(port=emu.command_port))
    try:
        yield Bench(emu, backend, frames, calibration, config)
    finally:
        emu.shutdown()
        backend.halt()
        backend.world.close()


@pytest.mark.parametrize("tid", ["r01", "r02"])
def test_run_on_the_emulated_jaka_puts_it_in_the_box(bench: Bench, tid: str) -> None:
    task = get_task(tid)  # the clip, the stapler
    code, out, seconds = bench.run(task.instruction, "--calibration", str(bench.calibration))
    assert code == 0, out
    assert "dry run" in out and "now on the real arm" in out  # require_dry_run is the default
    assert bench.sent("moveL") and bench.sent("set_digital_output")
    with bench.backend.sim_lock:
        assert goals.check(bench.backend.world.true_views(), task.goal) == []
    assert seconds < 60


def test_run_refuses_a_real_arm_without_a_calibration_file(bench: Bench) -> None:
    code, out, _ = bench.run("Put the iron clip into the box")
    assert code == 1
    assert "calibration" in out and "pfea calibrate" in out
    assert list(bench.emu.requests) == []  # refused before connecting


def test_a_failed_dry_run_never_moves_the_real_arm(bench: Bench) -> None:
    with bench.backend.sim_lock:
        w = bench.backend.world
        clip = next(v for v in w.true_views() if v.name == "binder_clip")
        # Out of the workspace (|y| <= 0.45 m) but in view: the rehearsal's pick is refused.
        w.push("binder_clip", 0.55 - clip.position[0], 0.52 - clip.position[1])
    bench.backend.publish_frame()
    code, out, _ = bench.run(
        "Put the iron clip into the box", "--calibration", str(bench.calibration)
    )
    assert code == 1, out
    assert "did not move" in out
    assert bench.sent(*MOVE_COMMANDS, "set_digital_output") == []


def test_stop_through_the_session_halts_a_jaka_move(bench: Bench) -> None:
    """What `pfea listen` does with [arm] kind = "jaka": a session over the real rig (dry run
    first); a spoken "stop" / `pfea stop` calls session.stop() while the arm moves."""
    from pfea_cli.cli.voice import _agent

    cfg = replace(load(bench.config), "camera", extrinsics_file=str(bench.calibration))
    cfg = replace(cfg, "arm", kind="jaka")
    session = _agent(cfg, 11, 0, str(bench.frames))
    assert session.gate is not None  # require_dry_run
    out: dict = {}
    worker = threading.Thread(
        target=lambda: out.setdefault("ok", session.handle("Put the stapler in the box", print))
    )
    with session:
        worker.start()
        deadline = time.monotonic() + 30
        while not bench.backend.moving and time.monotonic() < deadline:
            time.sleep(0.001)
        assert bench.backend.moving, "no move started"
        session.stop()
        worker.join(timeout=20)
        assert not worker.is_alive()
    assert out["ok"] is False
    names = [r.get("cmdName") for r in bench.emu.requests]
    assert "stop_program" in names
    assert "stopped by request" in bench.backend.move_error
    after = names[names.index("stop_program") :]
    assert not any(n in MOVE_COMMANDS for n in after)  # no "go home" after a stop


def test_calibrate_sim_recovers_the_true_extrinsics(tmp_path: Path) -> None:
    path = tmp_path / "extrinsics.json"
    r = CliRunner().invoke(app, ["calibrate", "--sim", "--out", str(path)])
    assert r.exit_code == 0, r.output
    assert "within" in r.output
    data = json.loads(path.read_text())
    assert data["mode"] == "eye_to_hand"
    with World(Config()) as world:
        truth = world.camera.cam_to_world
    from pfea_cli.rigs.calibrate import pose_error

    mm, deg = pose_error(np.array(data["cam_to_world"]), truth)
    assert mm < 5.0 and deg < 1.0
