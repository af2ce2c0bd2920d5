"""The one dialog vocabulary: yes / no / stop / filler words, and how an answer is read.

Used by every ask-back turn — the daemon's "Did you mean: ...?" for an unsure transcript and the
agent's "Which plate: the red plate or the white plate?" — so both hear "yeah" and "nope" alike.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from rapidfuzz.distance import Levenshtein

FILLER = frozenset(
    {
        "now",
        "please",
        "pfea",
        "the",
        "arm",
        "robot",
        "it",
        "right",
        "ok",
        "okay",
        "hey",
        "oh",
        "wait",
        "that",
        "moving",
        "everything",
        "all",
    }
)
"""Words that may surround a stop word without making it a command ('stop now please')."""
YES = frozenset(
    {"yes", "y", "yeah", "yep", "yup", "sure", "ok", "okay", "correct", "right", "exactly"}
)
NO = frozenset({"no", "nope", "nah", "cancel", "never", "mind", "wrong", "not"})
_ANSWER_FILLER = FILLER | {"please", "i", "did", "do", "meant", "mean", "said", "sir", "thanks"}


def words(text: str) -> list[str]:
    """Lower-case alphanumeric words of `text`."""
    return "".join(c.lower() if c.isalnum() else " " for c in text).split()


def is_stop(text: str, stop_words: Sequence[str]) -> bool:
    """'Stop!', 'stop now please', 'halt the arm' -- but not 'stop the music then pick ...'."""
    ws = words(text)
    stops = set(stop_words)
    return bool(ws) and any(w in stops for w in ws) and all(w in stops or w in FILLER for w in ws)


def stop_over_speech(left: str, said: Sequence[str], stop_words: Sequence[str]) -> bool:
    """Barge-in: a stop word in what was heard while pfea spoke (`left`: with pfea's own words
    taken out), when pfea itself said no such word or one that sounds like it ('step', 'top'):
    the echo's leftovers around it ('Playing stop.') do not hide it."""
    ws = words(left)
    stops = set(stop_words)
    if not ws or len(ws) > 4 or not any(w in stops for w in ws):
        return False
    mine = set(words(" ".join(said)))
    return not any(Levenshtein.distance(w, s) <= 1 for w in mine for s in stops)


def read_answer(text: str | None) -> tuple[str, str]:
    """An answer to a yes/no question: ('yes', ''), ('no', ''), or ('other', the command in
    it: 'no, put the pear on the plate' -> 'put the pear on the plate'). Silence reads as no."""
    ws = words(text or "")
    if not ws:
        return "no", ""
    if all(w in YES or w in _ANSWER_FILLER for w in ws) and any(w in YES for w in ws):
        return "yes", ""
    if all(w in NO or w in _ANSWER_FILLER for w in ws) and any(w in NO for w in ws):
        return "no", ""
    rest = (text or "").strip()
    while True:  # 'No, I said put ...', 'Yes. Put ...': the command after the yes/no
        head = rest.split(None, 1)
        if len(head) == 2 and words(head[0]) and words(head[0])[0] in YES | NO | {"i", "said"}:
            rest = head[1].lstrip(" ,.!")
            continue
        return "other", rest


def pick_choice(answer: str | None, choices: Sequence[str]) -> str | None:
    """The choice an answer to "Which X: A or B?" names: 'yes' takes the first reading, 'the red
    one' the choice sharing most words; None when it names none or several equally (or no)."""
    if not answer or not choices:
        return None
    kind, _ = read_answer(answer)
    if kind == "yes":
        return choices[0]
    if kind == "no":
        return None
    said = set(words(answer))
    scored = [(len(said & set(words(c))), c) for c in choices]
    best = max(score for score, _ in scored)
    winners = [c for score, c in scored if score == best]
    if best == 0 or len(winners) > 1:
        return None
    return winners[0]


def substitute_choice(instruction: str, phrase: str, choice: str) -> str:
    """The instruction with the (last) ambiguous `phrase` replaced by 'the <choice>'."""
    matches = list(re.finditer(rf"\b(?:the |a |an )?{re.escape(phrase)}\b", instruction, re.I))
    if not matches:
        return f"{instruction} (the {choice})"
    m = matches[-1]
    return f"{instruction[: m.start()]}the {choice}{instruction[m.end() :]}"


_BOTH = re.compile(
    r"^(?:uh |um |oh )?(?:both|all|the two|both together|together|all of them|both of "
    r"them|the two of them|them both|them)(?: of them)?(?: please)?$",
    re.I,
)


def fill_slot(instruction: str, slot: str, answer: str) -> str:
    """The instruction completed by an answer: `slot` ('it') replaced by it, or the answer
    added at the end when there is no slot ('put the apple' + 'in the box')."""
    answer = answer.strip().rstrip(".!")
    if slot == "it" and _BOTH.match(answer):
        answer = "them"  # 'Do you mean the cup and the plate, or one of them?' - 'both'
    if slot:
        m = list(re.finditer(rf"\b{re.escape(slot)}\b", instruction, re.I))
        if m:
            return f"{instruction[: m[0].start()]}{answer}{instruction[m[0].end() :]}"
    return f"{instruction.rstrip(' .!?')} {answer}"


_WHAT_SEEN = re.compile(
    r"^\s*(?:hey |ok |okay |so |uh |um )*(?:what|which things?|which objects?) "
    r"(?:do|can) you see|^\s*what(?:'s|s| is| are| all is) (?:on|in front of you|there)|"
    r"^\s*(?:tell me |list )?(?:what|everything) (?:you see|is on the table|you can see)",
    re.I,
)


def asks_what_is_seen(text: str) -> bool:
    """'what do you see?', 'what's on the table?', 'tell me what you see'."""
    return bool(_WHAT_SEEN.search(text))


ACK_VERBS = {
    "put": "Putting",
    "place": "Placing",
    "move": "Moving",
    "pick": "Picking",
    "stack": "Stacking",
    "drop": "Dropping",
    "push": "Pushing",
    "open": "Opening",
    "close": "Closing",
    "sort": "Sorting",
    "pack": "Packing",
    "take": "Taking",
    "grab": "Grabbing",
}
"""A step's first word -> how the acknowledgement starts ('Put the apple ...' -> 'Putting')."""
OKAY = "Okay."
SORRY = "Sorry, I didn't catch that."
FIXED_PHRASES = (OKAY, SORRY, "Stopping.", "Cancelled; nothing moved.")
"""Short things pfea says often: synthesised once per voice at start."""


def _gerund(text: str) -> str | None:
    head, _, rest = text.strip().rstrip(".!?").partition(" ")
    verb = ACK_VERBS.get(head.lower().strip(","))
    return f"{verb} {rest}." if verb and rest else None


def acknowledge(instruction: str, steps: Sequence[str]) -> str:
    """One short sentence saying what pfea is about to do: the step for one ('Putting the apple
    on the plate.'), the instruction for more ('Putting all the fruits on the plate.')."""
    if len(steps) == 1:
        return _gerund(steps[0]) or OKAY
    said = re.sub(
        r"^(?:(?:please|could you|can you|would you|pfea)[, ]+)+",
        "",
        instruction.strip(),
        flags=re.I,
    )
    doing = _gerund(said.rstrip("?").replace(", please", ""))
    return doing or (f"Okay, {len(steps)} steps." if steps else OKAY)


def own_words(heard: str, said: Sequence[str], min_run: int = 2, strict: bool = False) -> str:
    """What is left of `heard` once pfea's own recent sentences (`said`) are taken out: every
    run of `min_run` or more words that also occurs, in order, in what pfea said is removed
    ('... on the plate. Stop.' -> 'Stop'). A transcript that is only pfea's voice leaves ''.
    `strict` (heard while pfea spoke): any single word pfea said goes too, but yes/no/stop."""
    ws = heard.split()
    keys = words(" ".join(ws))
    if len(keys) != len(ws):  # punctuation-only tokens: compare on the plain words
        ws = keys
    ref = words(" ".join(said))
    grams = {tuple(ref[i : i + min_run]) for i in range(len(ref) - min_run + 1)}
    mine = [False] * len(keys)
    for i in range(len(keys) - min_run + 1):
        if tuple(keys[i : i + min_run]) in grams:
            mine[i : i + min_run] = [True] * min_run
    keep = YES | NO | {"stop", "halt", "freeze"}
    for i, k in enumerate(keys):
        if (strict or len(keys) == 1) and k in ref and k not in keep:
            mine[i] = True
    return " ".join(w for w, m in zip(ws, mine) if not m)
