"""`pfea asr-bench`: a spoken-command suite for the ASR, its scene biasing and its gate.

Every command (the paper's 20 instructions and a few paraphrases, each with the scene it is said
in) is synthesised once per voice into a cache directory, then given 1.5 s of leading and 3 s of
trailing silence and noise at a signal-to-noise ratio, and transcribed whole, with the scene's
vocabulary (bias on) and without (bias off). A command "ends in the right action" when the gate
lets it through and the rules brain's plan for the transcript on the command's scene (after
near-miss hearing, as the agent loop does it) equals its plan for the clean text; no arm moves.
"""

from __future__ import annotations

import dataclasses
import hashlib
import logging
import math
import re
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from rapidfuzz.distance import Levenshtein

from pfea_cli.config import Config
from pfea_cli.language.bias import asr_hints
from pfea_cli.messages import Observation, Utterance
from pfea_cli.speech import gate
from pfea_cli.speech.asr import Transcriber

log = logging.getLogger(__name__)

RATE = 16000
LEAD_S = 1.5
TRAIL_S = 3.0
PARAPHRASES: tuple[tuple[int, str], ...] = (
    (4, "Put the pear on the plate"),
    (4, "Could you put every piece of fruit on the plate?"),
    (4, "Put the apple on the plate, please"),
    (5, "Put the strawberry on the white plate"),
    (5, "Move the lemon onto the red plate"),
    (3, "Put the red block in the red bowl"),
    (7, "Drop the hammer into the box"),
    (6, "Pack the chips and the cookie into the box"),
    (9, "Put the toothbrush and the soap in the box"),
    (11, "Put the stapler into the box"),
)
"""(scene, text): things people say that are not the paper's wording."""
GARBLED: tuple[tuple[str, float], ...] = (
    ("Pudiple on a plate.", -0.83),
    ("Put the apple on the plate.", -0.31),
    ("Put the pear on the plate.", -0.62),
    ("Stop.", -0.40),
)
"""(transcript, avg log-prob) seen over the null sink: 'Put the apple on the plate' heard as
'Pudiple on a plate.' with log-prob -0.83, above the -1.0 ask threshold; and clean ones."""
QUICK = ("p04", "p05", "p06", "x01", "x04", "x07")
"""Command ids of `--quick`."""


@dataclass(frozen=True)
class Command:
    id: str
    scene: int
    text: str


@dataclass(frozen=True)
class VoiceSpec:
    name: str
    voice: str
    """A voices/*.toml name."""
    speed: float = 1.0


VOICES = (
    VoiceSpec("piper-joe", "joe"),
    VoiceSpec("espeak-0.8x", "espeak", 0.8),
    VoiceSpec("espeak-1.3x", "espeak", 1.3),
)


def suite(quick: bool = False) -> list[Command]:
    from pfea_cli.sim.tasks import paper_tasks

    cmds = [Command(t.id, t.scene, t.instruction) for t in paper_tasks()]
    cmds += [Command(f"x{i:02d}", s, text) for i, (s, text) in enumerate(PARAPHRASES, 1)]
    return [c for c in cmds if c.id in QUICK] if quick else cmds


# -- audio ---------------------------------------------------------------------------------------


def pink(n: int, rng: np.random.Generator) -> np.ndarray:
    """Unit-RMS noise with a 1/f power spectrum (room-like rumble and hiss)."""
    spec = np.fft.rfft(rng.standard_normal(n))
    f = np.arange(len(spec), dtype=np.float64)
    f[0] = 1.0
    x = np.fft.irfft(spec / np.sqrt(f), n)
    return x / (np.sqrt(np.mean(x**2)) + 1e-12)


def speech_rms(x: np.ndarray) -> float:
    """RMS over the voiced 20 ms frames (within 40 dB of the loudest), so pauses don't count."""
    n = RATE // 50
    frames = x[: len(x) // n * n].reshape(-1, n)
    if not len(frames):
        return float(np.sqrt(np.mean(x**2))) if len(x) else 0.0
    e = np.mean(frames**2, axis=1)
    return float(np.sqrt(np.mean(e[e > e.max() * 1e-4])))


def compose(
    speech: np.ndarray, snr_db: float, noise: str, seed: int, gain: float = 0.3
) -> np.ndarray:
    """Silence + speech + silence, with noise throughout at `snr_db` below the speech."""
    rng = np.random.default_rng(seed)
    voice = speech / (np.max(np.abs(speech)) + 1e-9) * gain
    sig = np.concatenate([np.zeros(round(LEAD_S * RATE)), voice, np.zeros(round(TRAIL_S * RATE))])
    shaped = pink(len(sig), rng) if noise == "pink" else rng.standard_normal(len(sig))
    sig = sig + shaped * speech_rms(voice) / 10 ** (snr_db / 20)
    return np.clip(sig, -1.0, 1.0).astype(np.float32)


class Synth:
    """Clean 16 kHz speech per (voice, text), synthesised once into `cache_dir`."""

    def __init__(self, cfg: Config, cache_dir: Path) -> None:
        self.cfg = cfg
        self.cache_dir = cache_dir
        self._speakers: dict[str, object] = {}

    def _speaker(self, spec: VoiceSpec):
        if spec.name not in self._speakers:
            from pfea_cli.speech.tts import build_speaker, load_voice

            voice = dataclasses.replace(load_voice(spec.voice, self.cfg.tts), speed=spec.speed)
            self._speakers[spec.name] = build_speaker(voice, self.cfg.tts)
        return self._speakers[spec.name]

    def speech(self, spec: VoiceSpec, text: str) -> np.ndarray:
        from pfea_cli.audio.capture import read_wav, resample
        from pfea_cli.audio.playback import write_wav

        key = hashlib.sha1(f"{spec.voice}|{spec.speed}|{text}".encode()).hexdigest()[:16]
        path = self.cache_dir / spec.name / f"{key}.wav"
        if path.is_file():
            samples, rate = read_wav(path)
            return resample(samples, rate, RATE)
        audio = self._speaker(spec).synthesize(text)
        samples = resample(audio.samples, audio.rate, RATE)
        write_wav(path, samples, RATE)
        return samples


# -- scoring -------------------------------------------------------------------------------------


def norm_words(text: str) -> list[str]:
    return re.findall(r"[a-z0-9']+", text.lower().replace("-", " ").replace("colour", "color"))


def word_errors(ref: str, hyp: str) -> tuple[int, int]:
    """(substitutions + deletions + insertions, reference words)."""
    r, h = norm_words(ref), norm_words(hyp)
    return Levenshtein.distance(r, h), len(r)


class Planner:
    """The rules brain's plan for a text on a scene (near-miss hearing first, as the loop does)."""

    def __init__(self, cfg: Config) -> None:
        from pfea_cli.agent.rules import RulesBrain

        self.cfg = cfg
        self.brain = RulesBrain()
        self._obs: dict[int, Observation] = {}

    def observation(self, scene: int) -> Observation:
        if scene not in self._obs:
            from pfea_cli.sim.banner import quiet_stdout
            from pfea_cli.sim.scenes import build_scene

            with quiet_stdout():  # pybullet's banner
                world = build_scene(self.cfg, scene, self.cfg.daemon.seed)
            try:
                self._obs[scene] = Observation(tuple(world.true_views()))
            finally:
                world.close()
        return self._obs[scene]

    def labels(self, scene: int) -> list[str]:
        return [o.label for o in self.observation(scene).objects]

    def plan_key(self, text: str, scene: int) -> tuple:
        from pfea_cli.agent.brain import BrainError
        from pfea_cli.language import near_miss

        obs = self.observation(scene)
        ratio = self.cfg.agent.near_miss_max_ratio
        if ratio > 0:
            text, _ = near_miss.correct(text, obs, ratio)
        try:
            plan = self.brain.plan(text, obs, "")
        except BrainError as exc:
            return ("error", str(exc))
        return (tuple(s.text for s in plan.steps), plan.message, plan.choices)


@dataclass
class Row:
    """One condition: bias on/off x voice x noise level."""

    bias: bool
    voice: str
    snr_db: float
    n: int = 0
    errors: int = 0
    ref_words: int = 0
    right: int = 0
    """Acted, and the plan is the clean text's."""
    asked: int = 0
    """The gate would ask back first."""
    asked_right: int = 0
    """... and the heard text's plan is the right one (a 'yes' would carry it out)."""
    wrong: int = 0
    """Acted on a plan that is not the clean text's: the dangerous case."""
    refused: int = 0
    """The heard text got no steps (not understood, not seen): nothing moves, ask again."""
    dropped: int = 0
    audio_s: float = 0.0
    compute_s: float = 0.0
    misheard: list[tuple[str, str, str]] = field(default_factory=list)
    """(command id, clean text, transcript) where the plan differed."""
    samples: list[tuple[float | None, bool]] = field(default_factory=list)
    """(avg_logprob, plan right) per transcript the gate let through: for choosing the
    `[asr] confirm_logprob` threshold."""

    @property
    def wer(self) -> float:
        return self.errors / max(1, self.ref_words)

    @property
    def rtf(self) -> float:
        return self.compute_s / max(1e-9, self.audio_s)

    def to_json(self) -> dict:
        return {
            "bias": self.bias,
            "voice": self.voice,
            "snr_db": None if math.isnan(self.snr_db) else self.snr_db,
            "commands": self.n,
            "wer": round(self.wer, 4),
            "right": self.right,
            "asked": self.asked,
            "asked_right": self.asked_right,
            "wrong": self.wrong,
            "refused": self.refused,
            "dropped": self.dropped,
            "rtf": round(self.rtf, 4),
            "misheard": [list(m) for m in self.misheard],
            "samples": [[None if lp is None else round(lp, 3), ok] for lp, ok in self.samples],
        }


COUNTS = (
    "n",
    "errors",
    "ref_words",
    "right",
    "asked",
    "asked_right",
    "wrong",
    "refused",
    "dropped",
)


def combine(rows: Sequence[Row], bias: bool) -> Row:
    total = Row(bias, "all", float("nan"))
    for r in rows:
        if r.bias != bias:
            continue
        for f in COUNTS:
            setattr(total, f, getattr(total, f) + getattr(r, f))
        total.audio_s += r.audio_s
        total.compute_s += r.compute_s
    return total


def run(
    cfg: Config,
    transcriber: Transcriber,
    commands: Sequence[Command],
    voices: Sequence[VoiceSpec],
    snrs: Sequence[float],
    noise: str,
    cache_dir: Path,
    progress: Callable[[str], None] | None = None,
) -> list[Row]:
    synth = Synth(cfg, cache_dir)
    planner = Planner(cfg)
    clean = {c.id: planner.plan_key(c.text, c.scene) for c in commands}
    for c in commands:
        if clean[c.id][0] == "error" or not clean[c.id][0]:
            log.warning("%s: the clean text gets no plan (%s)", c.id, clean[c.id])
    rows: list[Row] = []
    for bias in (True, False):
        for v in voices:
            for snr in snrs:
                row = Row(bias, v.name, snr)
                for k, c in enumerate(commands):
                    seed = int(hashlib.sha1(f"{c.id}|{v.name}|{snr}".encode()).hexdigest()[:8], 16)
                    samples = compose(synth.speech(v, c.text), snr, noise, seed + k)
                    utt = Utterance(samples, RATE, 0.0, len(samples) / RATE)
                    hints = asr_hints(planner.labels(c.scene)) if bias else None
                    t = transcriber.transcribe(utt, hints)
                    _score(row, c, t, cfg, planner, clean[c.id])
                rows.append(row)
                if progress:
                    progress(
                        f"bias {'on ' if bias else 'off'} {v.name:<12} {snr:>4.0f} dB: "
                        f"WER {row.wer:.1%}, right {row.right}/{row.n}"
                    )
    return rows


def _score(row: Row, c: Command, t, cfg: Config, planner: Planner, clean_key: tuple) -> None:
    row.n += 1
    verdict = gate.judge(t, cfg.asr)
    # WER of what passes the gate: a dropped transcript counts as nothing heard, not as the
    # hundreds of words a hallucinated loop would insert
    e, n = word_errors(c.text, "" if verdict.action == gate.DROP else t.text)
    row.errors += e
    row.ref_words += n
    row.audio_s += t.audio_s
    row.compute_s += t.compute_s
    if verdict.action == gate.DROP:
        row.dropped += 1
        row.misheard.append((c.id, c.text, f"(dropped: {verdict.reason}) {t.text}"))
        return
    key = planner.plan_key(t.text, c.scene)
    same = key == clean_key
    row.samples.append((t.avg_logprob, same))
    if verdict.action == gate.CONFIRM:
        row.asked += 1
        row.asked_right += same
        if not same:
            row.misheard.append((c.id, c.text, f"(asked) {t.text}"))
        return
    if same:
        row.right += 1
    elif key[0] == "error" or not key[0]:
        row.refused += 1
        row.misheard.append((c.id, c.text, f"(refused) {t.text}"))
    else:
        row.wrong += 1
        row.misheard.append((c.id, c.text, f"(WRONG) {t.text}"))


def iter_table(rows: Sequence[Row]) -> Iterator[Row]:
    yield from rows
    yield combine(rows, True)
    yield combine(rows, False)


def gate_examples(cfg: Config) -> list[tuple[str, float, str, str]]:
    """What the gate does with GARBLED: (text, log-prob, action, reason)."""
    from pfea_cli.messages import Transcript

    out = []
    for text, lp in GARBLED:
        t = Transcript(text, "example", "en", avg_logprob=lp, no_speech_prob=0.01)
        j = gate.judge(t, cfg.asr)
        out.append((text, lp, j.action, j.reason))
    return out
