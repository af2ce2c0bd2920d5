"""Whisper encodes `[asr] window_s` seconds, not 30: faster-whisper pads every window to 3000
encoder frames unless told otherwise, and a 2 s command then costs a 30 s encoding."""

from __future__ import annotations

import faster_whisper.transcribe as fwt

from pfea_cli.config import AsrSettings
from pfea_cli.speech.asr import build_transcriber
from tests.support.voice import CACHE, instruction, stems, utterance


def test_a_command_is_encoded_in_a_ten_second_window_and_heard_right(monkeypatch) -> None:
    short = build_transcriber(AsrSettings(model="tiny.en", window_s=10, cache_dir=str(CACHE)))
    whole = build_transcriber(AsrSettings(model="tiny.en", window_s=30, cache_dir=str(CACHE)))
    cmd = utterance(instruction("Put the apple on the plate.", lead_s=0.3))
    short.transcribe(cmd)  # installs the windowed padding
    pad = fwt.pad_or_trim
    frames: list[int] = []

    def spy(*a, **kw):
        out = pad(*a, **kw)
        frames.append(out.shape[-1])
        return out

    spy.pfea_windowed = True
    monkeypatch.setattr(fwt, "pad_or_trim", spy)
    t = short.transcribe(cmd)
    assert frames and set(frames) == {1000}, frames
    assert stems("put", "apple", "plate") <= stems(t.text), t.text
    frames.clear()
    whole.transcribe(cmd)
    assert set(frames) == {3000}, frames  # another transcriber keeps Whisper's own window
