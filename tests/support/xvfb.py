"""A virtual X display (Debian's xvfb) for the PyBullet window, with screenshots.

Xvfb's `-fbdir` keeps the screen in a file in XWD format; screenshot() reads it back as RGB.
"""

from __future__ import annotations

import os
import shutil
import struct
import subprocess
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass
class Display:
    name: str
    """':NN', for DISPLAY."""
    fbdir: Path

    def screenshot(self) -> np.ndarray:
        """The screen now: H x W x 3 uint8 RGB."""
        return read_xwd((self.fbdir / "Xvfb_screen0").read_bytes())


def read_xwd(data: bytes) -> np.ndarray:
    """A TrueColor XWD image (what Xvfb writes: 24-bit depth in 32-bit pixels) as RGB."""
    fields = struct.unpack(">25I", data[:100])
    header_size, width, height = fields[0], fields[4], fields[5]
    byte_order, bpp, bytes_per_line = fields[7], fields[11], fields[12]
    ncolors = fields[19]
    if bpp != 32:
        raise ValueError(f"XWD with {bpp} bits per pixel; start Xvfb with -screen 0 WxHx24")
    start = header_size + 12 * ncolors
    rows = np.frombuffer(data, np.uint8, height * bytes_per_line, start).reshape(height, -1)
    px = rows[:, : width * 4].reshape(height, width, 4)
    if byte_order == 0:  # LSBFirst: B, G, R, X in memory
        return px[:, :, 2::-1].copy()
    return px[:, :, 1:4].copy()


def xvfb_missing() -> str:
    """Why no virtual display can start here ('' when one can)."""
    if shutil.which("Xvfb") is None:
        return "Xvfb is not installed (apt-get install xvfb; .ci/apt.sh does)"
    return ""


@contextmanager
def virtual_display(width: int = 1280, height: int = 800) -> Iterator[Display]:
    """A fresh Xvfb screen of this size on a free display number."""
    fbdir = Path(tempfile.mkdtemp(prefix="pfea-xvfb-"))
    for number in range(140, 200):
        if Path(f"/tmp/.X{number}-lock").exists():
            continue
        screen = ["-screen", "0", f"{width}x{height}x24", "-fbdir", str(fbdir)]
        proc = subprocess.Popen(
            ["Xvfb", f":{number}", *screen, "-nolisten", "tcp"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and proc.poll() is None:
            if Path(f"/tmp/.X11-unix/X{number}").exists() and (fbdir / "Xvfb_screen0").exists():
                break
            time.sleep(0.05)
        if proc.poll() is not None:
            continue  # taken meanwhile, or failed: try the next number
        try:
            yield Display(f":{number}", fbdir)
        finally:
            proc.terminate()
            proc.wait(timeout=10)
            shutil.rmtree(fbdir, ignore_errors=True)
        return
    raise RuntimeError("no free X display number in :140-:199")


def environ(display: Display) -> dict[str, str]:
    return {**os.environ, "DISPLAY": display.name}
