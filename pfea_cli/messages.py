"""The small vocabulary of frozen values that flow between pfea's stages.

mic/WAV -> AudioChunk -> Utterance -> Transcript -> agent (Observation, Plan, Step, Program,
SkillResult, Verdict) -> spoken replies. Every stage takes and returns these, nothing richer.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class AudioChunk:
    """Mono float32 samples in [-1, 1]."""

    samples: np.ndarray
    rate: int
    """Samples per second."""
    start_s: float = 0.0
    """Seconds since the stream began, at the first sample."""

    @property
    def seconds(self) -> float:
        return len(self.samples) / float(self.rate)


@dataclass(frozen=True)
class Utterance:
    """One endpointed stretch of speech (pre-roll included)."""

    samples: np.ndarray
    rate: int
    start_s: float
    """Stream time of the first sample, seconds."""
    end_s: float
    """Stream time where speech was judged over (before the trailing silence), seconds."""

    @property
    def seconds(self) -> float:
        return len(self.samples) / float(self.rate)


@dataclass(frozen=True)
class AsrHints:
    """Words a command in front of this scene is likely to use, for the recogniser."""

    prompt: str = ""
    """Text that reads like what comes before the command (Whisper's initial prompt)."""
    hotwords: str = ""
    """Space-separated words to favour (faster-whisper's hotwords)."""

    def __bool__(self) -> bool:
        return bool(self.prompt or self.hotwords)


@dataclass(frozen=True)
class Transcript:
    text: str
    engine: str
    language: str = ""
    emotion: str = ""
    event: str = ""
    avg_logprob: float | None = None
    no_speech_prob: float | None = None
    compression_ratio: float | None = None
    audio_s: float = 0.0
    """Length of the audio that was transcribed, seconds."""
    compute_s: float = 0.0
    """Wall time the engine spent, seconds."""


@dataclass(frozen=True)
class ObjectView:
    """One object as perception (or the simulator's truth) reports it, in world coordinates."""

    name: str
    """Unique id in the scene, e.g. 'red_block', 'letter_a', 'red_plate'."""
    label: str
    """What a person calls it: 'red block', 'letter A block', 'red plate'."""
    category: str
    color: str
    position: Vec3
    """Centre of the object's visible points (x, y), z of its centre; metres."""
    aabb_min: Vec3
    aabb_max: Vec3
    yaw: float = 0.0
    """Radians: the principal axis of the footprint, for the gripper's yaw."""
    attributes: dict[str, Any] = field(default_factory=dict)
    """Catalog facts: sides, letter, symmetric, container, size_m ..."""

    @property
    def is_container(self) -> bool:
        return bool(self.attributes.get("container"))

    @property
    def top_z(self) -> float:
        return self.aabb_max[2]


@dataclass(frozen=True)
class Observation:
    objects: tuple[ObjectView, ...]
    rgb: np.ndarray | None = None
    """H x W x 3 uint8, for VLM brains."""
    depth: np.ndarray | None = None
    """H x W float32, metres."""

    def find(self, name: str) -> ObjectView | None:
        for obj in self.objects:
            if obj.name == name:
                return obj
        return None

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(o.name for o in self.objects)


@dataclass(frozen=True)
class Step:
    """One planned action in words, plus (for brains that know it) the structured call."""

    text: str
    """'Put the apple on the red plate.'"""
    skill: str = ""
    """Name in the vlamove API, e.g. 'pick_place'."""
    args: tuple[str, ...] = ()


@dataclass(frozen=True)
class Plan:
    steps: tuple[Step, ...]
    expected_outcome: str
    """Result-oriented description of the finished scene (what the evaluator is told)."""
    goal: tuple[dict[str, Any], ...] = ()
    """Machine-checkable form of expected_outcome (goal predicates, see knowledge/goals.py)."""
    message: str = ""
    """What to say instead of acting (a question, "I don't see a pear"); empty when acting."""
    choices: tuple[str, ...] = ()
    """When `message` asks "which X?": the labels of the candidates, best first."""
    ambiguous: str = ""
    """The phrase that fits several objects ('the plate'), or that the answer to `message`
    replaces ('it'); '' when the answer completes the instruction ('in the box')."""
    asks: bool = False
    """`message` is a question: the answer (with `choices`, one of them) lets pfea go on."""
    unchecked: str = ""
    """The part of the expected outcome `goal` cannot express, for an LLM evaluator to judge."""
    note: str = ""
    """Said before the plan: which brain planned it and why ('the LLM planned this')."""

    @property
    def refused(self) -> bool:
        return not self.steps and bool(self.message)


@dataclass(frozen=True)
class Program:
    step_index: int
    source: str
    """Python source calling only vlamove.<skill>(literal args)."""
    reply: str = ""
    """First-person sentence to speak when the step succeeds."""


@dataclass(frozen=True)
class SkillResult:
    skill: str
    args: tuple[Any, ...]
    ok: bool
    message: str
    """Past tense on success ('placed the apple on the red plate'), the reason on failure."""


@dataclass(frozen=True)
class Verdict:
    success: bool
    reason: str


class Said(str):
    """A line the agent reports, tagged with what kind of line it is: the CLI prints every
    line; the voice daemon speaks by kind (say less: an acknowledgement, failures, the end).

    kind: 'plan' (with `ack`, the short acknowledgement to speak instead of the plan), 'step',
    'failed' (a step failed), 'retry' (not done yet, trying again), 'note' (something the user
    must hear: a corrected word, a brain switch), 'done' (the closing sentence)."""

    kind: str
    ack: str
    milestone: bool

    def __new__(cls, text: str, kind: str = "note", ack: str = "", milestone: bool = False):
        obj = super().__new__(cls, text)
        obj.kind, obj.ack, obj.milestone = kind, ack, milestone
        return obj
