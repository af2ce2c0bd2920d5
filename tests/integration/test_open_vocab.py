"""OWLv2 / OWL-ViT / CLIP engines on tiny random-weight models the tests build (no downloads).

Random weights say nothing about accuracy: these tests check the real transformers code path end
to end (save_pretrained -> from_pretrained -> processor -> model), output shapes, thresholds,
box -> segment -> 3D plumbing, and the ambiguous / not-found answers.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os

import numpy as np
import pytest

os.environ["HF_HUB_OFFLINE"] = "1"
transformers = pytest.importorskip("transformers")
torch = pytest.importorskip("torch")

from pfea_cli import config  # noqa: E402
from pfea_cli.perception import engines  # noqa: E402
from pfea_cli.perception.grounding import GroundingError, ground  # noqa: E402
from pfea_cli.perception.open_vocab import (  # noqa: E402
    ModelError,
    OpenVocabDetector,
    box_to_view,
    load_model,
    nms,
)

CFG = config.load(None)


def _tokenizer(d):
    """A character-level CLIP BPE vocabulary (no merges): every query tokenises, offline."""
    vocab: dict[str, int] = {}
    for c in "abcdefghijklmnopqrstuvwxyz0123456789.,'-":
        vocab.setdefault(c, len(vocab))
        vocab.setdefault(c + "</w>", len(vocab))
    # Special tokens last: OWL treats a query whose first id is 0 as padding.
    vocab["<|startoftext|>"] = len(vocab)
    vocab["<|endoftext|>"] = len(vocab)
    (d / "vocab.json").write_text(json.dumps(vocab))
    (d / "merges.txt").write_text("#version: 0.2\n")
    return transformers.CLIPTokenizer(str(d / "vocab.json"), str(d / "merges.txt")), len(vocab)


def _sizes(n: int) -> tuple[dict, dict]:
    text = dict(
        vocab_size=n,
        hidden_size=32,
        intermediate_size=37,
        num_hidden_layers=1,
        num_attention_heads=2,
        max_position_embeddings=16,
        bos_token_id=n - 2,
        eos_token_id=n - 1,
        pad_token_id=n - 1,
    )
    vision = dict(
        hidden_size=32,
        intermediate_size=37,
        num_hidden_layers=1,
        num_attention_heads=2,
        image_size=64,
        patch_size=16,
    )
    return text, vision


def _owl(d, v2: bool):
    d.mkdir()
    tok, n = _tokenizer(d)
    text, vision = _sizes(n)
    T = transformers
    cfg_cls, model_cls, image_cls, proc_cls = (
        (T.Owlv2Config, T.Owlv2ForObjectDetection, T.Owlv2ImageProcessor, T.Owlv2Processor)
        if v2
        else (T.OwlViTConfig, T.OwlViTForObjectDetection, T.OwlViTImageProcessor, T.OwlViTProcessor)
    )
    torch.manual_seed(0)
    model = model_cls(cfg_cls(text_config=text, vision_config=vision, projection_dim=32))
    with torch.no_grad():  # boxes start at their patch cells (random heads saturate them)
        model.box_head.dense2.weight.zero_()
        model.box_head.dense2.bias.zero_()
    model.save_pretrained(d)
    size = {"height": 64, "width": 64}
    image = image_cls(size=size) if v2 else image_cls(size=size, crop_size=size)
    proc_cls(image_processor=image, tokenizer=tok).save_pretrained(d)
    return d


def _clip(d):
    d.mkdir()
    tok, n = _tokenizer(d)
    text, vision = _sizes(n)
    torch.manual_seed(0)
    model = transformers.CLIPModel(
        transformers.CLIPConfig(text_config=text, vision_config=vision, projection_dim=16)
    )
    model.save_pretrained(d)
    image = transformers.CLIPImageProcessor(
        size={"shortest_edge": 64}, crop_size={"height": 64, "width": 64}
    )
    transformers.CLIPProcessor(image_processor=image, tokenizer=tok).save_pretrained(d)
    return d


@pytest.fixture(scope="module")
def scene(rendered_scene):
    return rendered_scene(3)  # (frame, true views, camera), from tests/conftest.py


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    root = tmp_path_factory.mktemp("models")
    out = {}
    for kind, make in (
        ("owlv2", lambda d: _owl(d, True)),
        ("owl-vit", lambda d: _owl(d, False)),
        ("clip", _clip),
    ):
        d = make(root / kind)
        settings = dataclasses.replace(CFG.perception, engine=kind, model=str(d))
        out[kind] = (d, *load_model(kind, settings))
    return out


def _detector(models, scene, kind, **settings):
    frame, _, camera = scene
    d, model, processor = models[kind]
    s = dataclasses.replace(CFG.perception, engine=kind, model=str(d), **settings)
    return OpenVocabDetector(kind, s, lambda: frame, camera, model=model, processor=processor)


def test_missing_weights_name_the_directory_and_the_config_key(scene, tmp_path):
    frame, _, camera = scene
    missing = str(tmp_path / "nope")
    for model, words in (("", "[perception] model"), (missing, missing)):
        cfg = config.replace(CFG, "perception", engine="owlv2", model=model)
        with pytest.raises(ModelError, match="perception] model") as err:
            engines.build("owlv2", cfg, lambda: frame, camera)
        assert words in str(err.value) and "\n" not in str(err.value)
    empty = tmp_path / "empty"
    empty.mkdir()
    cfg = config.replace(CFG, "perception", engine="clip", model=str(empty))
    with pytest.raises(ModelError, match="could not load clip weights"):
        engines.build("clip", cfg, lambda: frame, camera)


@pytest.mark.parametrize("kind", ["owlv2", "owl-vit"])
def test_owl_boxes_shapes_and_threshold(models, scene, kind):
    frame = scene[0]
    det = _detector(models, scene, kind, score_threshold=0.0, nms_iou=1.0)
    (boxes, scores), (boxes2, _) = det.detect_boxes(["red block", "blue bowl"], frame.rgb)
    assert boxes.shape == (16, 4) and scores.shape == (16,)  # 64 px / 16 px patches = 4 x 4
    assert ((scores >= 0) & (scores <= 1)).all() and boxes2.shape[1] == 4
    h, w = frame.rgb.shape[:2]
    assert (boxes[:, 0] <= boxes[:, 2]).all() and boxes[:, 2].max() <= w and boxes[:, 3].max() <= h
    mid = float(np.median(scores))
    high = _detector(models, scene, kind, score_threshold=mid, nms_iou=1.0)
    kept = high.detect_boxes(["red block"], frame.rgb)[0][1]
    assert 0 < len(kept) < 16 and (kept >= mid).all()
    nmsd = _detector(models, scene, kind, score_threshold=0.0, nms_iou=0.0)
    assert len(nmsd.detect_boxes(["red block"], frame.rgb)[0][0]) <= 16


def test_owl_not_found_unique_and_ambiguous(models, scene):
    frame, _, _ = scene
    none = _detector(models, scene, "owlv2", score_threshold=1.01)
    with pytest.raises(GroundingError, match="I can't see the red block"):
        none.locate("red block")
    unique = _detector(models, scene, "owlv2", score_threshold=0.0, ambiguity_ratio=1.01)
    view = unique.locate("red block")
    names = {v.name: v for v in unique.segmenter.observe_frame(frame.rgb, frame.depth).objects}
    assert view.name in names and view.position == names[view.name].position
    many = _detector(models, scene, "owlv2", score_threshold=0.0, ambiguity_ratio=0.0)
    with pytest.raises(GroundingError, match="which red block") as err:
        many.locate("red block")
    assert len(err.value.candidates) >= 2
    # Through observe(): the step's phrases relabel what they match, and ground() asks back.
    many.expect(["red block"])
    obs = many.observe()
    assert sum(v.label == "red block" for v in obs.objects) >= 2
    with pytest.raises(GroundingError, match="which red block"):
        ground("red block", obs)
    unique.expect(["the thing"])
    obs = unique.observe()
    picked = [v for v in obs.objects if v.label == "the thing"]
    assert len(picked) == 1 and 0.0 <= picked[0].attributes["score"] <= 1.0
    assert ground("the thing", obs).name == picked[0].name


def test_box_to_segment_to_3d(models, scene):
    frame, truth, camera = scene
    det = _detector(models, scene, "owlv2")
    obs = det.segmenter.observe_frame(frame.rgb, frame.depth)
    seg = det.segmenter.last
    for t in truth:
        corners = np.array(
            [
                [x, y, z]
                for x in (t.aabb_min[0], t.aabb_max[0])
                for y in (t.aabb_min[1], t.aabb_max[1])
                for z in (t.aabb_min[2], t.aabb_max[2])
            ]
        )
        uvz = camera.project(corners)
        box = np.array([uvz[:, 0].min(), uvz[:, 1].min(), uvz[:, 0].max(), uvz[:, 1].max()])
        view = box_to_view(box, seg, obs, camera, frame.depth, t.label)
        assert view is not None and view.color == t.color, (t.name, view)
        assert math.dist(view.position, t.position) < 0.01
    empty = np.array([600.0, 440.0, 630.0, 470.0])  # bare table in a corner of the image
    assert box_to_view(empty, seg, obs, camera, frame.depth, "x") is None


def test_clip_scores_crops(models, scene):
    frame = scene[0]
    det = _detector(models, scene, "clip", clip_min_score=-1.0, ambiguity_ratio=1.01)
    obs = det.segmenter.observe_frame(frame.rgb, frame.depth)
    (match,) = det.match(["red bowl"], frame.rgb, frame.depth, obs)
    assert len(match.candidates) == len(obs.objects) == 6
    assert abs(sum(c.score for c in match.candidates) - 1.0) < 1e-4  # softmax over segments
    assert match.view().name == match.candidates[0].view.name
    with pytest.raises(GroundingError, match="I can't see the red bowl"):
        _detector(models, scene, "clip", clip_min_score=1.01).locate("red bowl")
    with pytest.raises(GroundingError, match="which red bowl"):
        _detector(models, scene, "clip", clip_min_score=-1.0, ambiguity_ratio=0.0).locate(
            "red bowl"
        )


def test_nms_keeps_the_best_of_overlapping_boxes():
    boxes = np.array([[0, 0, 10, 10], [1, 1, 11, 11], [20, 20, 30, 30]], dtype=float)
    assert nms(boxes, np.array([0.5, 0.9, 0.4]), 0.3) == [1, 2]
    assert nms(boxes, np.array([0.5, 0.9, 0.4]), 1.0) == [1, 0, 2]
