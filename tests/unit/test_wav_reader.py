"""Reading audio files: every format a user records works, every broken file is one clear
AudioError line (issue 15, item 6), fuzzed with a fixed seed."""

from __future__ import annotations

import io
import struct
import wave

import numpy as np
import pytest
import soundfile as sf

from pfea_cli.audio.capture import AudioError, WavSource, read_wav, resample
from pfea_cli.audio.playback import write_wav

RATE = 16000


def tone(seconds: float = 1.0, rate: int = RATE) -> np.ndarray:
    t = np.arange(round(seconds * rate)) / rate
    return (0.5 * np.sin(2 * np.pi * 440 * t)).astype(np.float32)


def good_bytes(tmp_path) -> bytes:
    return write_wav(tmp_path / "good.wav", tone(), RATE).read_bytes()


def one_line_error(path) -> str:
    with pytest.raises(AudioError) as err:
        read_wav(path)
    msg = str(err.value)
    assert "\n" not in msg and "()" not in msg and str(path) in msg, msg
    return msg


def test_cut_at_an_odd_byte_reads_the_whole_frames(tmp_path) -> None:
    (tmp_path / "odd.wav").write_bytes(good_bytes(tmp_path)[:10001])
    x, rate = read_wav(tmp_path / "odd.wav")
    assert rate == RATE and len(x) == (10001 - 44) // 2


def test_cut_in_the_middle_of_a_stereo_frame(tmp_path) -> None:
    buf = io.BytesIO()
    with wave.open(buf, "wb") as w:
        w.setnchannels(2)
        w.setsampwidth(2)
        w.setframerate(RATE)
        w.writeframes((np.ones(4000, np.int16) * 1000).tobytes())
    (tmp_path / "st.wav").write_bytes(buf.getvalue()[: 44 + 2002])
    x, _ = read_wav(tmp_path / "st.wav")
    assert len(x) == 500 and np.allclose(x, 1000 / 32768)


def test_header_rate_zero_empty_and_header_only_are_one_line(tmp_path) -> None:
    b = bytearray(good_bytes(tmp_path))
    b[24:28] = struct.pack("<I", 0)
    (tmp_path / "rate0.wav").write_bytes(bytes(b))
    one_line_error(tmp_path / "rate0.wav")
    (tmp_path / "empty.wav").write_bytes(b"")
    assert "empty (0 bytes)" in one_line_error(tmp_path / "empty.wav")
    (tmp_path / "hdr.wav").write_bytes(good_bytes(tmp_path)[:44])
    assert "no audio samples" in one_line_error(tmp_path / "hdr.wav")
    assert "not found" in one_line_error(tmp_path / "missing.wav")


@pytest.mark.parametrize(
    ("fmt", "subtype"), [("WAV", "PCM_24"), ("WAV", "FLOAT"), ("FLAC", "PCM_16"), ("OGG", "VORBIS")]
)
def test_formats_users_record_are_read(tmp_path, fmt, subtype) -> None:
    path = tmp_path / f"x.{fmt.lower()}"
    sf.write(
        str(path), np.stack([tone(rate=44100)] * 2, axis=1), 44100, format=fmt, subtype=subtype
    )
    x, rate = read_wav(path)
    assert rate == 44100 and abs(len(x) - 44100) < 2000
    y = resample(x, rate, RATE)
    assert abs(len(y) - RATE) < 800
    assert np.sqrt(np.mean(y[2000:-2000] ** 2)) == pytest.approx(0.5 / np.sqrt(2), rel=0.1)


def test_fuzz_random_and_mangled_files_never_raise_anything_else(tmp_path) -> None:
    rng = np.random.default_rng(1234)
    good = good_bytes(tmp_path)
    path = tmp_path / "fuzz.wav"
    read = failed = 0
    for i in range(300):
        kind = i % 3
        if kind == 0:
            data = rng.integers(0, 256, int(rng.integers(0, 4000)), dtype=np.uint8).tobytes()
        elif kind == 1:  # a real header, then garbage or a cut
            data = good[: int(rng.integers(0, len(good)))]
        else:  # flipped header bytes
            b = bytearray(good[:4000])
            for _ in range(4):
                b[int(rng.integers(0, 60))] = int(rng.integers(0, 256))
            data = bytes(b)
        path.write_bytes(data)
        try:
            x, rate = read_wav(path)
            assert x.dtype == np.float32 and x.ndim == 1 and rate > 0 and np.all(np.isfinite(x))
            read += 1
        except AudioError as exc:
            assert "\n" not in str(exc)
            failed += 1
    assert read and failed


def test_a_broken_wav_source_is_one_line(tmp_path) -> None:
    (tmp_path / "b.wav").write_bytes(b"RIFF\x00\x00")
    with pytest.raises(AudioError, match="cannot be read as audio"):
        WavSource(tmp_path / "b.wav")
