"""Hearing a teaching phrase: "this is my stapler", "remember this as my mug", "call this Bob".

`teach_request(transcript)` gives the object's name words ("stapler", "blue mug") when the
transcript teaches pfea an object, None otherwise. The daemon then calls
perception/teach.teach_detector(detector, words) and says its reply. Instructions ("put this in
the box") are never read as teaching: the phrase must say what the thing *is*.
"""

from __future__ import annotations

import re

_LEAD = r"^(?:(?:ok|okay|hey|so|now|look|pfea)[ ,]+)*"
_THING = r"(?:this|that|here)(?: one| thing| object)?"
_PATTERNS = (
    # 'this is my stapler', 'that's a mug', 'this one is called Bob' (not 'this is heavy')
    re.compile(
        _LEAD + _THING + r" (?:is|s) (?:called |named |(?=(?:my|our|a|an|the|your) ))"
        r"(?P<name>.+)$"
    ),  # fmt: skip
    re.compile(_LEAD + r"(?:remember|learn) " + _THING + r" as (?P<name>.+)$"),
    re.compile(_LEAD + r"(?:call|name) " + _THING + r" (?P<name>.+)$"),
    re.compile(_LEAD + r"(?:meet|here is|here s) (?P<name>(?:my|our) .+)$"),
)
_TRAILING = re.compile(r"(?:[ ,]+(?:please|thanks|thank you|ok|okay))+$")
_NOT_NAMES = {"it", "that", "this", "here", "there", "done", "fine", "good", "wrong", "right"}


def teach_request(transcript: str) -> str | None:
    """The name words of an object being taught, or None when the transcript teaches nothing."""
    text = transcript.strip().lower().replace("’", "'").replace("'", " ")
    text = re.sub(r"[^\w\s,-]", "", text)
    text = re.sub(r"\s+", " ", text).strip(" ,")
    for pattern in _PATTERNS:
        m = pattern.match(text)
        if m is None:
            continue
        name = _TRAILING.sub("", m.group("name")).strip(" ,")
        name = re.sub(r"^(?:my|our|a|an|the|your) ", "", name)
        if not name or name in _NOT_NAMES or len(name.split()) > 4:
            return None
        return name
    return None
