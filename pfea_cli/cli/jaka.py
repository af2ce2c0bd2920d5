"""`pfea jaka-emulator`: a loopback JAKA controller to try the real-arm path without an arm."""

from __future__ import annotations

import typer

from pfea_cli.cli import common as cli_common


def register(app: typer.Typer) -> None:
    @app.command("jaka-emulator")
    def jaka_emulator(
        host: str = typer.Option("", "--host", help="loopback address to listen on (127.0.0.1)"),
        port: int = typer.Option(-1, "--port", help="command port (default: [jaka] command_port)"),
        state_port: int = typer.Option(
            -1, "--state-port", help="state stream port (default: [jaka] state_port)"
        ),
        duration: float = typer.Option(0.0, "--duration", help="stop after SECONDS (0: Ctrl-C)"),
        speed_scale: float = typer.Option(
            1.0, "--speed-scale", help="run moves this many times faster than commanded"
        ),
        split_replies: int = typer.Option(
            0, "--split-replies", help="send replies in chunks of N bytes (framing test)"
        ),
        merge_replies: bool = typer.Option(
            False, "--merge-replies", help="resend the previous reply with each reply"
        ),
        scene: int = typer.Option(
            0, "--scene", help="drive the simulated arm in this scene (0: a kinematic arm only)"
        ),
        seed: int = typer.Option(0, "--seed", help="layout seed of --scene"),
        frames: str = typer.Option(
            "", "--frames", help="publish the sim camera's frames to DIR after every move"
        ),
    ) -> None:
        """Serve JAKA's TCP JSON protocol over a kinematic arm (or the simulator), on loopback."""
        from pfea_cli.emulator.jaka_emulator import LOOPBACK, JakaEmulator

        cfg = cli_common.load_config()
        backend = None
        if scene:
            from pfea_cli.emulator.jaka_sim_backend import sim_backend
            from pfea_cli.sim.scenes import SceneError

            try:
                backend, calibration = sim_backend(cfg, scene, seed, frames or None)
            except SceneError as exc:
                cli_common.fail(str(exc), code=2)
                return
            if calibration is not None:
                cli_common.console.print(
                    f"frames in {frames}; the sim camera's true extrinsics are in {calibration} "
                    f"(pfea run --arm jaka --frames {frames} --calibration {calibration})",
                    highlight=False,
                )
        try:
            emu = JakaEmulator(
                host or LOOPBACK,
                cfg.jaka.command_port if port < 0 else port,
                cfg.jaka.state_port if state_port < 0 else state_port,
                speed_scale=speed_scale,
                split_replies=split_replies,
                merge_replies=merge_replies,
                arm=backend,
            )
        except (OSError, ValueError) as exc:
            if backend is not None:
                backend.world.close()
            cli_common.fail(str(exc))
            return
        emu.start()
        cli_common.console.print(
            f"JAKA emulator listening on {emu.host}:{emu.command_port} "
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
            cli_common.console.print(f"served {len(emu.requests)} commands")
