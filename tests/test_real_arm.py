"""`pfea run --arm jaka` end to end against the JAKA emulator backed by the simulator (loopback,
perception from the published sim camera frames): success, calibration refusal, dry-run gating,
stop through the session; plus the frames directory and SimArm's tilted moves."""

from __future__ import annotations

import json
import math
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from pfea_cli.cli.main import app
from pfea_cli.config import Config, JakaSettings, load, replace
from pfea_cli.emulator.jaka_emulated_arm import MOVE_COMMANDS
from pfea_cli.emulator.jaka_emulator import JakaEmulator
from pfea_cli.emulator.jaka_sim_backend import SimBackedArm, sim_backend
from pfea_cli.knowledge import goals
from pfea_cli.perception.camera import Intrinsics
from pfea_cli.perception.live_frames import LatestFrames, publish
from pfea_cli.robots.arm import ArmError, Pose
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


def test_sim_arm_moves_tilted_and_refuses_steep_tilts() -> None:
    with World(Config()) as world:
        arm = world.arm
        arm.move_tilted(Pose(0.45, 0.0, 0.3), 15.0, -10.0)
        z = np.asarray(arm.tool_matrix())[:3, 2]  # tool z: straight down when untilted
        assert math.degrees(math.acos(-z[2])) == pytest.approx(math.hypot(15, 10), abs=1.5)
        with pytest.raises(ArmError, match="tilt beyond"):
            arm.move_tilted(Pose(0.45, 0.0, 0.3), 35.0, 0.0)


def test_frames_directory_round_trip(tmp_path: Path) -> None:
    intr = Intrinsics(8, 6, 5.0, 5.0, 4.0, 3.0)
    rgb = np.zeros((6, 8, 3), np.uint8)
    rgb[2, 3] = (10, 20, 30)
    depth = np.full((6, 8), 0.75, np.float32)
    seg = np.full((6, 8), -1, np.int32)
    seg[1:3, 1:3] = 7
    for seq in range(1, 7):
        publish(tmp_path, seq, rgb, depth, intr, seg=seg, identities={7: "stapler"})
    frame = LatestFrames(tmp_path).read()
    assert frame.seq == 6 and frame.intrinsics == intr
    assert frame.rgb[2, 3].tolist() == [10, 20, 30]
    assert np.allclose(frame.depth, 0.75) and (frame.seg == seg).all()
    assert frame.identities == {7: "stapler"}
    assert len(list(tmp_path.glob("frame_*"))) == 4  # old frames pruned


def test_jaka_settings_default_to_the_real_ports() -> None:
    s = JakaSettings()
    assert (s.command_port, s.state_port) == (10001, 10000)


def test_twin_rebuilds_the_perceived_scene_and_proxies_unknown_objects() -> None:
    from dataclasses import replace as dc_replace

    from pfea_cli.messages import Observation
    from pfea_cli.rigs.dry_run import twin_world
    from pfea_cli.rigs.sim_rig import make_rig

    with make_rig(Config(), 11, 2) as rig:
        seen = rig.detector.observe()
    stapler = next(v for v in seen.objects if v.name == "stapler")
    odd = dc_replace(stapler, name="yellow_object_1", label="yellow object", category="object")
    others = tuple(v for v in seen.objects if v.name != "stapler")
    world, proxies = twin_world(Config(), Observation(objects=(*others, odd)))
    with world:
        assert proxies == ["yellow object"]
        twin = {v.name: v for v in world.true_views()}
        for v in others:
            assert math.dist(twin[v.name].position[:2], v.position[:2]) < 0.02, v.name
        assert twin["yellow_object_1"].label == "yellow object"
        assert math.dist(twin["yellow_object_1"].position[:2], stapler.position[:2]) < 0.02


def test_calibration_flow_through_the_jaka_protocol_recovers_the_camera() -> None:
    """The real-arm calibration path (JakaArm.move_tilted / tool_matrix over TCP) on the
    emulator backed by the simulator, the board held by the simulated gripper."""
    from pfea_cli.perception.handeye import BoardSpec
    from pfea_cli.rigs import calibrate as cal
    from pfea_cli.robots.jaka import JakaArm
    from pfea_cli.sim.board import HeldBoard

    cfg = Config()
    world = World(cfg)
    backend = SimBackedArm(world, cfg.jaka, None)
    try:
        with JakaEmulator(command_port=0, state_port=-1, arm=backend) as emu:
            board = HeldBoard(world, BoardSpec())

            def capture() -> np.ndarray:
                with backend.sim_lock:
                    return board.capture()

            jaka = JakaSettings(
                host="127.0.0.1", command_port=emu.command_port, poll_interval_s=0.01
            )
            with JakaArm(cfg.arm, jaka) as arm:
                run = cal.collect(arm, capture, world.camera.intrinsics, BoardSpec(), cal.poses())
            tilted = [r for r in emu.requests if r.get("cmdName") == "moveL"]
            assert any(abs(r["cartPosition"][4]) > 10 for r in tilted)  # ry: really tilted
        mm, deg = cal.pose_error(run.result.transform, world.camera.cam_to_world)
        assert run.detected >= 12 and mm < 5.0 and deg < 1.0
    finally:
        backend.halt()
        world.close()
