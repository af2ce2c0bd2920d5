"""Read a printed letter off a block's top face (letter blocks), with OpenCV only.

The top face's pixels are rectified through the homography from its world outline (a square of
GLYPH_PX) to the image, the dark marks on it are cut out by Otsu's threshold, and the mark is
compared with every capital letter drawn in a few sans-serif fonts, in each of the eight ways a
square face can be turned or mirrored (a block's face may show its letter turned any way, and a
texture may be mirrored). The result is a probability per letter, or None when the face carries
no mark.
"""

from __future__ import annotations

import string
from functools import lru_cache

import cv2
import numpy as np

GLYPH_PX = 48
"""Side of the rectified top face, pixels."""
NORM_PX = 20
"""Side of the square a mark and the templates are scaled into for comparison."""
MARGIN = 0.1
"""Fraction of the face cut off at each edge (its rim, its shading)."""
MIN_INK, MAX_INK = 0.03, 0.5
"""A mark covers between these fractions of the face."""
MIN_CONTRAST = 40
"""Grey levels between the mark and the face around it."""
SHARPNESS = 40.0
"""How sharply the probabilities follow the template overlap (a softmax temperature, 1/overlap)."""
HOLE_BONUS = 0.1
"""Overlap added to a letter whose holes agree with the mark's (P and F overlap a lot; P has a
hole, F none)."""
FONTS = (cv2.FONT_HERSHEY_SIMPLEX, cv2.FONT_HERSHEY_DUPLEX, cv2.FONT_HERSHEY_TRIPLEX)
LETTERS = string.ascii_uppercase


def _normalise(mask: np.ndarray) -> np.ndarray | None:
    """The mark's bounding box scaled (aspect kept) into a NORM_PX square, float 0..1."""
    ys, xs = np.nonzero(mask)
    if len(xs) < 4:
        return None
    crop = mask[ys.min() : ys.max() + 1, xs.min() : xs.max() + 1].astype(np.float32)
    h, w = crop.shape
    scale = (NORM_PX - 2) / max(h, w)
    size = (max(1, round(w * scale)), max(1, round(h * scale)))
    small = cv2.resize(crop, size, interpolation=cv2.INTER_AREA)
    out = np.zeros((NORM_PX, NORM_PX), np.float32)
    y0, x0 = (NORM_PX - small.shape[0]) // 2, (NORM_PX - small.shape[1]) // 2
    out[y0 : y0 + small.shape[0], x0 : x0 + small.shape[1]] = small
    return cv2.GaussianBlur(out, (3, 3), 0)


def _has_hole(mask: np.ndarray) -> bool:
    """Whether a mark encloses background (A, P, R, O do; F, H, T do not)."""
    padded = np.pad(mask.astype(np.uint8), 2)
    n, _ = cv2.connectedComponents((padded == 0).astype(np.uint8), connectivity=4)
    return n > 2


@lru_cache(maxsize=1)
def _holes() -> dict[str, bool]:
    return {letter: _has_hole(temps[0] > 0.5) for letter, temps in templates().items()}


@lru_cache(maxsize=1)
def templates() -> dict[str, list[np.ndarray]]:
    """Every capital letter, normalised, in each font."""
    out: dict[str, list[np.ndarray]] = {}
    for letter in LETTERS:
        for font in FONTS:
            img = np.zeros((96, 96), np.uint8)
            cv2.putText(img, letter, (14, 80), font, 2.6, 255, 9, cv2.LINE_AA)
            norm = _normalise(img > 127)
            if norm is not None:
                out.setdefault(letter, []).append(norm)
    return out


def _turns(mask: np.ndarray) -> list[np.ndarray]:
    """The eight rotations and reflections of a square mask."""
    out = []
    for m in (mask, mask[:, ::-1]):
        for k in range(4):
            out.append(np.rot90(m, k))
    return out


def _overlap(a: np.ndarray, b: np.ndarray) -> float:
    return float(2 * (a * b).sum() / max(a.sum() + b.sum(), 1e-6))


def rectify(gray: np.ndarray, uv: np.ndarray, xy: np.ndarray) -> np.ndarray | None:
    """The top face as a GLYPH_PX square: `uv` its pixels (N x 2, u right, v down) and `xy` their
    world points (N x 2), related by the homography of a plane."""
    if len(xy) < 30:
        return None
    (cx, cy), (w, h), angle = cv2.minAreaRect(xy.astype(np.float32))
    if min(w, h) <= 0:
        return None
    a = np.deg2rad(angle)
    c, s = np.cos(a), np.sin(a)
    d = xy - (cx, cy)
    local = np.stack([(d[:, 0] * c + d[:, 1] * s) / w, (-d[:, 0] * s + d[:, 1] * c) / h], axis=1)
    local = (local + 0.5) * GLYPH_PX
    H, _ = cv2.findHomography(local.astype(np.float32), uv.astype(np.float32), 0)
    if H is None:
        return None
    return cv2.warpPerspective(
        gray, H, (GLYPH_PX, GLYPH_PX), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP
    )


def ink(face: np.ndarray) -> np.ndarray | None:
    """The dark mark on a rectified face (bool mask), or None when there is none."""
    m = round(MARGIN * GLYPH_PX)
    inner = face[m:-m, m:-m]
    t, mask = cv2.threshold(inner, 0, 255, cv2.THRESH_BINARY_INV + cv2.THRESH_OTSU)
    dark = mask > 0
    share = float(dark.mean())
    if not MIN_INK <= share <= MAX_INK:
        return None
    if float(inner[~dark].mean()) - float(inner[dark].mean()) < MIN_CONTRAST:
        return None
    return dark


def read_letter(face: np.ndarray) -> dict[str, float] | None:
    """Probability per capital letter of the mark on a rectified face; None: no mark."""
    dark = ink(face)
    if dark is None:
        return None
    seen = [n for n in (_normalise(t) for t in _turns(dark)) if n is not None]
    if not seen:
        return None
    hole = _has_hole(dark)
    scores = {
        letter: max(_overlap(s, t) for s in seen for t in temps)
        + (HOLE_BONUS if _holes()[letter] == hole else 0.0)
        for letter, temps in templates().items()
    }
    best = max(scores.values())
    weights = {k: float(np.exp(SHARPNESS * (v - best))) for k, v in scores.items()}
    total = sum(weights.values())
    return {k: w / total for k, w in weights.items()}
