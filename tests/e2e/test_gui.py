"""`pfea run --gui` under a virtual X display (Debian's xvfb): the window is framed on the table
with no panels over it, the arm in its own colours and the step written at the top; the run
succeeds and stdout stays clean JSON."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from tests.support.xvfb import virtual_display, xvfb_missing

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
WIDTH, HEIGHT = 1280, 800


def table_share(rgb: np.ndarray) -> float:
    """Share of pixels of the table's tan under any light (r > g > b, a warm, mid grey)."""
    r, g, b = (rgb[..., k].astype(int) for k in range(3))
    return float(((r > g) & (g > b) & (r - b > 15) & (r - b < 80) & (r > 80)).mean())


def ur_blue_pixels(rgb: np.ndarray) -> int:
    """Pixels of the UR5e's blue joint caps (its material URBlue, 125, 173, 204), lit or not."""
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV).astype(int)
    return int(((abs(hsv[..., 0] - 101) < 8) & (hsv[..., 1] > 60) & (hsv[..., 2] > 90)).sum())


def test_gui_frames_the_table_and_runs_the_task(tmp_path):
    missing = xvfb_missing()
    if missing:
        pytest.skip(f"no X server can start: {missing}")
    try:
        display_cm = virtual_display(WIDTH, HEIGHT)
        display = display_cm.__enter__()
    except RuntimeError as exc:
        pytest.skip(f"no X server can start: {exc}")
    try:
        env = {**os.environ, "DISPLAY": display.name, "PYTHONPATH": str(ROOT)}
        cmd = [sys.executable, "-m", "pfea_cli.cli.main", "run", "--gui", "--json", "--scene",
               "3", "Put the red block in the red bowl"]  # fmt: skip
        proc = subprocess.Popen(cmd, env=env, cwd=tmp_path, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)  # fmt: skip
        shots = []
        deadline = time.monotonic() + 300
        while proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.5)
            shots.append(display.screenshot())
        out, err = proc.communicate(timeout=60)
    finally:
        display_cm.__exit__(None, None, None)
    assert proc.returncode == 0, err[-2000:]
    assert json.loads(out)["exit_success"] is True  # nothing but the JSON on stdout
    framed = [s for s in shots if table_share(s) > 0.45]
    assert framed, f"the table never filled the window: best {max(map(table_share, shots)):.2f}"
    best = max(framed, key=ur_blue_pixels)
    cv2.imwrite(str(tmp_path / "gui.png"), best[:, :, ::-1])
    assert table_share(best[:, : WIDTH // 3]) > 0.35, "something covers the left of the window"
    assert ur_blue_pixels(best) > 300, "the arm is not in its materials' colours"
    # the step line: dark text on the light sky in the window's top-left corner
    captioned = [s for s in framed if (s[10:45, 20:420].max(axis=2) < 80).sum() > 150]
    assert captioned, "no step line at the top of the window"
