"""`pfea serve --wyoming URI`: pfea as a Wyoming intent handler for Home Assistant."""

from __future__ import annotations

import signal
import threading
from typing import Annotated

import typer

from pfea_cli.cli import common as cli_common
from pfea_cli.cli.common import plain
from pfea_cli.cli.voice import Frames, Scene, Seed
from pfea_cli.sim.banner import quiet_stdout

console = cli_common.console

Uri = Annotated[
    str,
    typer.Option(
        "--wyoming",
        help="listen for Home Assistant on tcp://HOST:PORT (e.g. tcp://0.0.0.0:10700; anyone "
        "who can reach it can move the arm) or unix:///PATH",
    ),
]


def serve(wyoming: Uri, scene: Scene = None, seed: Seed = None, frames: Frames = None) -> None:
    """Carry out the sentences Home Assistant's voice satellites hear (a Wyoming 'handle'
    program): each transcript runs the agent and is answered with what pfea would have said."""
    from pfea_cli.daemon.wyoming_service import (
        Commands,
        Reply,
        ServeError,
        WyomingService,
        listen_uri,
    )
    from pfea_cli.rigs.open import OpenError, open_session

    cfg = cli_common.load_config()
    scene = cfg.daemon.scene if scene is None else scene
    seed = cfg.daemon.seed if seed is None else seed

    def shown(text: str, reply: Reply) -> None:
        kind = "asked" if reply.asks else "handled" if reply.handled else "not handled"
        console.print(f"heard: [italic]{plain(text)}[/italic] -> {kind}: {plain(reply.text)}")

    with cli_common.user_errors(OpenError, ServeError):
        uri = listen_uri(wyoming)  # a malformed uri fails before the scene loads
        with quiet_stdout():
            session = open_session(cfg, scene, seed, frames=frames or None)
        commands = Commands(session, cfg, on_reply=shown)
        until = threading.Event()
        signals = (signal.SIGINT, signal.SIGTERM)
        previous = {s: signal.signal(s, lambda *_: until.set()) for s in signals}
        try:
            thread = WyomingService(uri, commands, cfg.agent.brain).start(until)
            console.print(
                f"Wyoming handle program 'pfea' on {plain(uri)}; in Home Assistant add the "
                "Wyoming Protocol integration with this host and port. Ctrl-C stops."
            )
            while thread.is_alive() and not until.wait(0.2):
                pass
            until.set()
            thread.join(10.0)
        finally:
            for s, handler in previous.items():
                signal.signal(s, handler)
            commands.close()
    console.print(f"stopped: {plain(len(commands.results))} commands")
