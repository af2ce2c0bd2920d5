"""Open-vocabulary grounding, as in the paper: OWLv2 / OWL-ViT boxes and CLIP crop scores.

Both ride on tabletop-seg: it supplies the class-agnostic segments, the above-table mask and the
3D geometry; the model only says *which* segment a phrase means. An OWL box becomes pixels
(box ∩ above-table mask, i.e. the segment it covers) -> centroid -> 3D through the camera model;
CLIP scores a crop of every segment against the phrase. Several good candidates -> ambiguous (the
skill asks back); none -> "I can't see the X".

The phrases come from the step being executed: `expect(phrases)` before `observe()` relabels the
matched segments with the phrase, so `grounding.ground` finds them; `locate(phrase)` answers one
phrase directly. torch and transformers are imported only when a model is loaded.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pfea_cli.config import PerceptionSettings
from pfea_cli.messages import ObjectView, Observation
from pfea_cli.perception.camera import CameraModel
from pfea_cli.perception.detect import describe_points
from pfea_cli.perception.engines import EngineError
from pfea_cli.perception.grounding import GroundingError
from pfea_cli.perception.tabletop_seg import Segmentation, TabletopSegmenter

log = logging.getLogger(__name__)

MODELS = {
    # kind: (model class, processor class, an example hub id)
    "owlv2": ("Owlv2ForObjectDetection", "Owlv2Processor", "google/owlv2-base-patch16-ensemble"),
    "owl-vit": ("OwlViTForObjectDetection", "OwlViTProcessor", "google/owlvit-base-patch32"),
    "clip": ("CLIPModel", "CLIPProcessor", "openai/clip-vit-base-patch32"),
}
SEGMENT_COVER = 0.3
"""An OWL box names a segment when at least this fraction of the segment's pixels lie in it."""
CROP_MARGIN = 0.25
"""CLIP crops: the segment's bounding box grown by this fraction on each side."""


class ModelError(EngineError):
    """Weights missing or unloadable: one line naming the model and `[perception] model`."""


@dataclass(frozen=True)
class Candidate:
    score: float
    view: ObjectView
    box: tuple[float, float, float, float] | None = None
    """OWL: x0, y0, x1, y1 in pixels of the camera image."""


@dataclass(frozen=True)
class Match:
    phrase: str
    candidates: tuple[Candidate, ...]
    """Best first; one entry per object."""
    ambiguity_ratio: float

    @property
    def ambiguous(self) -> bool:
        c = self.candidates
        return len(c) >= 2 and c[1].score >= self.ambiguity_ratio * c[0].score

    @property
    def chosen(self) -> tuple[Candidate, ...]:
        """The candidates the phrase may mean: the best, plus its near-equals when ambiguous."""
        if not self.candidates:
            return ()
        best = self.candidates[0].score
        if not self.ambiguous:
            return self.candidates[:1]
        return tuple(c for c in self.candidates if c.score >= self.ambiguity_ratio * best)

    def view(self) -> ObjectView:
        """The one object meant, or GroundingError (not seen / which one?)."""
        if not self.candidates:
            raise GroundingError(f"I can't see the {self.phrase}")
        if self.ambiguous:
            names = tuple(c.view.name for c in self.chosen)
            where = " or ".join(
                f"the one at ({c.view.position[0]:.2f}, {c.view.position[1]:.2f})"
                for c in self.chosen
            )
            raise GroundingError(f"which {self.phrase}: {where}?", names)
        return self.candidates[0].view


def load_model(kind: str, settings: PerceptionSettings) -> tuple[Any, Any]:
    """(model, processor) for `kind` from `[perception] model` (a local directory or hub id)."""
    model_cls, proc_cls, example = MODELS[kind]
    ref = settings.model.strip()
    if not ref:
        raise ModelError(
            f"the {kind} engine needs weights: set [perception] model to a local "
            f"directory or a hub id such as {example}"
        )
    path = Path(ref).expanduser()
    looks_local = path.exists() or ref.startswith((".", "/", "~")) or ref.count("/") != 1
    if looks_local and not path.is_dir():
        raise ModelError(
            f"model directory {path} not found; download {example} (or another "
            f"{kind} model) there, or fix [perception] model"
        )
    if importlib.util.find_spec("transformers") is None:
        raise ModelError(f"the {kind} engine needs transformers: pip install transformers")
    transformers = importlib.import_module("transformers")
    source = str(path) if looks_local else ref
    try:
        processor = getattr(transformers, proc_cls).from_pretrained(source)
        model = getattr(transformers, model_cls).from_pretrained(source)
    except (OSError, ValueError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ModelError(
            f"could not load {kind} weights from '{ref}' ({first}); download them "
            "and set [perception] model to that directory"
        ) from None
    model.eval().to(settings.device)
    return model, processor


def nms(boxes: np.ndarray, scores: np.ndarray, iou: float) -> list[int]:
    """Indices of boxes (N x 4, x0 y0 x1 y1) kept by greedy non-maximum suppression, best first."""
    order = list(np.argsort(-scores))
    keep: list[int] = []
    area = np.clip(boxes[:, 2] - boxes[:, 0], 0, None) * np.clip(boxes[:, 3] - boxes[:, 1], 0, None)
    while order:
        i = order.pop(0)
        keep.append(int(i))
        if not order:
            break
        rest = np.array(order)
        x0 = np.maximum(boxes[i, 0], boxes[rest, 0])
        y0 = np.maximum(boxes[i, 1], boxes[rest, 1])
        x1 = np.minimum(boxes[i, 2], boxes[rest, 2])
        y1 = np.minimum(boxes[i, 3], boxes[rest, 3])
        inter = np.clip(x1 - x0, 0, None) * np.clip(y1 - y0, 0, None)
        union = area[i] + area[rest] - inter
        order = [
            int(j) for j, o in zip(rest, inter / np.maximum(union, 1e-9), strict=True) if o <= iou
        ]
    return keep


class OpenVocabDetector:
    """OWLv2 / OWL-ViT / CLIP grounding over tabletop-seg's segments (the Detector protocol)."""

    def __init__(
        self,
        kind: str,
        settings: PerceptionSettings,
        read: Callable[[], object],
        camera: CameraModel,
        model: Any = None,
        processor: Any = None,
    ) -> None:
        if kind not in MODELS:
            known = ", ".join(MODELS)
            raise EngineError(f"unknown open-vocabulary engine '{kind}'; known: {known}")
        self.name = kind
        self.settings = settings
        self.camera = camera
        self._read = read
        self.segmenter = TabletopSegmenter(read, camera, settings)
        if model is None:
            model, processor = load_model(kind, settings)
        self.model, self.processor = model, processor
        self.queries: tuple[str, ...] = ()
        self.model_seconds = 0.0
        """Time spent in the model (processor included), summed over calls."""

    # ------------------------------------------------------------------ Detector protocol

    def expect(self, phrases: Sequence[str]) -> None:
        """The object phrases of the step about to run: observe() looks for these."""
        self.queries = tuple(dict.fromkeys(p.strip() for p in phrases if p.strip()))

    def observe(self) -> Observation:
        frame = self._read()
        return self.observe_frame(frame.rgb, frame.depth)  # type: ignore[attr-defined]

    def observe_frame(self, rgb: np.ndarray, depth: np.ndarray) -> Observation:
        obs = self.segmenter.observe_frame(rgb, depth)
        if not self.queries:
            return obs
        views = {v.name: v for v in obs.objects}
        for match in self.match(self.queries, rgb, depth, obs):
            for c in match.chosen:
                views[c.view.name] = dataclasses.replace(
                    c.view,
                    label=match.phrase,
                    attributes={**c.view.attributes, "query": match.phrase, "score": c.score},
                )
        return dataclasses.replace(obs, objects=tuple(views.values()))

    def locate(self, phrase: str) -> ObjectView:
        """The one object `phrase` means in a fresh frame; GroundingError when none or several."""
        frame = self._read()
        rgb, depth = frame.rgb, frame.depth  # type: ignore[attr-defined]
        obs = self.segmenter.observe_frame(rgb, depth)
        return self.match([phrase], rgb, depth, obs)[0].view()

    # ------------------------------------------------------------------ matching

    def match(
        self, phrases: Sequence[str], rgb: np.ndarray, depth: np.ndarray, obs: Observation
    ) -> list[Match]:
        t = time.perf_counter()
        seg = self.segmenter.last
        assert seg is not None
        if self.name == "clip":
            out = self._match_clip(list(phrases), rgb, seg, obs)
        else:
            out = self._match_owl(list(phrases), rgb, depth, seg, obs)
        self.model_seconds += time.perf_counter() - t
        return out

    def detect_boxes(
        self, phrases: list[str], rgb: np.ndarray
    ) -> list[tuple[np.ndarray, np.ndarray]]:
        """OWL: per phrase, (boxes N x 4, image pixels; scores N) above the threshold, after NMS."""
        import torch
        from PIL import Image

        h, w = rgb.shape[:2]
        inputs = self.processor(
            text=[phrases], images=Image.fromarray(rgb), return_tensors="pt", truncation=True
        )
        inputs = {k: v.to(self.settings.device) for k, v in inputs.items()}
        with torch.no_grad():
            out = self.model(**inputs)
        scores = torch.sigmoid(out.logits[0]).float().cpu().numpy()  # patches x phrases
        cxcywh = out.pred_boxes[0].float().cpu().numpy()
        # OWLv2 pads the image to a square (bottom/right) before resizing; OWL-ViT stretches it.
        sx, sy = (max(h, w), max(h, w)) if self.name == "owlv2" else (w, h)
        cx, cy, bw, bh = cxcywh.T
        boxes = np.stack(
            [(cx - bw / 2) * sx, (cy - bh / 2) * sy, (cx + bw / 2) * sx, (cy + bh / 2) * sy], axis=1
        )
        boxes = np.clip(boxes, 0, [w, h, w, h])
        result = []
        for q in range(len(phrases)):
            sel = np.nonzero(scores[:, q] >= self.settings.score_threshold)[0]
            keep = sel[nms(boxes[sel], scores[sel, q], self.settings.nms_iou)] if len(sel) else sel
            result.append((boxes[keep], scores[keep, q]))
        return result

    def _match_owl(
        self,
        phrases: list[str],
        rgb: np.ndarray,
        depth: np.ndarray,
        seg: Segmentation,
        obs: Observation,
    ) -> list[Match]:
        out = []
        for phrase, (boxes, scores) in zip(phrases, self.detect_boxes(phrases, rgb), strict=True):
            best: dict[str, Candidate] = {}
            for box, score in zip(boxes, scores, strict=True):
                view = box_to_view(box, seg, obs, self.camera, depth, phrase)
                if view is not None and (view.name not in best or best[view.name].score < score):
                    x0, y0, x1, y1 = (float(b) for b in box)
                    best[view.name] = Candidate(float(score), view, (x0, y0, x1, y1))
            cands = tuple(sorted(best.values(), key=lambda c: -c.score))
            out.append(Match(phrase, cands, self.settings.ambiguity_ratio))
        return out

    def _match_clip(
        self, phrases: list[str], rgb: np.ndarray, seg: Segmentation, obs: Observation
    ) -> list[Match]:
        import torch
        from PIL import Image

        views = list(obs.objects)
        if not views:
            return [Match(p, (), self.settings.ambiguity_ratio) for p in phrases]
        crops = [Image.fromarray(crop(rgb, sg.vs, sg.us)) for sg in seg.segments]
        inputs = self.processor(
            text=phrases, images=crops, return_tensors="pt", padding=True, truncation=True
        )
        inputs = {k: v.to(self.settings.device) for k, v in inputs.items()}
        with torch.no_grad():
            out = self.model(**inputs)
        text = torch.nn.functional.normalize(out.text_embeds, dim=-1)
        image = torch.nn.functional.normalize(out.image_embeds, dim=-1)
        cosine = (text @ image.T).float().cpu().numpy()  # phrases x segments
        probs = out.logits_per_text.softmax(dim=-1).float().cpu().numpy()
        result = []
        for q, phrase in enumerate(phrases):
            ok = np.nonzero(cosine[q] >= self.settings.clip_min_score)[0]
            cands = sorted(
                (Candidate(float(probs[q, k]), views[k]) for k in ok), key=lambda c: -c.score
            )
            result.append(Match(phrase, tuple(cands), self.settings.ambiguity_ratio))
        return result


def box_to_view(
    box: np.ndarray,
    seg: Segmentation,
    obs: Observation,
    camera: CameraModel,
    depth: np.ndarray,
    phrase: str,
) -> ObjectView | None:
    """The object an image box shows: the segment it covers, else the above-table pixels in it
    deprojected (None when the box holds nothing standing on the table)."""
    h, w = seg.labels.shape
    u0, v0 = int(max(0, np.floor(box[0]))), int(max(0, np.floor(box[1])))
    u1, v1 = int(min(w, np.ceil(box[2]))), int(min(h, np.ceil(box[3])))
    if u1 <= u0 or v1 <= v0:
        return None
    inside = seg.labels[v0:v1, u0:u1]
    counts = np.bincount(inside.ravel(), minlength=len(seg.segments) + 1)
    counts[0] = 0
    if counts.any():
        k = int(np.argmax(counts))
        if counts[k] >= SEGMENT_COVER * seg.segments[k - 1].size:
            return obs.objects[k - 1]
    vs, us = np.nonzero(seg.above[v0:v1, u0:u1])
    if len(vs) < 10:
        return None
    vs, us = vs + v0, us + u0
    geo = describe_points(camera.deproject(us, vs, depth[vs, us]))
    return ObjectView(
        name=f"{phrase.replace(' ', '_')}_at_{(u0 + u1) // 2}_{(v0 + v1) // 2}",
        label=phrase,
        category="object",
        color="",
        position=geo["position"],
        aabb_min=geo["aabb_min"],
        aabb_max=geo["aabb_max"],
        yaw=float(geo["yaw"]),
        attributes={"pixels": int(len(vs)), "container": False},
    )


def crop(rgb: np.ndarray, vs: np.ndarray, us: np.ndarray) -> np.ndarray:
    """The segment's bounding box, grown by CROP_MARGIN (at least 4 px) on every side."""
    h, w = rgb.shape[:2]
    v0, v1, u0, u1 = vs.min(), vs.max() + 1, us.min(), us.max() + 1
    mv, mu = max(4, int((v1 - v0) * CROP_MARGIN)), max(4, int((u1 - u0) * CROP_MARGIN))
    out = rgb[max(0, v0 - mv) : min(h, v1 + mv), max(0, u0 - mu) : min(w, u1 + mu)]
    return np.ascontiguousarray(out)


def make_open_vocab(
    kind: str, settings: PerceptionSettings, read: Callable[[], object], camera: CameraModel
) -> OpenVocabDetector:
    return OpenVocabDetector(kind, settings, read, camera)
