"""Scene-aware ASR biasing and the confidence gate: the prompt Whisper gets, near-miss hearing
(only towards visible objects, for every engine), and pure noise giving no command."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pfea_cli.audio.capture import WavSource
from pfea_cli.audio.playback import WavSink, write_wav
from pfea_cli.bench.asr import pink
from pfea_cli.config import AsrSettings, Config
from pfea_cli.daemon.loop import Daemon
from pfea_cli.knowledge.catalog import catalog
from pfea_cli.language import bias, near_miss
from pfea_cli.messages import ObjectView, Observation, Transcript
from pfea_cli.speech import gate
from pfea_cli.speech.sensevoice import SenseVoiceTranscriber
from tests.support.voice import RATE, ScriptedHandler, piper, utterance, whisper

SCENE4 = ["apple", "banana", "orange", "pear", "plate", "cup"]
SCENE5 = ["apple", "lemon", "strawberry", "orange", "red plate", "white plate", "soap"]


def test_whisper_prompt_names_what_is_visible_and_the_verbs() -> None:
    prompt = bias.whisper_prompt(bias.Vocabulary.from_labels(SCENE5))
    assert prompt.startswith("On the table: apple, lemon, strawberry, orange, red plate, ")
    assert "Fruits" in prompt and "Put, place, stack" in prompt
    assert "pear" not in prompt
    assert bias.whisper_prompt(bias.Vocabulary.from_labels([])) == ""
    assert bias.hotwords(bias.Vocabulary.from_labels(SCENE4)).split() == SCENE4


def test_whisper_gets_the_prompt_and_hotwords_only_with_hints() -> None:
    w = whisper("tiny.en")
    real = w.model.transcribe
    seen: list[dict] = []

    def spy(audio, **kw):
        seen.append(kw)
        return real(audio, **kw)

    w.model.transcribe = spy
    try:
        quiet = utterance(np.zeros(RATE, dtype=np.float32))
        w.transcribe(quiet, bias.asr_hints(SCENE4))
        w.transcribe(quiet)
    finally:
        del w.model.transcribe
    assert "pear" in seen[0]["initial_prompt"] and "plate" in seen[0]["initial_prompt"]
    assert w.has_hotwords and seen[0]["hotwords"] == "apple banana orange pear plate cup"
    assert seen[1]["initial_prompt"] is None and "hotwords" not in seen[1]


def _seen(labels: list[str]) -> Observation:
    by_label = {a: n for n, e in catalog().items() for a in (e.label.lower(), *e.aliases)}
    return Observation(
        tuple(
            ObjectView(by_label[lab], lab, "", "", (0.5, 0.0, 0.0), (0, 0, 0), (0, 0, 0))
            for lab in labels
        )
    )


def test_near_miss_corrects_only_towards_visible_objects() -> None:
    """What SenseVoice's post-correction did, now done once for every engine by the agent."""
    in4, in5 = _seen(SCENE4), _seen(SCENE5)
    text, fixes = near_miss.correct("Put the pair on the plate.", in4, 0.34)
    assert text == "Put the pear on the plate." and [f.heard for f in fixes] == ["pair"]
    # no pear in view: 'pair' is read as the absent pear, and the agent says it does not see one
    assert near_miss.correct("Put the pair on the plate.", in5, 0.34) == (
        "Put the pear on the plate.",
        [],
    )
    # known words are never corrected, even when they sound like something visible
    assert near_miss.correct("Place the fruits onto the plate", in4, 0.34)[1] == []
    assert near_miss.correct("Put the strawbery on the white plait", in5, 0.34)[0] == (
        "Put the strawberry on the white plate"
    )


class _Generate:
    """Stands in for funasr's AutoModel.generate (its real path is
    tests/integration/test_asr_sensevoice)."""

    def __init__(self, raw: str) -> None:
        self.raw = raw

    def generate(self, **kw):
        return [{"key": "utt", "text": self.raw}]


def _sensevoice(raw: str) -> SenseVoiceTranscriber:
    sv = SenseVoiceTranscriber.__new__(SenseVoiceTranscriber)
    sv.settings = AsrSettings(engine="sensevoice", model="x")
    sv.model = _Generate(raw)
    sv._post = lambda text: text.rsplit("|>", 1)[-1]
    sv.last_raw = ""
    return sv


def test_sensevoice_transcript_is_left_for_the_agent_to_correct() -> None:
    sv = _sensevoice("<|en|><|NEUTRAL|><|Speech|><|woitn|>put the pair on the plate")
    utt = utterance(np.zeros(RATE, dtype=np.float32))
    hints = bias.asr_hints(SCENE4)
    assert sv.transcribe(utt, hints).text == "put the pair on the plate"
    assert near_miss.correct(sv.transcribe(utt, hints).text, _seen(SCENE4), 0.34)[0] == (
        "put the pear on the plate"
    )
    noise = _sensevoice("<|nospeech|><|EMO_UNKNOWN|><|Event_UNK|><|woitn|>")
    assert gate.judge(noise.transcribe(utt, hints), AsrSettings()).action == gate.DROP
    bgm = _sensevoice("<|en|><|NEUTRAL|><|BGM|><|woitn|>the")
    assert gate.judge(bgm.transcribe(utt, hints), AsrSettings()).action == gate.DROP


def test_gate_drops_hallucinations_and_asks_when_unsure() -> None:
    s = AsrSettings()

    def t(text, lp=-0.3, nsp=0.05, cr=1.0):
        return Transcript(text, "faster-whisper", "en", avg_logprob=lp, no_speech_prob=nsp,
                          compression_ratio=cr)  # fmt: skip

    assert gate.judge(t("Thank you."), s).action == gate.DROP
    assert gate.judge(t(" you"), s).action == gate.DROP
    assert gate.judge(t("Put the apple on the plate.", nsp=0.9, lp=-1.3), s).action == gate.DROP
    assert gate.judge(t("the plate the plate the plate the plate", cr=3.1), s).action == gate.DROP
    assert gate.judge(t("Podiapolo no plate.", lp=-1.4), s).action == gate.CONFIRM
    assert gate.judge(t("Put the apple on the plate.", lp=-0.5), s).action == gate.ACT


@pytest.mark.parametrize("vad", ["none", "silero"])
def test_pure_noise_gives_no_command(tmp_path, vad) -> None:
    """Quiet room, then 2 s of a louder fan, then quiet again: with the energy trigger alone
    the endpointer fires and the gate drops what Whisper makes of it; the VAD never fires."""
    rng = np.random.default_rng(3)
    quiet = rng.standard_normal(RATE * 8) * 10 ** (-55 / 20)
    quiet[RATE * 2 : RATE * 4] += pink(RATE * 2, rng) * 10 ** (-22 / 20)
    wav = write_wav(tmp_path / "fan.wav", quiet.astype(np.float32), RATE)
    handler = ScriptedHandler()
    cfg = Config()
    cfg = dataclasses.replace(cfg, audio=dataclasses.replace(cfg.audio, vad=vad))
    d = Daemon(
        cfg,
        WavSource(wav),
        whisper("tiny.en"),
        piper(),
        WavSink(tmp_path / "said.wav"),
        handler,
        hints=lambda: SCENE4,
        sequential=True,
    )
    status = d.run()
    if vad == "none":
        assert status.utterances >= 1, "the fan should have triggered the endpointer"
    else:
        assert status.utterances == 0, "the VAD let the fan through"
    assert handler.commands == [] and d.record.questions == []
    assert all(j.action == gate.DROP for j in d.record.judgements), [
        t.text for t in d.record.transcripts
    ]
