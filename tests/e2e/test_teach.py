"""`pfea teach` end to end on the JAKA emulator's frames: teach each desk object from one view
(alone on the desk mat, frames published as a camera would, no segmentation), re-seed the desk
layout, and carry out "put the stapler in the box" and "put the clip in the box" with the
tabletop-seg detector recognising only what was taught (the built-in catalog switched off)."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from pfea_cli.cli.main import app
from pfea_cli.config import Config
from pfea_cli.emulator.jaka_emulator import JakaEmulator
from pfea_cli.emulator.jaka_sim_backend import sim_backend
from pfea_cli.knowledge import catalog, goals
from pfea_cli.perception.camera import save_extrinsics
from pfea_cli.perception.live_frames import publish
from pfea_cli.sim.world import World

DESK = ("binder_clip", "stapler", "eraser", "tape_roll", "marker")
SAID = {"binder_clip": "my clip", "stapler": "my stapler", "eraser": "eraser",
        "tape_roll": "the tape", "marker": "my marker"}  # fmt: skip
CONFIG = """
[perception]
engine = "tabletop-seg"
recognise = "taught"
user_catalog = "{taught}"

[jaka]
host = "127.0.0.1"
command_port = {port}
timeout_s = 5.0
poll_interval_s = 0.01
gripper_settle_s = 0.0
"""


def _cli(config: Path, *args: str) -> tuple[int, str]:
    r = CliRunner().invoke(app, ["--config", str(config), *args])
    return r.exit_code, r.output


def _show_alone(name: str, frames: Path, seq: int) -> Path:
    """Publish a camera frame of `name` alone on the desk mat (no segmentation, no ids)."""
    with World(Config()) as world:
        world.add(catalog.get("desk_mat"), 0.55, 0.0, 0.0)
        world.add(catalog.get(name), 0.52, 0.08, 0.6)
        world.settle()
        frame = world.render()
        publish(frames, seq, frame.rgb, np.asarray(frame.depth, np.float32),
                world.camera.intrinsics)  # fmt: skip
        pose = frames / "calibration.json"
        save_extrinsics(pose, world.camera.cam_to_world, source="test")
    return pose


@pytest.fixture
def taught(tmp_path: Path) -> Iterator[tuple[Path, Path]]:
    """(config, calibration) after teaching every desk object from one view."""
    frames = tmp_path / "teach-frames"
    config = tmp_path / "pfea.toml"
    config.write_text(CONFIG.format(taught=tmp_path / "taught.json", port=1))
    pose = None
    for seq, name in enumerate(DESK, 1):
        pose = _show_alone(name, frames, seq)
        code, out = _cli(config, "teach", SAID[name], "--frames", str(frames),
                         "--calibration", str(pose))  # fmt: skip
        assert code == 0, out
        assert "Got it" in out
    assert pose is not None
    yield config, pose


@pytest.mark.slow
def test_teach_list_and_forget(taught: tuple[Path, Path], tmp_path: Path) -> None:
    config, _ = taught
    code, out = _cli(config, "teach", "--list")
    assert code == 0
    for name in DESK:
        assert f"{name}:" in out
    data = json.loads((tmp_path / "taught.json").read_text())
    clip = data["objects"]["binder_clip"]["measurement"]
    assert clip["long_m"] == pytest.approx(0.032, abs=0.004)  # measured, not copied
    code, out = _cli(config, "teach", "--forget", "marker")
    assert code == 0 and "Forgot the marker" in out
    code, out = _cli(config, "teach", "--forget", "marker")
    assert code == 1 and "no taught object 'marker'" in out
    code, out = _cli(config, "teach", "--list")
    assert "marker:" not in out and "stapler:" in out


@pytest.mark.slow
def test_teach_refuses_a_crowded_view(taught: tuple[Path, Path], tmp_path: Path) -> None:
    config, _ = taught
    frames = tmp_path / "desk"
    backend, calibration = sim_backend(Config(), 11, 3, frames)
    backend.world.close()
    code, out = _cli(config, "teach", "stapler", "--frames", str(frames),
                     "--calibration", str(calibration))  # fmt: skip
    assert code == 1 and "I see 5 things" in out and "--at X,Y" in out


@pytest.mark.slow
@pytest.mark.parametrize(
    ("instruction", "name"),
    [("Put the stapler in the box", "stapler"), ("Put the clip in the box", "binder_clip")],
)
def test_taught_objects_are_carried_out_on_a_new_layout(
    taught: tuple[Path, Path], tmp_path: Path, instruction: str, name: str
) -> None:
    config, _ = taught
    frames = tmp_path / "frames"
    backend, calibration = sim_backend(Config(), 11, 7, frames)  # a layout never taught on
    assert calibration is not None
    emu = JakaEmulator(command_port=0, state_port=-1, arm=backend).start()
    text = config.read_text().replace("command_port = 1", f"command_port = {emu.command_port}")
    config.write_text(text)
    try:
        code, out = _cli(config, "run", "--arm", "jaka", "--frames", str(frames),
                         "--calibration", str(calibration), instruction)  # fmt: skip
        assert code == 0, out
        with backend.sim_lock:
            truth = backend.world.true_views()
        assert goals.check(truth, [{"pred": "in", "objects": [name], "container": "box"}]) == []
        others = [v.name for v in truth if v.name not in (name, "box")]
        assert goals.check(truth, [{"pred": "not_in", "objects": others, "container": "box"}]) == []
    finally:
        emu.shutdown()
        backend.halt()
        backend.world.close()


@pytest.mark.slow
def test_without_teaching_the_stapler_is_not_known(tmp_path: Path) -> None:
    frames = tmp_path / "frames"
    backend, calibration = sim_backend(Config(), 11, 7, frames)
    assert calibration is not None
    emu = JakaEmulator(command_port=0, state_port=-1, arm=backend).start()
    config = tmp_path / "pfea.toml"
    config.write_text(CONFIG.format(taught=tmp_path / "none.json", port=emu.command_port))
    try:
        args = ["--frames", str(frames), "--calibration", str(calibration)]
        code, out = _cli(config, "run", "--arm", "jaka", *args, "Put the stapler in the box")
        said = " ".join(out.split())
        assert code == 1 and "I don't see a stapler" in said and "did not move" in said
    finally:
        emu.shutdown()
        backend.halt()
        backend.world.close()
