"""`pfea run`: one instruction, one scene, the full PFEA loop, offline by default."""

from __future__ import annotations

import json
import sys

import typer
from rich.markup import escape

from pfea_cli.cli import common as cli_common
from pfea_cli.cli.common import UserError, console
from pfea_cli.sim.banner import quiet_stdout


def register(app: typer.Typer) -> None:
    @app.command()
    def run(
        instruction: str = typer.Argument(
            ..., help='what to do, e.g. "Place all the fruits into the red plate"'
        ),
        scene: int = typer.Option(5, "--scene", help="scene id (see `pfea scenes`)"),
        seed: int = typer.Option(0, "--seed", help="layout seed"),
        brain: str = typer.Option("", "--brain", help="rules | openai (default: [agent] brain)"),
        task: str = typer.Option(
            "", "--task", help="paper task id whose goal decides success (see `pfea tasks`)"
        ),
        perception: str = typer.Option(
            "", "--perception", help="detector engine (default: [perception] engine)"
        ),
        gui: bool = typer.Option(False, "--gui", help="open the PyBullet window"),
        as_json: bool = typer.Option(False, "--json", help="print one JSON object instead of text"),
        yes: bool = typer.Option(False, "--yes", help="accept the first reading; do not ask"),
        arm: str = typer.Option("", "--arm", help="sim | jaka (default: [arm] kind)"),
        host: str = typer.Option("", "--host", help="JAKA controller IP (default: [jaka] host)"),
        port: int = typer.Option(0, "--port", help="JAKA command port (default: [jaka])"),
        frames: str = typer.Option(
            "", "--frames", help="real arm: read the camera's latest frames from DIR"
        ),
        calibration: str = typer.Option(
            "", "--calibration", help="real arm: extrinsics JSON (default: [camera])"
        ),
        dry_run: bool = typer.Option(
            False,
            "--dry-run",
            help="real arm: rehearse in the simulator first (always on with [arm] require_dry_run)",
        ),
    ) -> None:
        """Carry out INSTRUCTION in a simulated scene; exit 0 when the goal holds, 1 when not."""
        from pfea_cli import config as config_mod

        with quiet_stdout():
            from pfea_cli.rigs.open import OpenError, open_session, rehearses
            from pfea_cli.sim.tasks import TaskError, get_task

        cfg = cli_common.load_config()
        if perception:
            cfg = config_mod.replace(cfg, "perception", engine=perception)
        try:
            the_task = get_task(task) if task else None
        except TaskError as exc:
            raise UserError(str(exc), usage=True) from None
        if the_task is not None:
            scene = the_task.scene

        def report(line: str) -> None:
            if not as_json:
                console.print(f"[cyan]pfea[/cyan] {escape(line)}", highlight=False)

        arm = arm or cfg.arm.kind
        cfg = config_mod.replace(cfg, "arm", kind=arm)
        if arm == "jaka":
            cfg = config_mod.replace(
                cfg, "jaka", host=host or cfg.jaka.host, command_port=port or cfg.jaka.command_port
            )
            if calibration:
                cfg = config_mod.replace(cfg, "camera", extrinsics_file=calibration)
        elif arm != "sim":
            raise UserError(f"unknown arm '{arm}'; use --arm sim or jaka", True)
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
                report=report,
            )
        except OpenError as exc:
            raise UserError(str(exc), usage=arm == "sim") from None
        with session:
            if not as_json:
                where = f"scene {scene} (seed {seed})"
                if arm == "jaka":
                    where = f"JAKA at {cfg.jaka.host}:{cfg.jaka.command_port}" + (
                        ", dry run first" if rehearse else ""
                    )
                console.print(
                    f"[bold]{where}[/bold], brain [bold]{session.brain.name}[/bold]: {instruction}",
                    highlight=False,
                )
            result = session.run(instruction, ask=_asker(yes, as_json))
            problems = session.true_goal_problems(instruction)
        truth_ok = problems is None or not problems
        ok = result.success and truth_ok
        if as_json:
            out = result.to_json()
            out["scene"], out["seed"] = scene, seed
            out["true_goal"] = (
                None if problems is None else {"holds": not problems, "problems": problems}
            )
            out["exit_success"] = ok
            typer.echo(json.dumps(out))
        else:
            if problems:
                console.print(
                    f"[yellow]simulator truth disagrees:[/yellow] {'; '.join(problems)}",
                    highlight=False,
                )
            status = "[green]success[/green]" if ok else "[red]not done[/red]"
            ms = ", ".join(f"{k} {v / 1000:.1f}s" for k, v in result.timings_ms.items())
            console.print(
                f"{status} after {len(result.attempts)} attempt(s) ({ms})", highlight=False
            )
        raise typer.Exit(0 if ok else 1)


def _asker(yes: bool, as_json: bool):
    """How `pfea run` answers pfea's questions: --yes, the terminal, or nobody (cancel)."""
    if yes:

        def accept(question: str) -> str:
            if not as_json:
                console.print(f"[cyan]pfea[/cyan] {escape(question)} [dim]yes (--yes)[/dim]")
            return "yes"

        return accept
    if as_json or not sys.stdin.isatty():
        return None
    return lambda question: console.input(f"[cyan]pfea[/cyan] {escape(question)} ").strip() or None
