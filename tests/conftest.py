"""Fixtures shared by several test files. A fixture only one file uses stays in that file; the
helpers these build on are the package tests.support."""

from __future__ import annotations

import functools
import sys

import pytest

from tests.support.chat_server import ChatServer

PROXY_VARS = ("HTTP_PROXY", "HTTPS_PROXY", "ALL_PROXY", "http_proxy", "https_proxy", "all_proxy")


@pytest.fixture
def server(monkeypatch):
    """A loopback OpenAI chat-completions server (tests.support.chat_server) for one test."""
    # loopback only: never let a proxy setting route the test traffic elsewhere
    for var in PROXY_VARS:
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setenv("NO_PROXY", "127.0.0.1,localhost")
    from pfea_cli.agent.llm import forget_servers

    forget_servers()  # what an earlier test's server on this port accepted is not this one's
    with ChatServer() as srv:
        yield srv


@pytest.fixture
def pulse(monkeypatch):
    """The environment for the PulseAudio null sink 'pfea' (.ci/pulse.sh), set for this test and
    for PortAudio; fails under CI=true without the sink, skips elsewhere."""
    from tests.support.voice import require_pulse  # imported here: it pulls in the audio stack

    env = require_pulse()
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    if "sounddevice" in sys.modules:  # PortAudio read the environment when it started
        sd = sys.modules["sounddevice"]
        sd._terminate()
        sd._initialize()
    return env


@pytest.fixture
def cfg_file(tmp_path):
    """tmp_path/config.toml for the voice commands: the control socket in tmp_path, Whisper
    tiny.en from the shared model cache."""
    p = tmp_path / "config.toml"
    p.write_text(
        f'[daemon]\nsocket_path = "{tmp_path / "pfea.sock"}"\n[asr]\nmodel = "tiny.en"\n'
        f'cache_dir = "/tmp/pfea-test-cache"\n'
    )
    return p


@pytest.fixture(scope="session")
def rendered_scene():
    """`rendered_scene(sid, seed=0)`: (frame, true views, camera) of a scene built with the
    default config, rendered once per session; the world is closed again at once."""
    from pfea_cli.config import Config
    from pfea_cli.sim.scenes import build_scene

    @functools.cache
    def render(sid: int, seed: int = 0):
        with build_scene(Config(), sid, seed) as world:
            return world.render(), world.true_views(), world.camera

    return render


@pytest.fixture(scope="session")
def wyoming_asr(tmp_path_factory):
    """wyoming-faster-whisper on a free loopback port, with the embedded tiny.en (no download)."""
    from tests.support.wyoming_servers import asr_server

    with asr_server(tmp_path_factory.mktemp("wyoming-asr")) as srv:
        yield srv.start()


@pytest.fixture(scope="session")
def wyoming_tts(tmp_path_factory):
    """wyoming-piper on a free loopback port, with the embedded joe voice (no download)."""
    from tests.support.wyoming_servers import tts_server

    with tts_server(tmp_path_factory.mktemp("wyoming-tts")) as srv:
        yield srv.start()
