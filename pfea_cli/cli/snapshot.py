"""`pfea snapshot`: the scene camera's image with the perception engine's detections drawn."""

from __future__ import annotations

from typing import Annotated

import typer

from pfea_cli import config as config_mod
from pfea_cli.cli import common as cli_common
from pfea_cli.cli.common import SeedOption, UserError, console, default, plain
from pfea_cli.sim.banner import quiet_stdout

Scene = Annotated[int, typer.Option("--scene", help="scene id (see `pfea scenes`)")]
Perception = Annotated[
    str | None,
    typer.Option("--perception", help=f"detector engine ({default('perception', 'engine')})"),
]
Instruction = Annotated[
    str | None,
    typer.Option("--instruction", help="also show what this instruction's phrases ground to"),
]
Out = Annotated[str, typer.Option("--out", help="PNG file to write")]


def snapshot(
    scene: Scene = 5,
    seed: SeedOption = 0,
    perception: Perception = None,
    instruction: Instruction = None,
    out: Out = "snapshot.png",
) -> None:
    """Draw each detected object's box, label, colour and 3D position on the camera image."""
    import cv2

    with quiet_stdout():
        from pfea_cli.perception.engines import EngineError
        from pfea_cli.rigs.sim_rig import PerceptionError
        from pfea_cli.rigs.snapshot import take_snapshot
        from pfea_cli.sim.scenes import SceneError

    cfg = cli_common.load_config()
    if perception:
        cfg = config_mod.replace(cfg, "perception", engine=perception)
    try:
        snap = take_snapshot(cfg, scene, seed, instruction)
    except (PerceptionError, SceneError) as exc:
        raise UserError(str(exc), usage=True) from None
    except EngineError as exc:
        raise UserError(str(exc)) from None
    if not cv2.imwrite(out, cv2.cvtColor(snap.image, cv2.COLOR_RGB2BGR)):
        raise UserError(f"could not write {out}; name a .png file in a folder that exists")
    for box in snap.boxes:
        view = snap.observation.find(box.name)
        pos = "" if view is None else " at ({:+.2f}, {:+.2f}, {:+.2f}) m".format(*view.position)
        role = f" ({box.role})" if box.role else ""
        console.print(plain(f"{box.label}{pos}, pixels {box.box}{role}"), highlight=False)
    for line in snap.lines[1:]:
        console.print(plain(line), highlight=False)
    console.print(f"{plain(snap.lines[0])}; wrote {plain(out)}", highlight=False)
