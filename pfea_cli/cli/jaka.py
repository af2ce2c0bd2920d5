"""`pfea jaka-emulator`: a loopback JAKA controller to try the real-arm path without an arm."""

from __future__ import annotations

from typing import Annotated, Any

import typer

from pfea_cli import config as config_mod
from pfea_cli.cli import common as cli_common
from pfea_cli.cli.common import default, plain
from pfea_cli.emulator.jaka_emulator import LOOPBACK, JakaEmulator

console = cli_common.console

Host = Annotated[
    str | None, typer.Option("--host", help=f"loopback address to listen on (default: {LOOPBACK})")
]
Port = Annotated[
    int | None,
    typer.Option("--port", help=f"command port ({default('jaka', 'command_port')})"),
]
StatePort = Annotated[
    int | None,
    typer.Option("--state-port", help=f"state stream port ({default('jaka', 'state_port')})"),
]
Duration = Annotated[float, typer.Option("--duration", help="stop after SECONDS (0: Ctrl-C)")]
SpeedScale = Annotated[
    float, typer.Option("--speed-scale", help="run moves this many times faster than commanded")
]
SplitReplies = Annotated[
    int, typer.Option("--split-replies", help="send replies in chunks of N bytes (framing test)")
]
MergeReplies = Annotated[
    bool, typer.Option("--merge-replies", help="resend the previous reply with each reply")
]
Scene = Annotated[
    int,
    typer.Option("--scene", help="drive the simulated arm in this scene (0: a kinematic arm only)"),
]
Seed = Annotated[int, typer.Option("--seed", help="layout seed of --scene")]
Frames = Annotated[
    str | None,
    typer.Option("--frames", help="publish the sim camera's frames to DIR after every move"),
]


def jaka_emulator(
    host: Host = None,
    port: Port = None,
    state_port: StatePort = None,
    duration: Duration = 0.0,
    speed_scale: SpeedScale = 1.0,
    split_replies: SplitReplies = 0,
    merge_replies: MergeReplies = False,
    scene: Scene = 0,
    seed: Seed = 0,
    frames: Frames = None,
) -> None:
    """Serve JAKA's TCP JSON protocol over a kinematic arm (or the simulator), on loopback."""
    cfg = cli_common.load_config()
    backend = _sim_backend(cfg, scene, seed, frames) if scene else None
    try:
        emu = JakaEmulator(
            host or LOOPBACK,
            cfg.jaka.command_port if port is None else port,
            cfg.jaka.state_port if state_port is None else state_port,
            speed_scale=speed_scale,
            split_replies=split_replies,
            merge_replies=merge_replies,
            arm=backend,
        )
    except (OSError, ValueError) as exc:
        if backend is not None:
            backend.world.close()
        cli_common.fail(str(exc))
    emu.start()
    console.print(
        f"JAKA emulator listening on {plain(emu.host)}:{emu.command_port} "
        f"(state stream on {emu.state_port}); point \\[jaka] host/command_port at it. "
        "Ctrl-C stops it."
    )
    try:
        emu.wait(duration)
    except KeyboardInterrupt:
        pass
    finally:
        emu.shutdown()
        if backend is not None:
            backend.halt()
            backend.world.close()
        console.print(f"served {len(emu.requests)} commands")


def _sim_backend(cfg: config_mod.Config, scene: int, seed: int, frames: str | None) -> Any:
    """The simulated arm the emulator drives; says where its frames and true calibration are."""
    from pfea_cli.emulator.jaka_sim_backend import sim_backend
    from pfea_cli.sim.scenes import SceneError

    try:
        backend, calibration = sim_backend(cfg, scene, seed, frames or None)
    except SceneError as exc:
        cli_common.fail(str(exc), code=2)
    if calibration is not None:
        console.print(
            plain(
                f"frames in {frames}; the sim camera's true extrinsics are in {calibration} "
                f"(pfea run --arm jaka --frames {frames} --calibration {calibration})"
            ),
            highlight=False,
        )
    return backend
