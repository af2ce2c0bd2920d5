"""TTS: voice files, the embedded Piper voice, espeak-ng, the speech queue."""

from __future__ import annotations

import shutil
import threading
import time

import numpy as np
import pytest

from pfea_cli.config import TtsSettings
from pfea_cli.messages import AudioChunk
from pfea_cli.speech.tts import (
    SpeechQueue,
    TtsError,
    build_speaker,
    list_voices,
    load_voice,
    open_speaker,
    sentences,
)
from tests.support.voice import piper, speech_16k, utterance, whisper, words


def test_repository_voices_load() -> None:
    names = list_voices(TtsSettings())
    assert {"joe", "espeak", "cosyvoice-sft", "cosyvoice-clone", "wyoming"} <= set(names)
    for name in names:
        voice = load_voice(name, TtsSettings())
        assert voice.engine in ("piper", "espeak", "cosyvoice", "wyoming")
    clone = load_voice("cosyvoice-clone", TtsSettings())
    assert clone.prompt_wav.endswith("voices/prompts/joe-prompt.wav")


def test_unknown_voice_names_the_known_ones() -> None:
    with pytest.raises(TtsError, match="known voices: .*joe"):
        load_voice("nobody", TtsSettings())


def test_unknown_key_in_voice_file(tmp_path) -> None:
    (tmp_path / "bad.toml").write_text('engine = "piper"\npitch = 3\n')
    with pytest.raises(TtsError, match="unknown key.*pitch"):
        load_voice("bad", TtsSettings(voices_dir=str(tmp_path)))


def test_missing_piper_model_falls_back_to_espeak(tmp_path) -> None:
    (tmp_path / "broken.toml").write_text(f'engine = "piper"\nmodel = "{tmp_path}/no.onnx"\n')
    (tmp_path / "espeak.toml").write_text('engine = "espeak"\n')
    settings = TtsSettings(voices_dir=str(tmp_path))
    with pytest.raises(TtsError, match="no.onnx not found"):
        build_speaker(load_voice("broken", settings), settings)
    if shutil.which("espeak-ng"):
        assert open_speaker("broken", settings).name == "espeak"


def test_piper_speaks_faster_than_real_time_and_is_intelligible() -> None:
    speaker = piper()
    text = "I placed the apple on the red plate."
    t0 = time.perf_counter()
    audio = speaker.synthesize(text)
    elapsed = time.perf_counter() - t0
    assert audio.rate == 22050
    assert 1.0 < audio.seconds < 6.0
    assert elapsed < audio.seconds  # Piper runs ~20x real time; allow for a busy machine
    assert np.abs(audio.samples).max() > 0.1
    heard = words(whisper("tiny.en").transcribe(utterance(speech_16k(text))).text)
    assert {"apple", "red", "plate"} <= set(heard)


@pytest.mark.skipif(shutil.which("espeak-ng") is None, reason="espeak-ng not installed")
def test_espeak_speaks() -> None:
    speaker = build_speaker(load_voice("espeak", TtsSettings()), TtsSettings())
    audio = speaker.synthesize("Hello from espeak.")
    assert audio.rate == 22050 and 0.5 < audio.seconds < 4.0
    assert np.abs(audio.samples).max() > 0.05


class SlowSpeaker:
    name = "slow"

    def __init__(self, seconds: float = 0.2, fail: str = "") -> None:
        self.seconds = seconds
        self.fail = fail

    def synthesize(self, text: str) -> AudioChunk:
        if self.fail and self.fail in text:
            raise TtsError("voice broke")
        time.sleep(self.seconds)
        return AudioChunk(np.full(1600, 0.1, np.float32), 16000)


class ListSink:
    def __init__(self) -> None:
        self.played: list[float] = []

    def play(self, audio: AudioChunk) -> None:
        self.played.append(audio.seconds)

    def interrupt(self) -> None:
        pass

    def close(self) -> None:
        pass


def test_speech_queue_never_blocks_the_caller_and_keeps_order() -> None:
    events: list[object] = []
    errors: list[str] = []
    q = SpeechQueue(SlowSpeaker(0.2, fail="broken"), ListSink(), events.append, errors.append)
    t0 = time.perf_counter()
    for text in ("one", "broken two", "three"):
        q.say(text)
    assert time.perf_counter() - t0 < 0.05
    assert q.wait(5.0)
    q.close()
    assert q.spoken == ["one", "three"]
    assert errors == ["could not speak: voice broke"]
    assert events == [True, False, True, False]


def test_speech_queue_interrupt_drops_the_backlog() -> None:
    q = SpeechQueue(SlowSpeaker(0.3), ListSink())
    for i in range(5):
        q.say(f"line {i}")
    time.sleep(0.1)
    q.interrupt()
    assert q.wait(2.0)
    assert len(q.spoken) <= 1
    q.close()
    assert threading.active_count() >= 1


def test_sentences() -> None:
    text = "Plan: 1) Put the pear on the plate. 2) Put the apple on the plate. Done!"
    assert sentences(text) == [
        "Plan: 1) Put the pear on the plate.",
        "2) Put the apple on the plate.",
        "Done!",
    ]
    assert sentences("3.5 cm to the left") == ["3.5 cm to the left"]


def test_speech_queue_plays_sentence_by_sentence() -> None:
    sink = ListSink()
    q = SpeechQueue(SlowSpeaker(0.01), sink)
    q.say("One. Two! Three?")
    assert q.wait(5.0)
    q.close()
    assert len(sink.played) == 3 and q.spoken == ["One. Two! Three?"]


def test_piper_says_a_text_the_same_way_every_time_without_variation() -> None:
    calm = TtsSettings(variation=0.0)
    speaker = build_speaker(load_voice("joe", calm), calm)
    a, b = (speaker.synthesize("Put the apple on the plate.").samples for _ in range(2))
    assert np.array_equal(a, b)
    lively = build_speaker(load_voice("joe", TtsSettings()), TtsSettings())
    c, d = (lively.synthesize("Put the apple on the plate.").samples for _ in range(2))
    assert len(c) != len(d) or not np.array_equal(c, d)  # the voice's own variation by default
