"""What a daemon heard and said: the record `pfea replay` prints and the tests read.

A long-running `pfea listen` keeps only the last `keep` entries of each list, so a daemon that
runs for weeks does not grow without bound; replay keeps everything (keep=None).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Generic, TypeVar

from pfea_cli.messages import Transcript
from pfea_cli.speech.gate import Judgement

LISTEN_KEEP = 200
"""Entries per list a live daemon keeps (the last ones)."""

T = TypeVar("T")


class Recent(list[T], Generic[T]):
    """A list that forgets its oldest entries beyond `keep` (None: keeps all)."""

    def __init__(self, keep: int | None) -> None:
        super().__init__()
        self.keep = keep

    def append(self, item: T) -> None:
        super().append(item)
        if self.keep is not None and len(self) > self.keep:
            del self[0]


@dataclass
class Record:
    keep: int | None = LISTEN_KEEP
    transcripts: Recent[Transcript] = field(init=False)
    judgements: Recent[Judgement] = field(init=False)
    """The confidence gate's decision on each transcript (same order)."""
    replies: Recent[str] = field(init=False)
    questions: Recent[str] = field(init=False)
    results: Recent[bool] = field(init=False)
    """Per command: whether it succeeded."""

    def __post_init__(self) -> None:
        for name in ("transcripts", "judgements", "replies", "questions", "results"):
            setattr(self, name, Recent(self.keep))
