"""The daemon's audio ends: WAV source/sink, resampling, device errors."""

from __future__ import annotations

import time

import numpy as np
import pytest

from pfea_cli.audio.capture import AudioError, MicSource, WavSource, read_wav, resample
from pfea_cli.audio.playback import WavSink, write_wav
from pfea_cli.messages import AudioChunk


def test_wav_round_trip_and_errors(tmp_path) -> None:
    x = (np.sin(np.arange(8000) / 5) * 0.5).astype(np.float32)
    p = write_wav(tmp_path / "a.wav", x, 8000)
    y, rate = read_wav(p)
    assert rate == 8000 and np.max(np.abs(x - y)) < 1e-4
    with pytest.raises(AudioError, match="not found"):
        read_wav(tmp_path / "missing.wav")
    (tmp_path / "b.wav").write_bytes(b"ID3 not a wav")
    with pytest.raises(AudioError, match="cannot be read as audio.*ffmpeg"):
        read_wav(tmp_path / "b.wav")


def test_resample_keeps_duration_and_pitch() -> None:
    rate_in, rate_out = 22050, 16000
    t = np.arange(rate_in) / rate_in
    y = resample(np.sin(2 * np.pi * 440 * t).astype(np.float32), rate_in, rate_out)
    assert len(y) == rate_out
    spectrum = np.abs(np.fft.rfft(y))
    assert np.argmax(spectrum) == pytest.approx(440, abs=1)  # 1 Hz bins over one second


def test_wav_source_chunks_resamples_pads_and_paces(tmp_path) -> None:
    p = write_wav(tmp_path / "a.wav", np.full(22050, 0.25, np.float32), 22050)
    src = WavSource(p, rate=16000, chunk_s=0.1, tail_s=0.5)
    chunks = list(src.chunks())
    assert sum(len(c.samples) for c in chunks) == 16000 + 8000
    assert [round(c.start_s, 3) for c in chunks[:3]] == [0.0, 0.1, 0.2]
    paced = WavSource(p, rate=16000, chunk_s=0.1, speed=4.0)
    t0 = time.monotonic()
    list(paced.chunks())
    assert 0.2 < time.monotonic() - t0 < 1.0  # 1 s of audio at 4x


def test_wav_sink_joins_replies_with_gaps(tmp_path) -> None:
    sink = WavSink(tmp_path / "out.wav", rate=16000, gap_s=0.25)
    sink.play(AudioChunk(np.full(22050, 0.1, np.float32), 22050))
    sink.play(AudioChunk(np.full(16000, 0.1, np.float32), 16000))
    sink.close()
    y, rate = read_wav(tmp_path / "out.wav")
    assert rate == 16000 and len(y) == 16000 + 4000 + 16000


def test_unknown_input_device_names_the_fix() -> None:
    try:
        import sounddevice  # noqa: F401
    except OSError:
        pytest.skip("PortAudio not installed")
    with pytest.raises(AudioError, match="pfea devices"):
        MicSource("no-such-device-xyz").open()
