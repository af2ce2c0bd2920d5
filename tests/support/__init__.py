"""Helpers the tests import by name (`from tests.support.voice import piper`): a loopback
chat-completions server, the voice fixtures and the PulseAudio null sink, CLI helpers. The
shared pytest fixtures built on them are in tests/conftest.py."""
