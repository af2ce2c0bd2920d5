"""`pfea run`: one instruction, one scene, the full PFEA loop, offline by default."""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Annotated, Any

import typer

from pfea_cli import config as config_mod
from pfea_cli.agent.brain import clip
from pfea_cli.cli import common as cli_common
from pfea_cli.cli.common import GuiFlag, SeedOption, UserError, console, default, plain
from pfea_cli.sim.banner import quiet_stdout

Text = str | None
Instruction = Annotated[
    str, typer.Argument(help='what to do, e.g. "Place all the fruits into the red plate"')
]
Scene = Annotated[int, typer.Option("--scene", help="scene id (see `pfea scenes`)")]
Brain = Annotated[
    Text, typer.Option("--brain", help=f"rules | openai ({default('agent', 'brain')})")
]
Task = Annotated[
    Text, typer.Option("--task", help="paper task id whose goal decides success (see `pfea tasks`)")
]
Perception = Annotated[
    Text,
    typer.Option("--perception", help=f"detector engine ({default('perception', 'engine')})"),
]
Json = Annotated[bool, typer.Option("--json", help="print one JSON object instead of text")]
Yes = Annotated[bool, typer.Option("--yes", help="accept the first reading; do not ask")]
Arm = Annotated[Text, typer.Option("--arm", help=f"sim | jaka ({default('arm', 'kind')})")]
Host = Annotated[
    Text, typer.Option("--host", help=f"JAKA controller IP ({default('jaka', 'host')})")
]
Port = Annotated[
    int | None,
    typer.Option("--port", help=f"JAKA command port ({default('jaka', 'command_port')})"),
]
Frames = Annotated[
    Text, typer.Option("--frames", help="real arm: read the camera's latest frames from DIR")
]
Calibration = Annotated[
    Text,
    typer.Option(
        "--calibration",
        help=f"real arm: extrinsics JSON ({default('camera', 'extrinsics_file')})",
    ),
]
Record = Annotated[
    Text,
    typer.Option(
        "--record",
        help="write a video of the episode to FILE (.mp4, .webm, .avi or .gif; views and rate "
        f"from [record]: {default('record', 'view')})",
    ),
]
DryRun = Annotated[
    bool,
    typer.Option(
        "--dry-run",
        help="real arm: rehearse in the simulator first (always on with "
        f"[arm] require_dry_run; {default('arm', 'require_dry_run')})",
    ),
]


def run(
    instruction: Instruction,
    scene: Scene = 5,
    seed: SeedOption = 0,
    brain: Brain = None,
    task: Task = None,
    perception: Perception = None,
    gui: GuiFlag = False,
    as_json: Json = False,
    yes: Yes = False,
    arm: Arm = None,
    host: Host = None,
    port: Port = None,
    frames: Frames = None,
    calibration: Calibration = None,
    dry_run: DryRun = False,
    record: Record = None,
) -> None:
    """Carry out INSTRUCTION in a simulated scene; exit 0 when the goal holds, 1 when not."""
    with quiet_stdout():
        from pfea_cli.rigs.open import OpenError, open_session, rehearses
        from pfea_cli.sim.tasks import TaskError, get_task

    cfg = cli_common.load_config()
    try:
        the_task = get_task(task) if task else None
    except TaskError as exc:
        raise UserError(str(exc), usage=True) from None
    if the_task is not None:
        scene = the_task.scene
    cfg = _run_config(cfg, perception, arm, host, port, calibration)
    rehearse = rehearses(cfg, dry_run)
    try:
        session = open_session(
            cfg,
            scene,
            seed,
            task=the_task,
            brain=brain or None,
            frames=frames or None,
            gui=gui,
            dry_run=dry_run,
            report=_reporter(as_json),
        )
    except OpenError as exc:
        raise UserError(str(exc), usage=cfg.arm.kind == "sim") from None
    with session:
        recorder = _start_recording(session, record)
        if not as_json:
            _print_header(_where(cfg, scene, seed, rehearse), session.brain.name, instruction)
        result = _run_recorded(session, instruction, _asker(yes, as_json), recorder, as_json)
        problems = session.true_goal_problems(instruction)
        if gui and not as_json and console.is_terminal and sys.stdin.isatty():
            typer.prompt("press Enter to close the window", default="", show_default=False)
    ok = result.success and not problems
    if as_json:
        _print_json(result, scene, seed, problems, ok)
    else:
        _print_text(result, problems, ok)
    raise typer.Exit(0 if ok else 1)


def _start_recording(session: Any, path: str | None) -> Any:
    """The session's recorder for `--record PATH` (None without it); its errors are one line."""
    if not path:
        return None
    from pfea_cli.rigs.session import SessionError

    try:
        return session.record(path)
    except SessionError as exc:
        raise UserError(str(exc), usage=True) from None


def _run_recorded(session: Any, instruction: str, ask: Any, recorder: Any, as_json: bool) -> Any:
    """session.run, and the video written afterwards (also when the run fails)."""
    try:
        return session.run(instruction, ask=ask)
    finally:
        if recorder is not None:
            video = recorder.save()
            if not as_json:
                console.print(
                    f"video: {plain(str(video))} ({recorder.frames} frames)", highlight=False
                )


def _run_config(
    cfg: config_mod.Config,
    perception: str | None,
    arm: str | None,
    host: str | None,
    port: int | None,
    calibration: str | None,
) -> config_mod.Config:
    """The config with `pfea run`'s flags applied; an unknown arm is a usage error."""
    if perception:
        cfg = config_mod.replace(cfg, "perception", engine=perception)
    kind = arm or cfg.arm.kind
    cfg = config_mod.replace(cfg, "arm", kind=kind)
    if kind == "jaka":
        cfg = config_mod.replace(
            cfg, "jaka", host=host or cfg.jaka.host, command_port=port or cfg.jaka.command_port
        )
        if calibration:
            cfg = config_mod.replace(cfg, "camera", extrinsics_file=calibration)
    elif kind != "sim":
        raise UserError(f"unknown arm '{kind}'; use --arm sim or jaka", True)
    return cfg


def _where(cfg: config_mod.Config, scene: int, seed: int, rehearse: bool) -> str:
    if cfg.arm.kind != "jaka":
        return f"scene {scene} (seed {seed})"
    first = ", dry run first" if rehearse else ""
    return f"JAKA at {cfg.jaka.host}:{cfg.jaka.command_port}{first}"


def _print_header(where: str, brain: str, instruction: str) -> None:
    console.print(
        f"[bold]{plain(where)}[/bold], brain [bold]{plain(brain)}[/bold]: "
        f"{plain(clip(instruction))}",
        highlight=False,
    )


def _reporter(as_json: bool) -> Callable[[str], None]:
    def report(line: str) -> None:
        if not as_json:
            console.print(f"[cyan]pfea[/cyan] {plain(line)}", highlight=False)

    return report


def _print_json(result: Any, scene: int, seed: int, problems: list[str] | None, ok: bool) -> None:
    out = result.to_json()
    out["scene"], out["seed"] = scene, seed
    out["true_goal"] = None if problems is None else {"holds": not problems, "problems": problems}
    out["exit_success"] = ok
    typer.echo(cli_common.strict_json(out))


def _print_text(result: Any, problems: list[str] | None, ok: bool) -> None:
    if problems:
        console.print(
            f"[yellow]simulator truth disagrees:[/yellow] {plain('; '.join(problems))}",
            highlight=False,
        )
    status = "[green]success[/green]" if ok else "[red]not done[/red]"
    ms = ", ".join(f"{k} {v / 1000:.1f}s" for k, v in result.timings_ms.items())
    console.print(f"{status} after {len(result.attempts)} attempt(s) ({ms})", highlight=False)


def _asker(yes: bool, as_json: bool) -> Callable[[str], str | None] | None:
    """How `pfea run` answers pfea's questions: --yes, the terminal, or nobody (cancel)."""
    if yes:

        def accept(question: str) -> str:
            if not as_json:
                console.print(f"[cyan]pfea[/cyan] {plain(question)} [dim]yes (--yes)[/dim]")
            return "yes"

        return accept
    if as_json or not sys.stdin.isatty():
        return None
    return lambda question: console.input(f"[cyan]pfea[/cyan] {plain(question)} ").strip() or None
