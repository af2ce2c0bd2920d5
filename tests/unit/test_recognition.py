"""Recognition from measurements (no simulator): the catalog's looks, scoring, naming a frame's
segments together, reading a printed letter, the taught-objects file and the teaching phrase."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from pfea_cli.knowledge.appearance import IRREGULAR, ROUND, appearance
from pfea_cli.knowledge.catalog import catalog, get
from pfea_cli.language.teaching import teach_request
from pfea_cli.perception import glyph
from pfea_cli.perception.measure import COLOURS, Measurement, colour_histogram, colour_words
from pfea_cli.perception.recognize import (
    FILL_SEEN,
    ROUND_FLAT_M,
    ROUND_TOP_SEEN,
    assign,
    catalog_candidates,
    read,
)
from pfea_cli.perception.taught import Features, Taught, TeachError, UserCatalog
from pfea_cli.perception.teach import catalog_name, pick_alone


def test_appearance_from_the_catalog_dimensions():
    tri = appearance(get("triangle_block"))  # circumradius 27 mm: side 46.8 mm, height 40.5 mm
    assert tri.corners == 3 and tri.long_m == pytest.approx(0.0468, abs=5e-4)
    assert tri.short_m == pytest.approx(0.0405, abs=5e-4) and tri.fill == pytest.approx(0.5, 0.01)
    hammer = appearance(get("hammer"))  # handle from -75 mm to the head's far side at +99 mm
    assert hammer.long_m == pytest.approx(0.174, abs=1e-3) and hammer.short_m == 0.07
    assert hammer.corners == IRREGULAR and 0.4 < hammer.fill < 0.55
    apple, box, bowl = appearance(get("apple")), appearance(get("box")), appearance(get("bowl"))
    assert apple.corners == ROUND and not apple.flat_top and not apple.hollow
    assert box.hollow and box.corners == 4 and bowl.hollow and bowl.corners == ROUND
    assert appearance(get("letter_a")).glyph and not appearance(get("red_block")).glyph
    assert appearance(get("apple")).tolerance > appearance(get("red_block")).tolerance


def _as_seen(name: str, letter: str | None = None) -> Measurement:
    """What the camera would measure of catalog object `name` (the model recognition assumes)."""
    e, look = get(name), appearance(get(name))
    flat = look.flat_top or look.short_m < ROUND_FLAT_M
    bias = ROUND_TOP_SEEN if not look.flat_top else (1.0, 1.0)
    letters = None
    if letter:
        letters = {ch: (0.9 if ch == letter else 0.1 / 25) for ch in glyph.LETTERS}
    return Measurement(
        pixels=1000,
        long_m=look.long_m * bias[0],
        short_m=look.short_m * bias[1],
        height_m=look.height_m,
        corners=look.corners if look.corners > 0 and flat else 0,
        flat_top=flat,
        fill=look.fill * FILL_SEEN,
        hollow=look.hollow,
        colours={e.color: 1.0} if not letter else {e.color: 0.85, "black": 0.15},
        letter=letters,
    )


@pytest.mark.parametrize(
    "name", [n for n, e in catalog().items() if not e.fixture and n not in ("plate", "white_plate")]
)
def test_every_catalog_object_reads_as_itself(name):
    # (The white plate and the plain plate differ only by 10 % in size: tested below.)
    reading = read(_as_seen(name, get(name).letter), catalog_candidates())
    best, p = reading.ranked[0]
    assert best == name, reading.ranked[:3]
    assert p > 0.5


def test_close_sizes_are_told_apart_and_far_ones_are_unknown():
    plate = read(_as_seen("plate"), catalog_candidates()).ranked
    assert plate[0][0] == "plate" and plate[1][0] == "white_plate"
    odd = Measurement(900, 0.31, 0.02, 0.2, 0, False, 0.3, False, {"purple": 1.0})
    assert read(odd, catalog_candidates()).ranked[0][1] < 0.01  # nothing in the catalog


def test_a_frame_is_named_together():
    cands = catalog_candidates()
    apple = _as_seen("apple")
    small = Measurement(**{**apple.to_json(), "long_m": 0.047, "short_m": 0.042, "height_m": 0.054})
    # On its own the smaller red round thing is an apple too; beside a better apple it is the
    # strawberry.
    assert read(small, cands).ranked[0][0] == "apple"
    verdicts = assign([read(small, cands), read(apple, cands)], 0.5, 0.6)
    assert [v.name for v in verdicts] == ["strawberry", "apple"]
    # Two identical cups: the second is a second cup, not some other thing.
    cup = read(_as_seen("cup"), cands)
    assert [v.name for v in assign([cup, cup], 0.5, 0.6)] == ["cup", "cup"]


def test_close_readings_are_left_unsure_with_both_names():
    cands = catalog_candidates()
    lemon, banana = _as_seen("lemon"), _as_seen("banana")

    def between(t: float) -> Measurement:  # sizes part way from the lemon's to the banana's
        def mix(k: str) -> float:
            return math.exp(
                (1 - t) * math.log(getattr(lemon, k)) + t * math.log(getattr(banana, k))
            )

        sizes = {k: mix(k) for k in ("long_m", "short_m", "height_m")}
        return Measurement(**{**lemon.to_json(), **sizes})

    def odds(t: float) -> float:
        p = dict(read(between(t), cands).ranked)
        return abs(math.log(p["lemon"] / p["banana"]))

    t = min(np.linspace(0, 1, 81), key=odds)
    verdict = assign([read(between(t), cands)], 0.5, 0.6)[0]
    assert verdict.name is None and set(verdict.maybe) == {"lemon", "banana"}
    assert assign([read(between(0.0), cands)], 0.5, 0.6)[0].name == "lemon"


def _face(letter: str, font: int, turn: int, mirror: bool) -> np.ndarray:
    img = np.full((96, 96), 190, np.uint8)
    cv2.putText(img, letter, (20, 78), font, 2.4, 30, 8, cv2.LINE_AA)
    img = np.rot90(img, turn)
    img = img[:, ::-1] if mirror else img
    return cv2.resize(np.ascontiguousarray(img), (glyph.GLYPH_PX, glyph.GLYPH_PX))


@pytest.mark.parametrize("letter", list("AFHPRT"))
def test_a_printed_letter_is_read_turned_or_mirrored(letter):
    for turn, mirror, font in [(0, False, cv2.FONT_HERSHEY_DUPLEX), (1, True, 0), (3, False, 0)]:
        probs = glyph.read_letter(_face(letter, font, turn, mirror))
        assert probs is not None
        assert max(probs, key=lambda k: probs[k]) == letter, (turn, mirror, font)


def test_a_plain_face_has_no_letter():
    assert glyph.read_letter(np.full((glyph.GLYPH_PX, glyph.GLYPH_PX), 180, np.uint8)) is None
    noise = np.random.default_rng(0).integers(170, 190, (glyph.GLYPH_PX, glyph.GLYPH_PX))
    assert glyph.read_letter(noise.astype(np.uint8)) is None


def test_colour_words_per_pixel():
    px = np.array([[220, 30, 30], [240, 130, 160], [250, 140, 20], [128, 80, 40], [210, 175, 115],
                   [240, 220, 40], [40, 170, 50], [30, 190, 205], [40, 75, 220], [140, 50, 180],
                   [240, 240, 235], [130, 130, 135], [15, 15, 15]], np.uint8)  # fmt: skip
    want = ["red", "pink", "orange", "brown", "tan", "yellow", "green", "cyan", "blue", "purple",
            "white", "gray", "black"]  # fmt: skip
    assert [COLOURS[i] for i in colour_words(px)] == want
    assert colour_histogram(px[:2]) == {"red": 0.5, "pink": 0.5}


def _taught(name: str) -> Taught:
    m = _as_seen("stapler")
    return Taught(name, name, "object", "gray", m, Features([0.5, 0.5], b"\x01" * 64), "now")


def test_user_catalog_file_round_trip(tmp_path):
    path = tmp_path / "deep" / "taught.json"
    user = UserCatalog.at(str(path))
    assert user.load() == {}
    user.add(_taught("stapler"))
    user.add(_taught("lucky_coin"))
    again = UserCatalog.at(str(path)).load()
    assert sorted(again) == ["lucky_coin", "stapler"]
    assert again["stapler"].features.descriptors().shape == (2, 32)
    assert again["stapler"].measurement == _as_seen("stapler")
    assert user.forget("stapler") and not user.forget("stapler")
    assert list(UserCatalog.at(str(path)).load()) == ["lucky_coin"]
    path.write_text("{not json")
    with pytest.raises(TeachError, match="not a pfea user catalog"):
        UserCatalog.at(str(path)).load()


def test_taught_names_use_the_catalogs_words():
    assert catalog_name("my stapler") == ("stapler", "stapler")
    assert catalog_name("the clip") == ("binder_clip", "metal clip")
    assert catalog_name("Lucky Coin!") == ("lucky_coin", "lucky coin")
    with pytest.raises(TeachError):
        catalog_name("my")
    with pytest.raises(TeachError, match="nothing on the table"):
        pick_alone([], [])


@pytest.mark.parametrize(
    ("said", "name"),
    [
        ("This is my stapler.", "stapler"),
        ("that's my blue mug, please", "blue mug"),
        ("okay, this one is called Bob", "bob"),
        ("remember this as my lucky coin", "lucky coin"),
        ("call this thing my clip", "clip"),
        ("here is my stapler", "stapler"),
        ("put this in the box", None),
        ("this is heavy", None),
        ("this is done", None),
        ("is this my stapler", None),
    ],
)
def test_teaching_phrases(said, name):
    assert teach_request(said) == name
