"""`--gui`: the PyBullet window, framed on the table, paced at about real time.

The physics steps in its DIRECT client exactly as without a window. The window is a mirror
(sim/mirror.py) in a process of its own (sim/window.py), so that its drawing never holds up the
physics: an in-process GUI client answers each command only between the frames it draws (129 s
for a task that takes 2 s in DIRECT mode). Every `[gui] fps`-th of a simulated second the
viewer sends the window the arm's joint angles, the objects' poses and the caption (the step
the agent is on), then waits until the wall clock catches up with the simulated time
(`[gui] pace`, 1 = real time). The pipe to the window is non-blocking: when the window lags,
poses wait (only the newest is sent once it catches up) and the physics never does.
"""

from __future__ import annotations

import logging
import os
import select
import subprocess
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pfea_cli
from pfea_cli.knowledge.catalog import Entry
from pfea_cli.sim.window import frame

if TYPE_CHECKING:
    from pfea_cli.sim.world import World

log = logging.getLogger(__name__)

READY_TIMEOUT_S = 120.0
"""How long the first step waits for the window to load the scene (software OpenGL is slow)."""
BEHIND_S = 0.25
"""When the window lags the simulated clock by more than this (planning, a loaded machine),
pacing restarts from now instead of rushing to catch up."""


class WindowError(RuntimeError):
    """The window cannot open: one line naming the fix."""


class GuiViewer:
    def __init__(self, world: World) -> None:
        if not os.environ.get("DISPLAY"):
            raise WindowError("--gui needs an X display: set DISPLAY, or run under xvfb-run")
        s = world.cfg.gui
        self.world = world
        self.dt = world.cfg.sim.time_step_s
        self.every = max(1, round(1.0 / (max(s.fps, 1e-3) * self.dt)))
        """Physics steps between window updates."""
        self.pace = s.pace
        self.updates = 0
        self._clock: tuple[float, int] | None = None
        """(wall time, step count) that pacing measures from."""
        self._proc = _start_window()
        assert self._proc.stdin is not None
        self._fd = self._proc.stdin.fileno()
        os.set_blocking(self._fd, False)
        self._pending = bytearray()
        """Bytes the window has not taken yet."""
        self._closed = False
        self._send(("settings", s))
        for entry, x, y, yaw, body in world.placed():
            self.add(entry, x, y, yaw, body)
        world.watchers.append(self.tick)

    # --- the world's View protocol ---

    def add(self, entry: Entry, x: float, y: float, yaw: float, source_body: int) -> None:
        self._send(("add", entry, x, y, yaw, source_body))

    def remove(self, source_body: int) -> None:
        self._send(("remove", source_body))

    def close(self) -> None:
        if self._closed:
            return
        self._send(("quit",))
        self._closed = True
        deadline = time.monotonic() + 10
        while self._pending and time.monotonic() < deadline and self._proc.poll() is None:
            time.sleep(0.02)
            self._flush()
        try:
            assert self._proc.stdin is not None
            self._proc.stdin.close()
            self._proc.wait(timeout=10)
        except (OSError, subprocess.TimeoutExpired):
            self._proc.terminate()
            self._proc.wait(timeout=5)

    # --- per physics step ---

    def tick(self, steps: int) -> None:
        if steps % self.every or self._closed:
            return
        if self.updates == 0:
            self._wait_ready()
        if self._proc.poll() is not None:
            log.warning("the PyBullet window was closed; carrying on without it")
            self._closed = True
            return
        self._send(("pose", self.world.state(), self.world.caption))
        self.updates += 1
        self._wait(steps)

    def _send(self, msg: tuple[Any, ...]) -> None:
        if self._closed:
            return
        if msg[0] == "pose" and self._pending:
            self._flush()
            if self._pending:
                return  # the window is behind: it gets the newest pose once it catches up
        self._pending += frame(msg)
        self._flush()

    def _flush(self) -> None:
        try:
            while self._pending:
                n = os.write(self._fd, self._pending)
                del self._pending[:n]
        except BlockingIOError:
            pass
        except OSError:  # the window is gone: tick() notices
            self._pending.clear()

    def _wait_ready(self) -> None:
        """Wait until the window shows the robot and every object added so far."""
        self._send(("ping",))
        out = self._proc.stdout
        assert out is not None
        deadline = time.monotonic() + READY_TIMEOUT_S
        while time.monotonic() < deadline and self._proc.poll() is None:
            self._flush()
            if select.select([out], [], [], 0.1)[0]:
                if out.readline().strip() == b"ready":
                    return
                break
        self.close()
        raise WindowError(
            "PyBullet could not open its window (is the X display working? --debug shows "
            "the window's log); run without --gui"
        )

    def _wait(self, steps: int) -> None:
        if self.pace <= 0:
            return
        now = time.perf_counter()
        if self._clock is None:
            self._clock = (now, steps)
            return
        wall0, steps0 = self._clock
        due = wall0 + (steps - steps0) * self.dt / self.pace
        if due > now:
            time.sleep(due - now)
        elif now - due > BEHIND_S:
            self._clock = (now, steps)


def _start_window() -> subprocess.Popen[bytes]:
    """`python -m pfea_cli.sim.window` importing this very pfea_cli (a checkout or the wheel)."""
    root = str(Path(pfea_cli.__file__).resolve().parents[1])
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(filter(None, [root, os.environ.get("PYTHONPATH")])),
    }
    # Mesa's software renderer starts a thread per core: one keeps it from crowding the physics.
    env.setdefault("LP_NUM_THREADS", "1")
    chatty = log.isEnabledFor(logging.DEBUG)
    return subprocess.Popen(
        [sys.executable, "-m", "pfea_cli.sim.window"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=None if chatty else subprocess.DEVNULL,
        env=env,
    )
