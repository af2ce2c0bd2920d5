"""`pfea teach NAME`: learn an object from one look; `--list`, `--forget NAME`."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Annotated, Any

import typer

from pfea_cli import config as config_mod
from pfea_cli.cli import common as cli_common
from pfea_cli.cli.common import UserError, console, default, plain

Name = Annotated[
    str | None, typer.Argument(help='what it is called, e.g. "stapler" or "my blue mug"')
]
Frames = Annotated[
    str | None,
    typer.Option(
        "--frames",
        help="read the latest frame published in DIR (a camera process, "
        "`pfea jaka-emulator --frames DIR`)",
    ),  # fmt: skip
]
Recorded = Annotated[
    str | None, typer.Option("--recorded", help="read a recorded frame from DIR (rgb_NNNN.png ...)")
]
Index = Annotated[int, typer.Option("--index", help="--recorded: which frame")]
Calibration = Annotated[
    str | None,
    typer.Option(
        "--calibration", help=f"camera extrinsics JSON ({default('camera', 'extrinsics_file')})"
    ),
]
At = Annotated[
    str | None,
    typer.Option("--at", help="X,Y (world metres): the object to learn when others are in view"),
]
Category = Annotated[
    str, typer.Option("--category", help="category of a name the catalog does not know")
]
ListFlag = Annotated[bool, typer.Option("--list", help="list the taught objects")]
Forget = Annotated[str | None, typer.Option("--forget", help="forget the taught object NAME")]


def _at(text: str | None) -> tuple[float, float] | None:
    if text is None:
        return None
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise UserError(
            f"--at wants X,Y in metres like 0.5,0.1, not '{text}'", usage=True
        ) from None
    return x, y


@contextmanager
def _source(cfg: config_mod.Config, frames: str | None, recorded: str | None, index: int
            ) -> Iterator[tuple[Callable[[], Any], Any]]:  # fmt: skip
    """(read, intrinsics) of the chosen camera: a frames directory, a recording or a RealSense."""
    from pfea_cli.perception.live_frames import LatestFrames
    from pfea_cli.perception.realsense import RealSenseCamera, RecordedFrames

    if frames:
        live = LatestFrames(frames)
        yield live.read, live.intrinsics
    elif recorded:
        frame = RecordedFrames(recorded).load(index)
        yield (lambda: frame), frame.intrinsics
    else:
        cam = RealSenseCamera.from_settings(cfg.camera)
        cam.start()
        try:
            yield cam.read, cam.intrinsics
        finally:
            cam.stop()


def _learn(cfg: config_mod.Config, name: str, frames: str | None, recorded: str | None,
           index: int, at: tuple[float, float] | None, category: str) -> str:  # fmt: skip
    from pfea_cli.perception.camera import CameraModel
    from pfea_cli.perception.tabletop_seg import TabletopSegmenter
    from pfea_cli.perception.teach import reply, teach_detector
    from pfea_cli.rigs.real_rig import calibrated_pose

    pose = calibrated_pose(cfg)
    with _source(cfg, frames, recorded, index) as (read, intrinsics):
        camera = CameraModel(intrinsics, pose, cfg.camera.near_m, cfg.camera.far_m)
        detector = TabletopSegmenter(read, camera, cfg.perception)
        return reply(teach_detector(detector, name, category, at))


def teach(
    name: Name = None,
    frames: Frames = None,
    recorded: Recorded = None,
    index: Index = 0,
    calibration: Calibration = None,
    at: At = None,
    category: Category = "",
    list_: ListFlag = False,
    forget: Forget = None,
) -> None:
    """Learn an object from one look: put it alone in front of the camera and name it; pfea
    measures it (size, outline, colours, keypoints) and recognises it from then on."""
    from pfea_cli.perception.realsense import CameraError
    from pfea_cli.perception.taught import TeachError, UserCatalog
    from pfea_cli.perception.teach import catalog_name, describe_taught
    from pfea_cli.rigs.real_rig import RigError

    cfg = cli_common.load_config()
    if calibration:
        cfg = config_mod.replace(cfg, "camera", extrinsics_file=calibration)
    user = UserCatalog.at(cfg.perception.user_catalog)
    with cli_common.user_errors(TeachError, CameraError, RigError, FileNotFoundError):
        if list_:
            taught = user.load()
            if not taught:
                console.print(f"No taught objects in {plain(str(user.path))}.")
            for t in taught.values():
                console.print(plain(describe_taught(t)), highlight=False)
            return
        if forget:
            gone = catalog_name(forget)[0]
            if not user.forget(gone):
                raise TeachError(
                    f"no taught object '{gone}' in {user.path}; see `pfea teach --list`"
                )
            console.print(f"Forgot the {plain(gone.replace('_', ' '))}.")
            return
        if not name:
            raise UserError("name the object, e.g. `pfea teach stapler` (or --list, --forget NAME)",
                            usage=True)  # fmt: skip
        said = _learn(cfg, name, frames, recorded, index, _at(at), category)
    console.print(plain(said), highlight=False)
    console.print(f"[dim]stored in {plain(str(user.path))}[/dim]")
