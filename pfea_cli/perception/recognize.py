"""Recognition from measurements: which catalog object (or taught one) a segment is, with odds.

Each candidate's look (knowledge/appearance.py: size, outline corners, fill, flat top, hollow,
printed letter; its catalog colour) is scored against a Measurement (measure.py) as a sum of log
likelihoods, one per measured quantity; a fixed UNKNOWN_LOG_LIKELIHOOD stands for "something the
catalog does not list". A softmax gives each segment a ranked list of readings with
probabilities. `assign` then names the segments of one frame together: the catalog lists distinct
things, so a name goes to the segment that fits it best and the others are read again without it
(a second one of the same object stays possible, at DUPLICATE_PRIOR).

No identity from the simulator: only what measure.py measured.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from pfea_cli.knowledge.appearance import IRREGULAR, ROUND, Appearance, appearance
from pfea_cli.knowledge.catalog import Entry, catalog
from pfea_cli.perception.measure import COLOURS, Measurement
from pfea_cli.perception.taught import Features, Taught, hist_distance, keypoint_match

UNKNOWN_LOG_LIKELIHOOD = -10.0
"""Log likelihood of a measurement under "none of the candidates"."""
COLOUR_WEIGHT = 2.5
"""The colour term counts this many times (colour is the most telling measurement)."""
COLOUR_FLOOR = 0.02
MEASURE_REL = 0.04
"""Relative error of a measured extent (the segment's outline vs the object's), on top of the
candidate's own size tolerance."""
MEASURE_ABS_M = 0.003
"""Absolute error of a measured extent (about one depth pixel at 1 m), metres."""
ROUND_TOP_SEEN = (0.94, 0.88)
"""Fraction of a round-topped thing's long and short side the camera sees (its lower half is
hidden under its widest point)."""
LOW_STEP_M = 0.012
"""A segment whose lowest visible point is this far above its floor may rest on something."""
FILL_SIGMA = 0.1
FILL_SEEN = 0.94
"""Fraction of an outline's area the top-view raster of its points covers (its border is lost)."""
ROUND_FLAT_M = 0.05
"""measure.py's top band (6 mm) covers most of the width of a round top narrower than this."""
LETTER_SEEN = 0.9
"""Chance a letter block's letter is read when its top is in view."""
MARK_ON_PLAIN = 0.1
"""Chance a plain thing's top shows a mark read as a letter."""
DUPLICATE_PRIOR = 0.2
"""Odds that a second segment is one more of an object already named in the frame."""
TAUGHT_PRIOR = 1.0
"""Log-odds bonus of a user's taught object (it is on their desk)."""
HIST_WEIGHT = 2.0
"""Weight of log(1 - Bhattacharyya distance) between a taught crop's colours and a segment's."""
KEYPOINT_WEIGHT = 4.0
KEYPOINT_BASE = 0.2
"""Keypoint term: KEYPOINT_WEIGHT * (share of matched ORB descriptors - KEYPOINT_BASE)."""

_NEAR = {
    ("red", "pink"): 0.35,
    ("red", "orange"): 0.3,
    ("red", "brown"): 0.2,
    ("red", "purple"): 0.2,
    ("orange", "tan"): 0.35,
    ("orange", "brown"): 0.35,
    ("orange", "yellow"): 0.3,
    ("yellow", "tan"): 0.3,
    ("yellow", "green"): 0.2,
    ("green", "cyan"): 0.35,
    ("cyan", "blue"): 0.35,
    ("blue", "purple"): 0.35,
    ("purple", "pink"): 0.3,
    ("brown", "tan"): 0.35,
    ("brown", "black"): 0.2,
    ("tan", "white"): 0.2,
    ("white", "gray"): 0.5,
    ("gray", "black"): 0.4,
}


def colour_similarity(a: str, b: str) -> float:
    """How much a pixel of colour word `b` speaks for an object of colour `a` (1 the same)."""
    if a == b:
        return 1.0
    return _NEAR.get((a, b), _NEAR.get((b, a), 0.0))


@dataclass(frozen=True)
class Candidate:
    """Something recognition can name: a catalog object or one the user taught."""

    name: str
    label: str
    category: str
    color: str
    look: Appearance
    letter: str | None = None
    colours: dict[str, float] | None = None
    """A taught object's measured colour histogram (catalog objects: just `color`)."""
    prior: float = 0.0
    """Log-odds bonus."""
    entry: Entry | None = None
    """The catalog entry it is (a taught object may be one the catalog knows)."""
    features: Features | None = None
    """A taught object's crop features."""

    @property
    def measured(self) -> bool:
        """Its look was measured by this camera (taught), not derived from the catalog."""
        return self.features is not None


def catalog_candidates(entries: dict[str, Entry] | None = None) -> list[Candidate]:
    """Every catalog object a camera may see (fixtures are furniture, not objects)."""
    out = []
    for e in (entries or catalog()).values():
        if e.fixture:
            continue
        out.append(
            Candidate(e.name, e.label, e.category, e.color, appearance(e), e.letter, entry=e)
        )
    return out


def taught_candidates(taught: dict[str, Taught]) -> list[Candidate]:
    out = []
    for t in taught.values():
        entry = t.entry()
        label = entry.label if entry is not None else t.label
        category = entry.category if entry is not None else t.category
        colours = t.measurement.colours
        letter = entry.letter if entry is not None else None
        out.append(Candidate(t.name, label, category, t.color, t.look(), letter, colours,
                             TAUGHT_PRIOR, entry, t.features))  # fmt: skip
    return out


def candidates(
    taught: dict[str, Taught], with_catalog: bool = True, entries: dict[str, Entry] | None = None
) -> list[Candidate]:
    """Taught objects, and the catalog's (a taught name replaces the catalog's look of it)."""
    base = catalog_candidates(entries) if with_catalog else []
    return [c for c in base if c.name not in taught] + taught_candidates(taught)


def _size_term(measured: float, expected: float, tolerance: float, bias: float = 1.0) -> float:
    if measured <= 0 or expected <= 0:
        return -8.0
    sigma = math.sqrt(tolerance**2 + MEASURE_REL**2 + (MEASURE_ABS_M / expected) ** 2)
    z = (math.log(measured / expected) - math.log(bias)) / sigma
    return -0.5 * z * z


def _height_term(m: Measurement, look: Appearance) -> float:
    """Its top above its floor, or (when its lowest visible point is well above the floor) its
    visible height: it may rest on something hidden."""
    term = _size_term(m.height_m, look.height_m, look.tolerance)
    if m.low_m > LOW_STEP_M:
        term = max(term, _size_term(m.height_m - m.low_m, look.height_m, look.tolerance))
    return term


def _corner_term(seen: int, expected: int) -> float:
    if expected == ROUND:
        p = 0.75 if seen == 0 else 0.15 / 3 if seen >= 6 else 0.1 / 3
    elif expected == IRREGULAR:
        p = 0.6 if seen == 0 else 0.25 if seen == 4 else 0.15 / 5
    else:
        p = 0.8 if seen == expected else 0.15 if seen == 0 else 0.05 / 5
    return math.log(p)


def _colour_term(m: Measurement, c: Candidate) -> float:
    if c.colours is not None:  # taught: the histograms overlap
        match = sum(
            min(
                m.colours.get(w, 0.0),
                sum(colour_similarity(w, t) * f for t, f in c.colours.items()),
            )
            for w in COLOURS
        )
    else:
        match = sum(f * colour_similarity(c.color, w) for w, f in m.colours.items())
    return COLOUR_WEIGHT * math.log(max(match, COLOUR_FLOOR))


def _letter_term(m: Measurement, c: Candidate) -> float:
    if c.look.glyph and c.letter:
        if m.letter is None:
            return math.log(1 - LETTER_SEEN)
        return math.log(LETTER_SEEN * max(m.letter.get(c.letter, 0.0), 1e-4))
    if m.letter is None:
        return math.log(1 - MARK_ON_PLAIN)
    return math.log(MARK_ON_PLAIN / 26)


def _feature_term(seen: Features | None, c: Candidate) -> float:
    if seen is None or c.features is None:
        return 0.0
    total = HIST_WEIGHT * math.log(max(1.0 - hist_distance(seen, c.features), 0.05))
    share = keypoint_match(seen, c.features)
    if share is not None:
        total += KEYPOINT_WEIGHT * (share - KEYPOINT_BASE)
    return total


def log_likelihood(m: Measurement, c: Candidate, features: Features | None = None) -> float:
    """How well measurement `m` (and crop `features`) fits candidate `c`: a sum of
    per-quantity log likelihoods."""
    look = c.look
    bias = ROUND_TOP_SEEN if not (look.flat_top or c.measured) else (1.0, 1.0)
    fill_seen = 1.0 if c.measured else FILL_SEEN
    total = _size_term(m.long_m, look.long_m, look.tolerance, bias[0])
    total += _size_term(m.short_m, look.short_m, look.tolerance, bias[1])
    total += _height_term(m, look)
    total += _corner_term(m.corners if m.flat_top else 0, look.corners)
    # The top band of a round thing narrower than ROUND_FLAT_M across is as wide as a flat top.
    flat = look.flat_top or (look.short_m < ROUND_FLAT_M and not c.measured)
    total += math.log(0.85 if m.flat_top == flat else 0.15)
    total += -0.5 * ((m.fill - fill_seen * look.fill) / FILL_SIGMA) ** 2
    if look.height_m > 0.025 or m.height_m > 0.025:  # plates are too low to tell
        total += math.log(0.95 if m.hollow == look.hollow else 0.05)
    total += _colour_term(m, c) + _letter_term(m, c) + _feature_term(features, c)
    return total + c.prior


@dataclass
class Reading:
    """What one segment may be: names with probabilities, best first (the rest: unknown)."""

    scores: dict[str, float]
    """Log likelihood (with prior) per candidate name."""
    ranked: list[tuple[str, float]] = field(default_factory=list)

    def rank(self, excluded: dict[str, int] | None = None) -> list[tuple[str, float]]:
        """Probabilities, a name already given to `n` other segments weighted DUPLICATE_PRIOR^n."""
        excluded = excluded or {}
        logs = {
            k: v + excluded.get(k, 0) * math.log(DUPLICATE_PRIOR) for k, v in self.scores.items()
        }
        top = max([*logs.values(), UNKNOWN_LOG_LIKELIHOOD])
        weights = {k: math.exp(v - top) for k, v in logs.items()}
        total = sum(weights.values()) + math.exp(UNKNOWN_LOG_LIKELIHOOD - top)
        return sorted(((k, w / total) for k, w in weights.items()), key=lambda kv: -kv[1])


def read(
    m: Measurement, candidates: Sequence[Candidate], features: Features | None = None
) -> Reading:
    scores = {c.name: log_likelihood(m, c, features) for c in candidates}
    reading = Reading(scores)
    reading.ranked = reading.rank()
    return reading


@dataclass(frozen=True)
class Verdict:
    """What a segment is named after `assign`."""

    name: str | None
    """The confident reading; None when none is."""
    maybe: tuple[str, ...] = ()
    """Close readings when no one is confident (best first)."""
    ranked: tuple[tuple[str, float], ...] = ()
    """Its readings, given what the other segments were named."""


def _confident(ranked: list[tuple[str, float]], min_p: float, ratio: float) -> bool:
    if not ranked or ranked[0][1] < min_p:
        return False
    return len(ranked) < 2 or ranked[1][1] < ratio * ranked[0][1]


def assign(
    readings: Sequence[Reading], min_p: float, ratio: float, fixed: dict[int, str] | None = None
) -> list[Verdict]:
    """Name the segments of one frame together: repeatedly give the most confident reading of a
    segment still unnamed its name, then read the others again with that name taken. `fixed`:
    segments whose name is already known (index -> name)."""
    taken: dict[str, int] = {}
    verdicts: dict[int, Verdict] = {}
    for i, name in (fixed or {}).items():  # kept from the last frame: as sure as it was then
        verdicts[i] = Verdict(name, (), ((name, 1.0),))
        taken[name] = taken.get(name, 0) + 1
    while len(verdicts) < len(readings):
        best: tuple[float, int, list[tuple[str, float]]] | None = None
        for i, r in enumerate(readings):
            if i in verdicts:
                continue
            ranked = r.rank(taken)
            if _confident(ranked, min_p, ratio) and (best is None or ranked[0][1] > best[0]):
                best = (ranked[0][1], i, ranked)
        if best is None:
            break
        _, i, ranked = best
        verdicts[i] = Verdict(ranked[0][0], (), tuple(ranked[:3]))
        taken[ranked[0][0]] = taken.get(ranked[0][0], 0) + 1
    out = []
    for i, r in enumerate(readings):
        if i in verdicts:
            out.append(verdicts[i])
            continue
        ranked = r.rank(taken)
        top = ranked[0][1] if ranked else 0.0
        close = tuple(n for n, p in ranked[:3] if p >= ratio * top and p >= min_p / 4)
        out.append(Verdict(None, close if len(close) >= 2 else (), tuple(ranked[:3])))
    return out
