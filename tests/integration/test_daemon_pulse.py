"""Real audio streams: a PulseAudio null sink (.ci/pulse.sh) gives sounddevice a real input (the
sink's monitor) and output (the sink). A WAV is played into the sink while the daemon records
from the monitor; pfea's replies go into the same sink, so its own voice reaches its microphone
and the echo gate is tested for real. Fails under CI=true without the sink; skips elsewhere.
(`pfea listen` in its own process over the sink is tests/e2e/test_daemon_pulse_listen.py.)"""

from __future__ import annotations

import threading
import time

from pfea_cli.audio.capture import MicSource
from pfea_cli.audio.playback import SpeakerSink
from pfea_cli.config import Config, DaemonSettings, TtsSettings
from pfea_cli.daemon.loop import Daemon
from tests.support.cli import cli
from tests.support.voice import PULSE_DEVICE as DEVICE
from tests.support.voice import (
    ScriptedHandler,
    instruction_wav,
    piper,
    play,
    stems,
    wait_for,
    whisper,
)


def start(tmp_path, handler) -> tuple[Daemon, threading.Thread, Config]:
    # verbose: every step spoken into the sink the microphone records, so more of pfea's own
    # voice to be taken for a command if the daemon did
    cfg = Config(
        daemon=DaemonSettings(socket_path=str(tmp_path / "pfea.sock")),
        tts=TtsSettings(speak_steps=True),
    )
    d = Daemon(
        cfg,
        MicSource(DEVICE).open(),
        whisper("tiny.en"),
        piper(),
        SpeakerSink(DEVICE),
        handler,
        socket_path=cfg.daemon.socket_path,
    )
    t = threading.Thread(target=d.run, name="daemon-under-test")
    t.start()
    wait_for(lambda: d.status.state == "listening", 10.0, "calibration")
    return d, t, cfg


def test_listen_on_the_null_sink_carries_out_a_command_and_ignores_its_own_voice(
    tmp_path, pulse
) -> None:
    wav = instruction_wav(tmp_path / "cmd.wav", "Place the fruits onto the plate.")
    handler = ScriptedHandler(("I placed the apple on the plate.", "All fruits are on the plate."))
    d, runner, _ = start(tmp_path, handler)
    try:
        play(wav, pulse)
        wait_for(lambda: handler.commands, 15.0, "the command")
        assert stems("place", "fruits", "plate") <= stems(handler.commands[0])
        assert d.wait_idle(20.0)
        assert d.speech.spoken == list(handler.steps)  # played into the sink the mic records
        time.sleep(2.6)  # long enough for an echo to have ended as an utterance
        assert d.status.utterances >= 1, d.record.transcripts  # pfea's own voice too
        assert len(handler.commands) == 1 and d.status.commands == 1, d.record.transcripts
        lat = d.status.latency_s
        assert 0 < lat["endpoint_to_reply"] < 10
        print(f"\nlatency over PulseAudio: {lat}")
    finally:
        d.shutdown()
        runner.join(15.0)
    assert not runner.is_alive()


def test_pfea_stop_and_shutdown_over_the_socket_while_it_moves(tmp_path, pulse) -> None:
    wav = instruction_wav(tmp_path / "cmd.wav", "Stack the blocks.")
    handler = ScriptedHandler(("I stacked the blocks.",), move_s=60.0)
    d, runner, cfg = start(tmp_path, handler)
    cfg_path = tmp_path / "config.toml"
    cfg_path.write_text(f'[daemon]\nsocket_path = "{cfg.daemon.socket_path}"\n')
    try:
        play(wav, pulse)
        assert handler.started.wait(15.0)
        assert "acting" in cli(cfg_path, "status")
        assert "stop sent" in cli(cfg_path, "stop")
        assert 1 <= handler.stops <= 2  # a stop right after the start is applied again
        assert d.wait_idle(10.0) and d.record.results == [False]
        assert "shutting down" in cli(cfg_path, "shutdown")
        runner.join(15.0)
        assert not runner.is_alive()
    finally:
        d.shutdown()
        runner.join(15.0)


def test_devices_lists_the_pulse_device(tmp_path, pulse) -> None:
    cfg_path = tmp_path / "config.toml"
    cfg_path.write_text("")
    out = cli(cfg_path, "devices")
    assert "pulse" in out
