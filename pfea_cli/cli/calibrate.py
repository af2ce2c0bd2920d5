"""`pfea calibrate`: hand-eye calibration of the fixed camera (eye-to-hand), sim or real."""

from __future__ import annotations

from typing import Annotated

import typer

from pfea_cli.cli import common as cli_common
from pfea_cli.cli.common import UserError, console, plain

TOLERANCE_MM = 5.0
TOLERANCE_DEG = 1.0


def calibrate(
    sim: Annotated[
        bool,
        typer.Option(
            "--sim", help="in the simulator: board rendered on the gripper, true pose known"
        ),
    ] = False,
    n_poses: Annotated[int, typer.Option("--poses", help="tilted arm poses to visit")] = 16,
    out: Annotated[
        str, typer.Option("--out", help="where to write the extrinsics JSON")
    ] = "extrinsics.json",
    yes: Annotated[bool, typer.Option("--yes", help="real arm: do not ask before moving")] = False,
) -> None:
    """Move the arm through tilted poses holding a ChArUco board, solve the camera's pose,
    save it for [camera] extrinsics_file."""
    from pfea_cli.perception.handeye import BoardSpec, CalibrationError, save_extrinsics
    from pfea_cli.rigs import calibrate as cal

    cfg = cli_common.load_config()
    spec = BoardSpec()
    targets = cal.poses(n_poses)
    error: tuple[float, float] | None = None
    if sim:
        from pfea_cli.sim.board import HeldBoard
        from pfea_cli.sim.world import World

        with World(cfg, gui=False) as world:
            board = HeldBoard(world, spec)
            try:
                run = cal.collect(world.arm, board.capture, world.camera.intrinsics, spec, targets)
            except CalibrationError as exc:
                raise UserError(str(exc)) from None
            error = cal.pose_error(run.result.transform, world.camera.cam_to_world)
    else:
        run = _calibrate_real(cfg, spec, targets, yes)
    save_extrinsics(out, run.result)
    r = run.result
    console.print(
        f"board seen in {run.detected} of {run.tried} poses; consistency "
        f"{r.translation_error_mm:.2f} mm / {r.rotation_error_deg:.3f} deg; wrote {plain(out)}",
        highlight=False,
    )
    if error is not None:
        err_mm, err_deg = error
        ok = err_mm <= TOLERANCE_MM and err_deg <= TOLERANCE_DEG
        console.print(
            f"vs the sim camera's true pose: {err_mm:.2f} mm, {err_deg:.3f} deg "
            f"(tolerance {TOLERANCE_MM:g} mm / {TOLERANCE_DEG:g} deg): "
            + ("[green]within[/green]" if ok else "[red]outside[/red]"),
            highlight=False,
        )
        raise typer.Exit(0 if ok else 1)
    console.print(plain(f'use it: [camera] extrinsics_file = "{out}"'), highlight=False)


def _calibrate_real(cfg, spec, targets, yes: bool):
    from pfea_cli.perception.handeye import CalibrationError
    from pfea_cli.perception.realsense import CameraError, RealSenseCamera
    from pfea_cli.rigs import calibrate as cal
    from pfea_cli.robots.arm import ArmError
    from pfea_cli.robots.jaka import JakaArm

    if not yes and not typer.confirm(
        f"The JAKA arm at {cfg.jaka.host} will move through {len(targets)} tilted poses with the "
        "ChArUco board clamped in the gripper, facing the camera. Clear the table. Go on?"
    ):
        raise typer.Exit(1)
    camera = RealSenseCamera.from_settings(cfg.camera)
    try:
        camera.start()
        with JakaArm(cfg.arm, cfg.jaka) as arm:
            return cal.collect(arm, lambda: camera.read().rgb, camera.intrinsics, spec, targets)
    except (CameraError, ArmError, CalibrationError) as exc:
        raise UserError(str(exc)) from None
    finally:
        camera.stop()
