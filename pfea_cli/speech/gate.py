"""Confidence and hallucination guard: what to do with a transcript before anything moves.

    drop     noise, or text the engine made up (Whisper's "Thank you." on silence): no command
    confirm  probably speech, but the engine was unsure, or the text is garbled (no verb the
             grammar knows, a word that is none): ask "Did you mean: ...?" first
    act      hand it to the agent

Whisper reports an average token log-probability, a no-speech probability and a compression
ratio per segment; SenseVoice reports its language ('nospeech') and an audio-event tag. The
thresholds are `[asr]` settings.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from pfea_cli.config import AsrSettings
from pfea_cli.messages import Transcript

DROP, CONFIRM, ACT = "drop", "confirm", "act"


@dataclass(frozen=True)
class Judgement:
    action: str
    """DROP, CONFIRM or ACT."""
    reason: str = ""


def _normal(text: str) -> str:
    return " ".join(re.findall(r"[a-z0-9]+", text.lower()))


def judge(t: Transcript, s: AsrSettings) -> Judgement:
    text = _normal(t.text)
    if not text:
        return Judgement(DROP, "no words")
    if text in {_normal(p) for p in s.ignore_phrases}:
        return Judgement(DROP, f"'{t.text.strip()}' is what the engine says on noise")
    if t.language == "nospeech":
        return Judgement(DROP, "the engine heard no speech")
    if t.event and t.event in s.nonspeech_events:
        return Judgement(DROP, f"the engine heard {t.event}, not speech")
    if t.compression_ratio is not None and t.compression_ratio > s.drop_compression_ratio:
        return Judgement(DROP, f"repetitive text (compression ratio {t.compression_ratio:.1f})")
    if (
        t.no_speech_prob is not None
        and t.avg_logprob is not None
        and t.no_speech_prob > s.drop_no_speech_prob
        and t.avg_logprob < s.drop_logprob
    ):
        return Judgement(
            DROP, f"no speech (p {t.no_speech_prob:.2f}, log-prob {t.avg_logprob:.2f})"
        )
    if t.avg_logprob is not None and t.avg_logprob < s.confirm_logprob:
        return Judgement(CONFIRM, f"unsure (log-prob {t.avg_logprob:.2f})")
    garbled = garbled_words(t.text)
    if garbled:
        return Judgement(CONFIRM, f"no verb I know, and '{garbled[0]}' is no word I know")
    return Judgement(ACT)


def garbled_words(text: str) -> list[str]:
    """The unknown words of a transcript that has no verb the grammar knows ('Pudiple on a
    plate.' -> ['pudiple']): a command misheard into a word that is none, which the engine may
    still be sure of. Empty for anything with a known verb, and for stop words and answers."""
    from pfea_cli.language.dialog import FILLER, NO, YES
    from pfea_cli.language.tokens import tokenize

    tokens = tokenize(text)
    if any(tok.kind == "VERB" for tok in tokens):
        return []
    unknown = [tok.text for tok in tokens if tok.kind == "WORD"]
    said = {w for tok in tokens if tok.kind != "PUNCT" for w in tok.text.split()}
    if not unknown or said <= YES | NO | FILLER | {"stop", "halt", "freeze"}:
        return []
    return unknown
