"""An episode's video (sim/recorder.py): one frame per 1/fps of simulated time plus the held
end, the size of its views side by side, the arm's motion and the caption in the pictures."""

from __future__ import annotations

import pytest
from PIL import Image

from pfea_cli.config import Config
from pfea_cli.config_sim import RecordSettings
from pfea_cli.robots.arm import Pose
from pfea_cli.sim.recorder import Recorder
from pfea_cli.sim.scenes import build_scene
from tests.unit.test_video import decode


@pytest.mark.parametrize(("view", "ext"), [("both", ".mp4"), ("oblique", ".gif")])
def test_a_recorded_motion_has_the_expected_frames(tmp_path, view, ext):
    s = RecordSettings(fps=4.0, width=160, height=120, view=view, hold_s=0.5)
    with build_scene(Config(), 3, 0) as world:
        rec = Recorder(world, tmp_path / f"v{ext}", s)
        start = world.steps
        world.arm.move_to(Pose(0.45, 0.2, 0.2, 0.0))
        world.caption = "Step 1 of 1: moving over the table."
        world.settle(30)
        end = world.steps
        path = rec.save()
    k = rec.every
    assert k == 60  # 240 Hz physics, 4 frames per simulated second
    want = 1 + (end // k - start // k) + 2  # the first, one per 1/4 s, the end held 0.5 s
    frames = decode(path)
    assert rec.frames == want
    if ext == ".gif":  # Pillow merges identical frames (the held end) into one longer frame
        with Image.open(path) as im:
            durations = []
            for n in range(im.n_frames):
                im.seek(n)
                durations.append(im.info["duration"])
        assert sum(durations) == want * 250
    else:
        assert len(frames) == want
    assert frames[0].shape == (120, 320 if view == "both" else 160, 3)
    moved = abs(frames[0].astype(int) - frames[-1].astype(int)).mean()
    assert moved > 3, "the arm's motion does not show"
    # the caption appears once it is set: a dark band over the top rows of the last frames
    assert frames[-1][:14].mean() < 0.6 * frames[0][:14].mean()
