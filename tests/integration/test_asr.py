"""faster-whisper with the embedded weights: joining + sha256 check, recognition of Piper speech
with room noise, and the errors a user can hit."""

from __future__ import annotations

import pytest

from pfea_cli.config import AsrSettings
from pfea_cli.language.bias import asr_hints
from pfea_cli.speech import whisper as whisper_mod
from pfea_cli.speech.asr import AsrError, build_transcriber, realtime_factor
from tests.support.voice import instruction, stems, utterance, whisper


def test_base_weights_are_joined_once_and_verified(tmp_path) -> None:
    d = whisper_mod.join_base(tmp_path)
    model = d / "model.bin"
    assert model.stat().st_size == whisper_mod.BASE_SIZE
    assert whisper_mod.sha256_file(model) == whisper_mod.BASE_SHA256
    assert {p.name for p in d.iterdir()} == {"model.bin", *whisper_mod.BASE_SIDE_FILES}
    mtime = model.stat().st_mtime_ns
    assert whisper_mod.join_base(tmp_path) == d
    assert model.stat().st_mtime_ns == mtime  # not joined again


def test_a_bad_join_is_refused_and_leaves_nothing(tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(whisper_mod, "BASE_SHA256", "0" * 64)
    with pytest.raises(AsrError, match="sha256 .* expected 0+; reinstall"):
        whisper_mod.join_base(tmp_path)
    assert not (tmp_path / "whisper-base" / "model.bin").exists()
    assert list((tmp_path / "whisper-base").glob(".model.bin.*")) == []


@pytest.mark.parametrize("model", ["tiny.en", "base"])
def test_transcribes_a_noisy_instruction(model) -> None:
    speech = instruction("Place the fruits onto the plate.", lead_s=0.3, trail_s=0.3)
    t = whisper(model).transcribe(utterance(speech))
    assert t.engine == "faster-whisper" and t.language == "en"
    assert stems("place", "fruits", "plate") <= stems(t.text), t.text
    assert t.audio_s == pytest.approx(len(speech) / 16000)
    assert t.avg_logprob is not None and t.avg_logprob > -1.0
    assert 0 < realtime_factor(t) < 3  # generous: the CI machine is shared


def test_hints_go_in_as_a_prompt_without_leaking_into_the_text() -> None:
    speech = instruction("Put the banana in the bowl.", lead_s=0.3, trail_s=0.3)
    t = whisper("tiny.en").transcribe(utterance(speech), hints=asr_hints(["banana", "blue bowl"]))
    assert "objects" not in t.text.lower()
    assert stems("banana", "bowl") <= stems(t.text)


def test_errors_name_the_fix(tmp_path) -> None:
    with pytest.raises(AsrError, match="known engines: faster-whisper, sensevoice"):
        build_transcriber(AsrSettings(engine="vosk"))
    with pytest.raises(AsrError, match="neither an embedded model .*base, tiny.en"):
        build_transcriber(AsrSettings(model="large-v3"))
    with pytest.raises(AsrError, match="has no model.bin"):
        build_transcriber(AsrSettings(model=str(tmp_path)))
