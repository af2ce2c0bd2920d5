"""SenseVoice through the real funasr loading and decoding path, on a tiny random-weight
SenseVoiceSmall directory built here (~1 MB): shapes, tags, postprocessing, errors. Random
weights say nothing about accuracy, so nothing here asserts what was recognised."""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import pytest

from pfea_cli.config import AsrSettings
from pfea_cli.speech.asr import AsrError, build_transcriber
from pfea_cli.speech.sensevoice import check_model_dir, read_tags
from tests.support.voice import speech_16k, utterance

pytest.importorskip("funasr")
pytest.importorskip("sentencepiece")

TAGS = [
    "<|zh|>",
    "<|en|>",
    "<|yue|>",
    "<|ja|>",
    "<|ko|>",
    "<|nospeech|>",
    "<|HAPPY|>",
    "<|SAD|>",
    "<|ANGRY|>",
    "<|NEUTRAL|>",
    "<|EMO_UNKNOWN|>",
    "<|Speech|>",
    "<|BGM|>",
    "<|Applause|>",
    "<|Event_UNK|>",
    "<|withitn|>",
    "<|woitn|>",
]
TEXT = [
    "pick up the red apple",
    "place the fruits onto the plate",
    "stack the blocks",
    "put the banana in the bowl",
    "stop",
    "move the green cube to the left",
] * 20

N_MELS, LFR_M, LFR_N = 80, 7, 6
FEAT = N_MELS * LFR_M


def build_tiny_sensevoice(root: Path, seed: int = 0) -> Path:
    """A SenseVoiceSmall directory laid out like iic/SenseVoiceSmall, with tiny dimensions."""
    import sentencepiece as spm
    import torch
    from funasr.models.sense_voice.model import SenseVoiceSmall

    root.mkdir(parents=True, exist_ok=True)
    bpe = io.BytesIO()
    spm.SentencePieceTrainer.train(
        sentence_iterator=iter(TEXT),
        model_writer=bpe,
        vocab_size=80,
        model_type="bpe",
        user_defined_symbols=TAGS,
        character_coverage=1.0,
        minloglevel=2,
    )
    (root / "chn_jpn_yue_eng_ko_spectok.bpe.model").write_bytes(bpe.getvalue())
    vocab = spm.SentencePieceProcessor(model_proto=bpe.getvalue()).get_piece_size()
    encoder_conf = dict(
        output_size=16,
        attention_heads=2,
        linear_units=32,
        num_blocks=2,
        tp_blocks=1,
        dropout_rate=0.0,
        positional_dropout_rate=0.0,
        attention_dropout_rate=0.0,
        input_layer="pe",
        pos_enc_class="SinusoidalPositionEncoder",
        normalize_before=True,
        kernel_size=3,
        sanm_shfit=0,
        selfattention_layer_type="sanm",
    )
    config = {
        "encoder": "SenseVoiceEncoderSmall",
        "encoder_conf": encoder_conf,
        "model": "SenseVoiceSmall",
        "model_conf": {"length_normalized_loss": True, "sos": 1, "eos": 2, "ignore_id": -1},
        "tokenizer": "SentencepiecesTokenizer",
        "tokenizer_conf": {"bpemodel": None, "unk_symbol": "<unk>", "split_with_space": True},
        "frontend": "WavFrontend",
        "frontend_conf": {
            "fs": 16000,
            "window": "hamming",
            "n_mels": N_MELS,
            "frame_length": 25,
            "frame_shift": 10,
            "lfr_m": LFR_M,
            "lfr_n": LFR_N,
            "cmvn_file": None,
        },
    }
    import yaml

    (root / "config.yaml").write_text(yaml.safe_dump(config, allow_unicode=True))
    (root / "configuration.json").write_text(
        json.dumps(
            {
                "framework": "pytorch",
                "task": "auto-speech-recognition",
                "model": {"type": "funasr"},
                "file_path_metas": {
                    "init_param": "model.pt",
                    "config": "config.yaml",
                    "tokenizer_conf": {"bpemodel": "chn_jpn_yue_eng_ko_spectok.bpe.model"},
                    "frontend_conf": {"cmvn_file": "am.mvn"},
                },
            }
        )
    )
    rng = np.random.default_rng(seed)
    means = " ".join(f"{v:.4f}" for v in -rng.uniform(5, 15, FEAT))
    scales = " ".join(f"{v:.4f}" for v in rng.uniform(0.1, 0.3, FEAT))
    (root / "am.mvn").write_text(
        f"<Nnet>\n<Splice> {FEAT} {FEAT}\n[ 0 ]\n<AddShift> {FEAT} {FEAT}\n"
        f"<LearnRateCoef> 0 [ {means} ]\n<Rescale> {FEAT} {FEAT}\n"
        f"<LearnRateCoef> 0 [ {scales} ]\n</Nnet>\n"
    )
    torch.manual_seed(seed)
    model = SenseVoiceSmall(
        encoder="SenseVoiceEncoderSmall",
        encoder_conf=encoder_conf,
        input_size=FEAT,
        vocab_size=vocab,
        **config["model_conf"],
    )
    torch.save(model.state_dict(), root / "model.pt")
    return root


@pytest.fixture(scope="module")
def tiny_dir(tmp_path_factory) -> Path:
    return build_tiny_sensevoice(tmp_path_factory.mktemp("sensevoice") / "SenseVoiceSmall")


@pytest.fixture(scope="module")
def transcriber(tiny_dir):
    return build_transcriber(AsrSettings(engine="sensevoice", model=str(tiny_dir), language="en"))


def test_tiny_directory_is_small_and_complete(tiny_dir) -> None:
    size = sum(p.stat().st_size for p in tiny_dir.iterdir())
    assert size < 2_000_000
    check_model_dir(tiny_dir)


def test_real_funasr_load_and_decode(transcriber) -> None:
    import torch

    model = transcriber.model.model
    assert type(model).__name__ == "SenseVoiceSmall"
    # the weights really came from model.pt (funasr would silently use fresh random ones)
    saved = torch.load(Path(transcriber.model.kwargs["init_param"]), map_location="cpu")
    for name, tensor in model.state_dict().items():
        assert torch.equal(tensor, saved[name]), name
    speech = speech_16k("Pick up the red apple.")
    t = transcriber.transcribe(utterance(speech))
    assert t.engine == "sensevoice"
    assert t.audio_s == pytest.approx(len(speech) / 16000)
    assert t.compute_s > 0
    assert isinstance(t.text, str) and "<|" not in t.text
    # tags kept in the Transcript are exactly the ones in the raw decoder output
    assert (t.language, t.emotion, t.event) == read_tags(transcriber.last_raw)


def test_encoder_output_length_follows_the_audio(transcriber) -> None:
    import torch

    kwargs = transcriber.model.kwargs
    frontend, model = kwargs["frontend"], transcriber.model.model
    for seconds in (1.0, 2.0):
        wav = torch.from_numpy(np.zeros(int(16000 * seconds), np.float32))[None]
        feats, lens = frontend(wav, torch.tensor([wav.shape[1]]))
        assert feats.shape[-1] == FEAT
        out, out_lens = model.encoder(feats, lens)
        # 10 ms frames, low frame rate 6: 1 s -> ~16-17 encoder frames
        assert out.shape[-1] == 16
        assert abs(int(out_lens[0]) - seconds * 100 / LFR_N) <= 2


def test_postprocess_keeps_tags_and_cleans_text(transcriber) -> None:
    post = transcriber._post
    raw = "<|en|><|HAPPY|><|BGM|><|withitn|>Pick up the apple."
    assert read_tags(raw) == ("en", "HAPPY", "BGM")
    clean = "".join(c for c in post(raw) if c not in "😊🎼").strip()
    assert clean == "Pick up the apple."


def test_configuration_without_model_pt_is_refused(tiny_dir, tmp_path) -> None:
    broken = tmp_path / "broken"
    broken.mkdir()
    for p in tiny_dir.iterdir():
        if p.name != "model.pt":
            (broken / p.name).write_bytes(p.read_bytes())
    with pytest.raises(AsrError, match=r"has no model\.pt"):
        build_transcriber(AsrSettings(engine="sensevoice", model=str(broken)))


def test_missing_directory_and_bad_language(tmp_path, tiny_dir) -> None:
    with pytest.raises(AsrError, match="not found"):
        build_transcriber(AsrSettings(engine="sensevoice", model=str(tmp_path / "nope")))
    with pytest.raises(AsrError, match="asr.language 'xx'"):
        build_transcriber(AsrSettings(engine="sensevoice", model=str(tiny_dir), language="xx"))
    with pytest.raises(AsrError, match="needs asr.model"):
        build_transcriber(AsrSettings(engine="sensevoice", model="base"))
