"""The object catalog (catalog.toml): the facts pfea knows about each object, as data."""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

CATALOG_PATH = Path(__file__).with_name("catalog.toml")
SHAPES = {
    "box",
    "prism",
    "cylinder",
    "sphere",
    "ellipsoid",
    "capsule",
    "compound",
    "bowl",
    "tray",
    "plate",
}
CATEGORY_WORDS = {
    "letter": ("letter", "letters", "letter block", "letter blocks"),
    "block": ("block", "blocks", "cube", "cubes", "object", "objects", "shape", "shapes"),
    "bowl": ("bowl", "bowls"),
    "fruit": ("fruit", "fruits", "food"),
    "plate": ("plate", "plates", "dish", "dishes"),
    "snack": ("snack", "snacks"),
    "daily": (
        "daily-use item",
        "daily-use items",
        "daily use item",  # how Whisper writes it
        "daily use items",
        "daily item",
        "daily items",
        "toiletries",
        "item",
        "items",
    ),
    "tool": ("tool", "tools"),
    "box": ("box", "boxes"),
    "stationery": (
        "stationery",
        "office supplies",
        "desk item",
        "desk items",
        "office item",
        "office items",
    ),
}


class CatalogError(ValueError):
    pass


@dataclass(frozen=True)
class Entry:
    name: str
    label: str
    category: str
    color: str
    shape: str
    rgb: tuple[float, float, float]
    dims: dict[str, Any]
    sides: int | None = None
    letter: str | None = None
    symmetric: bool | None = None
    container: bool = False
    fixture: bool = False
    """Part of the furniture (a desk mat): static, never picked, not reported as an object."""
    aliases: tuple[str, ...] = ()
    tags: tuple[str, ...] = ()
    """What it is for / like ('edible', 'bathroom', 'curve'): the words of [tags]."""
    supports: bool = False
    """Something can be set on top of it (blocks, a bar of soap); not a bag, not a fruit."""
    tolerance: float = 0.0
    """Relative spread of real examples' sizes for recognition (0: its category's, from
    [recognition] tolerance)."""
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def footprint_m(self) -> tuple[float, float]:
        """Full extents in x, y (local frame) — for layout."""
        d = self.dims
        if self.shape in ("box", "tray"):
            return (d["size"][0], d["size"][1])
        if self.shape in ("prism", "cylinder", "sphere", "bowl", "plate"):
            r = d["radius"]
            return (2 * r, 2 * r)
        if self.shape == "ellipsoid":
            return (2 * d["size"][0], 2 * d["size"][1])
        if self.shape == "capsule":
            return (d["length"] + 2 * d["radius"], 2 * d["radius"])
        xs = [abs(px) + w / 2 for px, _, _, w, _, _ in d["parts"]]
        ys = [abs(py) + ln / 2 for _, py, _, _, ln, _ in d["parts"]]
        return (2 * max(xs), 2 * max(ys))

    @property
    def volume_m3(self) -> float:
        """Nominal volume from the catalog's dimensions (what 'the biggest' compares)."""
        d = self.dims
        if self.shape in ("box", "tray"):
            x, y, z = d["size"]
            return float(x * y * z)
        if self.shape == "prism":
            n, r = d["sides"], d["radius"]
            return float(0.5 * n * r * r * math.sin(2 * math.pi / n) * d["height"])
        if self.shape in ("cylinder", "bowl", "plate"):
            return float(math.pi * d["radius"] ** 2 * d["height"])
        if self.shape == "sphere":
            return float(4 / 3 * math.pi * d["radius"] ** 3)
        if self.shape == "ellipsoid":
            a, b, c = d["size"]
            return float(4 / 3 * math.pi * a * b * c)
        if self.shape == "capsule":
            r = d["radius"]
            return float(math.pi * r * r * d["length"] + 4 / 3 * math.pi * r**3)
        return float(sum(w * ln * h for _, _, _, w, ln, h in d.get("parts", ())))

    def attributes(self) -> dict[str, Any]:
        a: dict[str, Any] = {"container": self.container, "shape": self.shape}
        a["tags"] = self.tags
        a["supports"] = self.supports or self.container
        if self.fixture:
            a["fixture"] = True
        if self.sides is not None:
            a["sides"] = self.sides
            a["corners"] = self.sides
        if self.letter is not None:
            a["letter"] = self.letter
        if self.symmetric is not None:
            a["symmetric"] = self.symmetric
        a["size_m"] = round(max(self.footprint_m), 3)
        a["volume_m3"] = self.volume_m3
        return a


_KNOWN = {
    "label",
    "category",
    "color",
    "shape",
    "sides",
    "letter",
    "symmetric",
    "container",
    "fixture",
    "aliases",
    "tags",
    "supports",
    "size",
    "radius",
    "height",
    "length",
    "parts",
    "wall",
    "tolerance",
}


def _entry(name: str, raw: dict[str, Any], colors: dict[str, list[float]]) -> Entry:
    unknown = set(raw) - _KNOWN
    if unknown:
        raise CatalogError(f"catalog object '{name}': unknown field(s) {sorted(unknown)}")
    for key in ("label", "category", "color", "shape"):
        if key not in raw:
            raise CatalogError(f"catalog object '{name}' needs '{key}'")
    if raw["shape"] not in SHAPES:
        raise CatalogError(
            f"catalog object '{name}': shape '{raw['shape']}' is not one of {sorted(SHAPES)}"
        )
    if raw["color"] not in colors:
        raise CatalogError(f"catalog object '{name}': colour '{raw['color']}' is not in [colors]")
    dims: dict[str, Any] = {
        k: raw[k] for k in ("size", "radius", "height", "length", "parts", "wall") if k in raw
    }
    sides = raw.get("sides")
    if raw["shape"] == "prism" and sides is None:
        raise CatalogError(f"catalog object '{name}': a prism needs 'sides'")
    if raw["shape"] == "prism":
        dims["sides"] = sides
    return Entry(
        name=name,
        label=raw["label"],
        category=raw["category"],
        color=raw["color"],
        shape=raw["shape"],
        rgb=tuple(colors[raw["color"]]),  # type: ignore[arg-type]
        dims=dims,
        sides=sides,
        letter=raw.get("letter"),
        symmetric=raw.get("symmetric"),
        container=bool(raw.get("container", False)),
        fixture=bool(raw.get("fixture", False)),
        aliases=tuple(raw.get("aliases", ())),
        tags=tuple(raw.get("tags", ())),
        supports=bool(raw.get("supports", False)),
        tolerance=float(raw.get("tolerance", 0.0)),
    )


def _read(path: Path) -> dict[str, Any]:
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise CatalogError(f"{path}: {exc}") from None


def load_catalog(path: Path = CATALOG_PATH) -> dict[str, Entry]:
    data = _read(path)
    colors = data.get("colors", {})
    objects = data.get("objects", {})
    known_tags = set(data.get("tags", {}))
    entries = {name: _entry(name, raw, colors) for name, raw in objects.items()}
    for e in entries.values():
        unknown = set(e.tags) - known_tags
        if unknown:
            raise CatalogError(f"catalog object '{e.name}': tags {sorted(unknown)} not in [tags]")
    return entries


@lru_cache(maxsize=1)
def catalog() -> dict[str, Entry]:
    return load_catalog()


@lru_cache(maxsize=1)
def recognition_table(path: Path = CATALOG_PATH) -> dict[str, Any]:
    """The [recognition] table: how much sizes vary per category (see knowledge/appearance)."""
    return dict(_read(path).get("recognition", {}))


@lru_cache(maxsize=1)
def tag_phrases(path: Path = CATALOG_PATH) -> dict[str, str]:
    """Phrase -> tag, from the catalog's [tags] table ('eat' -> 'edible')."""
    return {ph: tag for tag, phrases in _read(path).get("tags", {}).items() for ph in phrases}


def get(name: str) -> Entry:
    cat = catalog()
    if name not in cat:
        raise CatalogError(f"unknown object '{name}'; known: {', '.join(sorted(cat))}")
    return cat[name]


def is_fixture(name: str) -> bool:
    """Is `name` part of the rig, not an object (the desk mat: the table, to the camera)?"""
    entry = catalog().get(name)
    return bool(entry and entry.fixture)
