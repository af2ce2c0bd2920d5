"""The PyBullet window's own process (`python -m pfea_cli.sim.window`, started by sim/viewer.py).

It reads pickled messages on stdin — ('add', entry, x, y, yaw, body), ('remove', body),
('pose', State, caption), ('ping',), ('quit',) — and shows them in a GUI mirror
(sim/mirror.py), applying only the newest pose when several are waiting. It answers a ping with
the line 'ready' on stdout once everything sent before it is loaded.
"""

from __future__ import annotations

import os
import pickle
import struct
import sys
import time
from contextlib import nullcontext
from typing import Any

from pfea_cli.config_sim import GuiSettings

CAPTION_CHARS = 110
"""Longer captions are cut (the window shows one line)."""
WINDOW_FOV_DEG = 90.0
"""The PyBullet window's vertical field of view."""


def frame(msg: tuple[Any, ...]) -> bytes:
    """A message as the window reads it: its length, then its pickle."""
    data = pickle.dumps(msg, protocol=pickle.HIGHEST_PROTOCOL)
    return struct.pack(">I", len(data)) + data


class Inbox:
    """Messages from a pipe read without blocking: the window looks for new ones at its own
    pace (a reader blocked on the pipe would be woken, and the physics preempted, per message)."""

    def __init__(self, fd: int) -> None:
        self.fd = fd
        os.set_blocking(fd, False)
        self._buf = bytearray()
        self.ended = False

    def take(self) -> list[tuple[Any, ...]]:
        """Every complete message waiting now."""
        try:
            while chunk := os.read(self.fd, 1 << 16):
                self._buf += chunk
            self.ended = True  # b'': the viewer closed the pipe
        except BlockingIOError:
            pass
        out = []
        while len(self._buf) >= 4:
            (size,) = struct.unpack(">I", self._buf[:4])
            if len(self._buf) < 4 + size:
                break
            out.append(pickle.loads(bytes(self._buf[4 : 4 + size])))  # noqa: S301 - our parent
            del self._buf[: 4 + size]
        return out


def main() -> None:
    ready_out = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)  # pybullet's banner and the window's chatter stay off the ready line
    import pybullet as p

    from pfea_cli.sim.mirror import Mirror

    inbox = Inbox(sys.stdin.fileno())
    while not (first := inbox.take()) and not inbox.ended:
        time.sleep(0.01)
    if not first or first[0][0] != "settings":
        raise SystemExit("pfea_cli.sim.window: the first message must be the settings")
    s: GuiSettings = first[0][1]
    mirror = Mirror(p.GUI, f"--width={s.width} --height={s.height}")
    for flag in (
        p.COV_ENABLE_GUI,
        p.COV_ENABLE_RGB_BUFFER_PREVIEW,
        p.COV_ENABLE_DEPTH_BUFFER_PREVIEW,
        p.COV_ENABLE_SEGMENTATION_MARK_PREVIEW,
    ):
        p.configureDebugVisualizer(flag, int(s.panels), physicsClientId=mirror.cid)
    p.resetDebugVisualizerCamera(
        s.distance_m, s.yaw_deg, s.pitch_deg, list(s.target), physicsClientId=mirror.cid
    )
    lowest_priority()
    serve(mirror, Caption(mirror.cid, s), inbox, ready_out, first[1:], 1.0 / max(s.fps, 1.0))


def lowest_priority() -> None:
    """PyBullet's window keeps two threads spinning even when nothing changes: at the lowest
    priority they take only CPU time the physics leaves (without this, DIRECT steps ran 3x
    slower on a loaded 2-core machine with the window open). Set per thread, once loaded."""
    for task in os.listdir("/proc/self/task") if os.path.isdir("/proc/self/task") else []:
        try:
            os.setpriority(os.PRIO_PROCESS, int(task), 19)
        except OSError:
            pass
    try:
        os.setpriority(os.PRIO_PROCESS, 0, 19)
    except OSError:
        pass


def serve(
    mirror: Any, caption: Caption, inbox: Inbox, out: Any, msgs: list[Any], period_s: float
) -> None:
    """Apply messages until 'quit' or the window closes, looking for new ones every `period_s`;
    answer 'ping' with 'ready' (everything sent before it is loaded)."""
    import pybullet as p

    while p.isConnected(mirror.cid):
        msgs += inbox.take()
        if inbox.ended and not msgs:
            msgs = [("quit",)]
        if any(m[0] == "quit" for m in msgs):
            mirror.close()
            return
        pose = None
        with mirror.loading() if any(m[0] == "add" for m in msgs) else nullcontext():
            for msg in msgs:
                if msg[0] == "add":
                    mirror.add(*msg[1:])
                elif msg[0] == "remove":
                    mirror.remove(msg[1])
                elif msg[0] == "pose":
                    pose = msg
        if any(m[0] == "ping" for m in msgs):
            out.write("ready\n")
            out.flush()
        msgs = []
        if pose is not None:
            mirror.pose(pose[1])
            caption.show(pose[2])
        time.sleep(period_s)


class Caption:
    """One line of text near the window's top-left corner, replaced when it changes."""

    def __init__(self, cid: int, settings: GuiSettings) -> None:
        self.cid = cid
        self.shown = ""
        self._id = -1
        self._at = caption_position(settings)

    def show(self, text: str) -> None:
        import pybullet as p

        if text == self.shown:
            return
        self.shown = text
        line = text if len(text) <= CAPTION_CHARS else text[: CAPTION_CHARS - 3] + "..."
        self._id = p.addUserDebugText(
            line,
            self._at,
            textColorRGB=(0.05, 0.05, 0.05),
            textSize=1.3,
            replaceItemUniqueId=self._id,
            physicsClientId=self.cid,
        )


def caption_position(s: GuiSettings) -> list[float]:
    """A world point that the window shows near its top-left corner, at the target's depth."""
    import numpy as np
    import pybullet as p

    # The window reports its camera only after drawing a frame: compute its matrices here.
    view = p.computeViewMatrixFromYawPitchRoll(
        list(s.target), s.distance_m, s.yaw_deg, s.pitch_deg, 0.0, 2
    )
    proj = p.computeProjectionMatrixFOV(WINDOW_FOV_DEG, s.width / s.height, 0.01, 1000.0)
    to_clip = np.array(proj).reshape(4, 4).T @ np.array(view).reshape(4, 4).T
    clip = to_clip @ np.array([*s.target, 1.0])
    point = np.linalg.inv(to_clip) @ np.array([-0.95, 0.9, clip[2] / clip[3], 1.0])
    return [float(v) for v in point[:3] / point[3]]


if __name__ == "__main__":
    main()
