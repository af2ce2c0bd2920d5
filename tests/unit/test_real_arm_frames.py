"""The frames directory the real-arm path reads camera frames from (publish -> LatestFrames),
and the JAKA settings' default ports."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pfea_cli.config import JakaSettings
from pfea_cli.perception.camera import Intrinsics
from pfea_cli.perception.live_frames import LatestFrames, publish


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
