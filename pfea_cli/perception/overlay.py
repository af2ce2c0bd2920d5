"""Drawing on camera images: what perception found (boxes, outlines, labels, 3D positions) and
a caption band — for `pfea snapshot` and the episode videos. Pure functions on RGB arrays."""

from __future__ import annotations

import textwrap
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from pfea_cli.messages import ObjectView
from pfea_cli.perception.camera import CameraModel

FONT = cv2.FONT_HERSHEY_SIMPLEX
NAMED_RGB = {
    "red": (220, 40, 40),
    "green": (40, 170, 60),
    "blue": (40, 90, 220),
    "yellow": (230, 200, 30),
    "orange": (240, 140, 30),
    "purple": (150, 60, 180),
    "pink": (240, 120, 170),
    "brown": (140, 90, 50),
    "white": (235, 235, 235),
    "black": (30, 30, 30),
    "grey": (128, 128, 128),
    "gray": (128, 128, 128),
}
"""How a colour word is drawn (a swatch next to the label); others are drawn grey."""
SOURCE_RGB = (255, 215, 0)
TARGET_RGB = (255, 0, 255)
PLAIN_RGB = (0, 255, 255)


@dataclass(frozen=True)
class Box:
    """One object as drawn: its label and pixel box (u0, v0, u1, v1), clipped to the image."""

    name: str
    label: str
    box: tuple[int, int, int, int]
    role: str = ""
    """'source' (an instruction moves it), 'target' (it is where something goes) or ''."""


def pixel_box(camera: CameraModel, view: ObjectView) -> tuple[int, int, int, int] | None:
    """The image rectangle the object's 3D box projects to; None when it is behind the camera."""
    lo, hi = view.aabb_min, view.aabb_max
    corners = np.array(
        [(x, y, z) for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    )
    uvz = camera.project(corners)
    if np.any(uvz[:, 2] <= 0):
        return None
    w, h = camera.intrinsics.width, camera.intrinsics.height
    u0, v0 = np.clip(uvz[:, :2].min(axis=0), 0, (w - 1, h - 1))
    u1, v1 = np.clip(uvz[:, :2].max(axis=0), 0, (w - 1, h - 1))
    return int(round(u0)), int(round(v0)), int(round(u1)), int(round(v1))


def draw_detections(
    rgb: np.ndarray,
    views: Sequence[ObjectView],
    camera: CameraModel,
    roles: dict[str, str] | None = None,
) -> tuple[np.ndarray, list[Box]]:
    """`rgb` with each object's box (a container's footprint outline too), label, colour swatch
    and 3D position; `roles` (name -> 'source' | 'target') thickens what an instruction means.
    Labels go where they cover no other label and no other box, when there is such a place."""
    out = np.ascontiguousarray(rgb.copy())
    boxes = []
    for view in views:
        box = pixel_box(camera, view)
        if box is None:
            continue
        role = (roles or {}).get(view.name, "")
        colour = {"source": SOURCE_RGB, "target": TARGET_RGB}.get(role, PLAIN_RGB)
        cv2.rectangle(out, box[:2], box[2:], colour, 3 if role else 1, cv2.LINE_AA)
        _outline(out, camera, view, colour)
        boxes.append((Box(view.name, view.label, box, role), view, colour))
    all_boxes = [b.box for b, _, _ in boxes]
    labels: list[Rect] = []
    for drawn, view, colour in boxes:
        x, y, z = view.position
        lines = [view.label, f"({x:+.2f}, {y:+.2f}, {z:+.2f}) m"]
        swatch = NAMED_RGB.get(view.color, NAMED_RGB["grey"])
        others = [b for b in all_boxes if b != drawn.box]
        labels.append(_tag(out, lines, drawn.box, colour, swatch, others, labels))
    return out, [b for b, _, _ in boxes]


def _outline(img: np.ndarray, camera: CameraModel, view: ObjectView, colour: tuple) -> None:
    """A container's footprint (perception's outline of its rim), projected at its top."""
    footprint = view.attributes.get("footprint")
    if not footprint or len(footprint) < 3:
        return
    pts = np.array([(x, y, view.aabb_max[2]) for x, y in footprint])
    uvz = camera.project(pts)
    if np.any(uvz[:, 2] <= 0):
        return
    poly = np.round(uvz[:, :2]).astype(np.int32).reshape(-1, 1, 2)
    cv2.polylines(img, [poly], True, colour, 1, cv2.LINE_AA)


Rect = tuple[int, int, int, int]


def _tag(
    img: np.ndarray,
    lines: list[str],
    box: Rect,
    colour: tuple,
    swatch: tuple,
    boxes: list[Rect],
    labels: list[Rect],
) -> Rect:
    """Label lines in a dark box next to `box` (above, below, right or left; inside a big one),
    where it covers the least of the other boxes and labels and sits nearer its own box than
    any other (so it reads as this object's). Returns the rectangle it took."""
    scale, thick, pad = 0.38, 1, 3
    sizes = [cv2.getTextSize(t, FONT, scale, thick)[0] for t in lines]
    line_h = max(h for _, h in sizes) + 4
    w = max(w for w, _ in sizes) + 2 * pad + line_h
    h = line_h * len(lines) + pad
    H, W = img.shape[:2]
    u0, v0, u1, v1 = box
    spots = [(u0, v0 - h), (u1 - w, v0 - h), (u0, v1 + 1), (u1 - w, v1 + 1), (u1 + 2, v0),
             (u0 - w - 2, v0), (u1 + 2, v1 - h), (u0 - w - 2, v1 - h)]  # fmt: skip
    if u1 - u0 > w + 8 and v1 - v0 > 2 * h:  # a big box (a tray, a plate) holds its label
        spots.append((u0 + 4, v0 + 4))
    inside = [(x, y) for x, y in spots if 0 <= x <= W - w and 0 <= y <= H - h]
    inside = inside or [(max(0, min(u0, W - w)), max(0, min(v0, H - h)))]

    def cost(spot: tuple[int, int]) -> float:
        rect = (*spot, spot[0] + w, spot[1] + h)
        own = _centre_gap(rect, box)
        misleading = sum(_centre_gap(rect, b) < own for b in boxes)
        covered = sum(_overlap(rect, b) for b in boxes) + 10 * sum(
            _overlap(rect, t) for t in labels
        )
        return covered + 5000 * misleading

    x, y = min(inside, key=cost)
    roi = img[y : y + h, x : x + w]
    roi[:] = (roi * 0.35).astype(img.dtype)
    cv2.rectangle(img, (x + pad, y + pad), (x + pad + line_h - 4, y + line_h), swatch, -1)
    cv2.rectangle(img, (x + pad, y + pad), (x + pad + line_h - 4, y + line_h), colour, 1)
    for k, text in enumerate(lines):
        org = (x + pad + line_h, y + (k + 1) * line_h)
        cv2.putText(img, text, org, FONT, scale, (255, 255, 255), thick, cv2.LINE_AA)
    return x, y, x + w, y + h


def _centre_gap(a: Rect, b: Rect) -> float:
    """Distance between the rectangles' centres, pixels."""
    return float(np.hypot((a[0] + a[2] - b[0] - b[2]) / 2, (a[1] + a[3] - b[1] - b[3]) / 2))


def _overlap(a: Rect, b: Rect) -> int:
    """Pixels the two rectangles share."""
    return max(0, min(a[2], b[2]) - max(a[0], b[0])) * max(0, min(a[3], b[3]) - max(a[1], b[1]))


def caption_band(img: np.ndarray, text: str, max_lines: int = 2) -> np.ndarray:
    """`img` with `text` in white on a dark band across its top, wrapped to the width."""
    out = np.ascontiguousarray(img.copy())
    if not text:
        return out
    scale = max(0.35, min(0.6, img.shape[1] / 1100))
    char_w = cv2.getTextSize("n", FONT, scale, 1)[0][0]
    lines = textwrap.wrap(text, max(10, (img.shape[1] - 12) // max(char_w, 1)))
    if len(lines) > max_lines:
        lines = lines[:max_lines]
        lines[-1] = lines[-1][: max(0, len(lines[-1]) - 3)] + "..."
    line_h = cv2.getTextSize("Ag", FONT, scale, 1)[0][1] + 8
    band = out[: line_h * len(lines) + 6]
    band[:] = (band * 0.3).astype(out.dtype)
    for k, line in enumerate(lines):
        org = (6, (k + 1) * line_h)
        cv2.putText(out, line, org, FONT, scale, (255, 255, 255), 1, cv2.LINE_AA)
    return out


def legend(img: np.ndarray, lines: Iterable[str]) -> np.ndarray:
    """`img` with a band of text lines under it (what an instruction grounds to), each wrapped
    to the width."""
    scale = 0.42
    char_w = cv2.getTextSize("n", FONT, scale, 1)[0][0]
    width = max(10, (img.shape[1] - 12) // max(char_w, 1))
    lines = [part for line in lines for part in textwrap.wrap(line, width, subsequent_indent="  ")]
    if not lines:
        return img
    line_h = cv2.getTextSize("Ag", FONT, scale, 1)[0][1] + 8
    band = np.full((line_h * len(lines) + 8, img.shape[1], 3), 30, np.uint8)
    for k, line in enumerate(lines):
        cv2.putText(band, line, (6, (k + 1) * line_h), FONT, scale, (255, 255, 255), 1, cv2.LINE_AA)
    return np.vstack([img, band])
