"""`pfea run`: one instruction, one scene, the full PFEA loop, offline by default."""

from __future__ import annotations

import json

import typer

from pfea_cli import cli_common
from pfea_cli.cli_common import UserError, console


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
    ) -> None:
        """Carry out INSTRUCTION in a simulated scene; exit 0 when the goal holds, 1 when not."""
        from pfea_cli import config as config_mod
        from pfea_cli.agent.session import AgentSession, SessionError
        from pfea_cli.sim.scenes import SceneError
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
                console.print(f"[cyan]pfea[/cyan] {line}", highlight=False)

        try:
            session = AgentSession(
                cfg, scene, seed, task=the_task, brain=brain or None, gui=gui, report=report
            )
        except (SessionError, SceneError) as exc:
            raise UserError(str(exc), usage=True) from None
        with session:
            if not as_json:
                console.print(
                    f"[bold]scene {scene}[/bold] (seed {seed}), brain [bold]{session.brain.name}[/bold]: "  # noqa: E501
                    f"{instruction}",
                    highlight=False,
                )
            result = session.run(instruction)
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
