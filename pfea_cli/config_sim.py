"""Settings of the simulator and of looking at it: physics, the PyBullet window (`--gui`) and
episode videos (`pfea run --record`, `pfea bench --record`). config.py composes them."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class SimSettings:
    gui: bool = False
    """Show the simulation in a PyBullet window (see [gui]); physics steps as in DIRECT mode."""
    time_step_s: float = 1.0 / 240.0
    """Physics step, seconds."""
    solver_iterations: int = 50
    settle_steps: int = 120
    """Steps to let objects come to rest after a scene is built or an object is released."""
    grasp_assist: bool = True
    """After friction closes on an object, hold it with a fixed constraint (see sim/gripper.py)."""


@dataclass(frozen=True)
class GuiSettings:
    width: int = 1280
    """PyBullet window width, pixels."""
    height: int = 800
    """PyBullet window height, pixels."""
    fps: float = 30.0
    """Window updates per simulated second (the physics itself always steps as in DIRECT mode)."""
    pace: float = 1.0
    """Simulated seconds per wall-clock second: 1 is real time, 0 as fast as the physics runs."""
    panels: bool = False
    """Show PyBullet's side panels and camera previews (the g key toggles them in the window)."""
    distance_m: float = 0.85
    """Viewing distance from `target`, metres (the window's field of view is 90 degrees high:
    at 0.85 m the table fills most of it)."""
    yaw_deg: float = 90.0
    """Viewing direction around the vertical axis, degrees: 90 looks from the user's side of
    the table towards the robot."""
    pitch_deg: float = -60.0
    """Viewing elevation, degrees (negative looks down)."""
    target: tuple[float, float, float] = (0.45, 0.0, 0.0)
    """Point the view is centred on (the middle of the placement area), metres."""


@dataclass(frozen=True)
class RecordSettings:
    fps: float = 8.0
    """Video frames per simulated second; videos play back in real time."""
    width: int = 480
    """Width of each view in the video, pixels."""
    height: int = 360
    """Height of each view in the video, pixels."""
    view: str = "both"
    """'scene' (the camera perception sees), 'oblique' (a view from the user's side of the
    table, with the arm in its own colours) or 'both' side by side."""
    hold_s: float = 1.0
    """The last frame, with the outcome, stays on screen this long."""
    format: str = "mp4"
    """Container of the bench's videos: 'mp4' (MPEG-4 part 2: VLC, mpv, most players),
    'webm' (VP8: plays in browsers), 'avi' (Motion JPEG) or 'gif'."""
    bench: str = "none"
    """What `pfea bench` records: 'none', 'failures' (a video of each failed episode, linked
    from report.md next to its replay command) or 'all'."""
