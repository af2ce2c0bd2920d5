"""What words mean to pfea: the catalog's object phrases plus the closed classes of English a
tabletop command uses (verbs, relations, quantifiers, fillers ...), as data.

Every entry has a kind; the parser (language/parser.py) must account for every token whose kind
is not a function word, so a word missing here is a word pfea says it does not understand.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from pfea_cli.knowledge.catalog import catalog, tag_phrases

FUNCTION_KINDS = frozenset(
    {"DET", "FILLER", "PUNCT", "CONJ", "AUX", "GLUE", "SEQ", "CHOICE", "KEEPW", "CORR"}
)
"""Token kinds that carry no content: a parse may leave them unused."""

FILLERS = (
    "uh", "um", "umm", "er", "erm", "hmm", "ah", "oh", "okay", "ok", "so", "well", "alright",
    "all right", "right", "please", "pls", "plz", "kindly", "thanks", "thank you", "cheers",
    "could you", "can you", "would you", "will you", "would you mind", "could you please",
    "can you please", "i want you to", "i'd like you to", "i would like you to", "i need you to",
    "what i'd like you to do is", "what i would like you to do is", "i'd like", "i would like",
    "go ahead and", "now", "robot", "pfea", "hey", "just", "for me", "if you can",
    "if you could", "actually", "let's", "let us", "try to", "quickly", "carefully", "gently",
    "neatly", "nicely", "real quick", "yeah", "yes", "you know", "like", "basically", "then",
    "exactly", "very", "also", "again", "first", "next", "finally", "after that",
    "afterwards",
    "sequentially", "in sequence", "in turn", "one after another", "one after the other",
    "and then", "one by one", "one at a time", "for now", "too", "as well", "away",
    "do me a favour and", "do me a favor and", "be a dear and", "there", "it",
    "would you be so kind as to", "be so kind as to", "if you don't mind", "if you do not mind",
    "possibly", "i'd appreciate it if you could", "i would appreciate it if you could",
    "i'd appreciate it if you would", "mate", "buddy", "pal", "my friend", "if possible",
    "when you can", "when you get a chance", "at some point", "right now", "straight away",
    "at once", "for me thanks", "cheers mate", "thank you very much", "many thanks",
    "you can see", "that you can see", "you see", "that you see", "i can see", "in view",
    "on the table that you can see", "what i need is", "what i need is for you to",
    "what i want is", "what i want is for you to", "what i'd like is", "what i would like is",
    "all i need is", "all i want is", "for you to", "that's it", "that is it", "that's all",
    "that is all", "and that's it", "a bit", "a little bit", "lastly", "last of all",
    "finally", "to finish", "to finish off",
)  # fmt: skip
"""Words that carry no content in a command. 'then', 'first', 'too', 'it', 'there' are also
read by the parser where they matter (sequence, 'X too', pronouns); left over, they are filler."""

DETERMINERS = ("the", "a", "an", "this", "that", "these", "those", "my", "your", "our")
CONJUNCTIONS = ("and", "or", "nor", "plus", "along with", "together with", "as well as", "&")
AUX = (
    "is", "are", "be", "been", "being", "was", "were", "should", "should be", "must", "need",
    "needs", "need to", "needs to", "has to", "have to", "want", "wants", "to", "will", "would",
    "can", "could", "do", "does", "get", "gets", "end up", "ends up", "i", "we", "you", "me",
    "us", "so that", "that", "which", "who", "where", "there", "it's", "its", "their", "them",
    "they", "of", "with", "for", "from",
)  # fmt: skip
"""Glue that the parser reads where it matters and otherwise leaves (no content)."""

VERBS: dict[str, tuple[str, ...]] = {
    "place": (
        "put", "place", "move", "drop", "pack", "pack away", "store", "stow", "set", "lay",
        "transfer", "load", "get", "bring", "throw", "toss", "chuck", "pop", "stick", "dump",
        "match", "match up", "pair up",
        "tidy", "tidy up", "tidy away", "put away", "clean up", "clear", "clear up", "organize",
        "sort", "sort out", "leave", "keep", "deposit", "shift", "slide", "carry", "take", "goes",
        "go", "belongs", "belong", "arrange", "position", "relocate", "park", "hand", "give",
        "fetch", "collect", "gather", "pile", "put back", "stash", "stick", "plonk", "slip",
        "get rid of", "throw away", "throw out", "clear away", "put aside",
    ),
    "pick": ("pick up", "pick", "grab", "lift", "grasp", "hold", "take", "pick out"),
    "stack": (
        "stack", "stack up", "build", "make", "pile up", "pile", "form", "create", "assemble",
    ),
    "split": ("divide", "split", "share", "share out", "distribute", "spread", "split up"),
    "line": ("line up", "line", "lay out", "order", "sort", "arrange", "put in a row", "row up"),
    "repeat": ("do the same", "the same", "same", "same goes", "same thing", "likewise"),
}  # fmt: skip
"""Verb phrases by what they ask for. A verb may appear under several kinds ('sort', 'take');
the parser picks by what follows (a destination, an order, 'up')."""

RELATIONS: dict[str, str] = {
    "in": "in", "into": "in", "inside": "in", "inside of": "in", "in to": "in", "within": "in",
    "on": "on", "onto": "on", "on to": "on", "on top of": "on", "upon": "on", "atop": "on",
    "in the middle of": "in", "into the middle of": "in", "in the center of": "in",
    "on the middle of": "on", "onto the middle of": "on", "at the center of": "in",
    "over to": "in", "to": "in", "at": "in",
    "next to": "near", "beside": "near", "besides": "near", "by": "near", "near": "near",
    "near to": "near", "close to": "near", "closer to": "near", "nearer to": "near",
    "nearer": "near", "closer": "near", "up close to": "near", "alongside": "near",
    "around": "near",
    "round": "near", "by the side of": "near", "nearby": "near", "right next to": "near",
    "left of": "left_of", "to the left of": "left_of", "on the left of": "left_of",
    "on the left side of": "left_of", "to the left side of": "left_of",
    "right of": "right_of", "to the right of": "right_of", "on the right of": "right_of",
    "on the right side of": "right_of", "to the right side of": "right_of",
    "in front of": "in_front_of", "infront of": "in_front_of", "before": "before",
    "behind": "behind", "in back of": "behind", "at the back of": "behind", "back of": "behind",
    "between": "between", "in between": "between", "among": "between", "amongst": "between",
    "across": "between",
    "under": "under", "underneath": "under", "below": "under", "beneath": "under",
    "above": "above", "over": "above", "against": "against", "out of": "out_of",
    "off": "out_of", "off of": "out_of", "away from": "away_from", "from": "out_of",
    "out": "out_of",
}  # fmt: skip
"""Spatial prepositions -> relation. pfea can do in, on, near, left_of, right_of, in_front_of,
behind and between; the others are understood only to be refused by name."""

DOABLE_RELATIONS = frozenset(
    {"in", "on", "near", "left_of", "right_of", "in_front_of", "behind", "between"}
)

LOCATIONS = (
    "table", "tabletop", "desk", "workspace", "floor", "ground", "fridge", "refrigerator",
    "freezer", "ceiling", "shelf", "drawer", "sink", "oven", "microwave", "chair", "wall",
    "window", "counter", "bed", "room", "kitchen", "trash", "garbage", "rubbish", "pocket",
    "cupboard", "cabinet", "corner", "door", "roof", "air", "water", "sky", "hand",
    "my hand", "car", "outside", "dishwasher", "bathroom", "space", "side", "middle", "centre",
    "center", "edge",
)  # fmt: skip
"""Places that are not objects pfea sees. 'on the table/desk' may qualify objects ('everything
on the table'); as a destination every one of them is refused by name."""

TABLE_WORDS = frozenset({"table", "tabletop", "desk", "workspace"})

QUANTIFIERS: dict[str, Any] = {
    "all": "all", "all of": "all", "all the": "all", "every": "all", "each": "each",
    "each of": "each", "both": "all", "both of": "all", "any": "any", "any of": "any",
    "some": "some", "some of": "some", "a few": "some", "a few of": "some", "several": "some",
    "half": "half", "half of": "half", "one": 1, "one of": 1, "two": 2, "two of": 2,
    "three": 3, "three of": 3, "four": 4, "four of": 4, "five": 5, "six": 6, "a pair of": 2,
    "a couple of": 2, "couple of": 2, "single": 1, "only": "only", "just": "only",
    "nothing": "none", "none": "none", "no": "none",
}  # fmt: skip

NUMBER_WORDS = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "seven": 7,
                "eight": 8}  # fmt: skip
ORDINALS = {"first": 1, "second": 2, "third": 3, "fourth": 4, "fifth": 5, "sixth": 6, "seventh": 7,
            "eighth": 8, "last": -1}  # fmt: skip

GENERIC = (
    "thing", "things", "object", "objects", "item", "items", "stuff", "everything", "whatever",
    "anything", "one", "ones", "piece", "pieces", "all of it", "it all", "all of them",
    "them all", "the lot", "whole lot", "everything else", "all the rest",
)  # fmt: skip
"""Nouns that name any movable object ('the red one', 'everything', 'two things')."""

REST = ("rest", "the rest", "remaining", "remainder", "others", "the others", "other ones",
        "anything else", "all else",
        "everything else", "all the rest", "the remaining ones", "leftovers", "other")  # fmt: skip

EXCEPT = (
    "except", "except for", "excepting", "excluding", "but", "but not", "other than",
    "apart from", "aside from", "besides", "without", "not including", "save", "save for",
    "barring", "minus", "leaving out", "leaving", "not", "except the",
)  # fmt: skip

NEGATIONS = ("don't", "do not", "dont", "never", "no", "not", "doesn't", "does not", "nothing",
             "aren't", "isn't", "are not", "is not", "without", "none", "won't",
             "neither")  # fmt: skip

COLOR_WORDS = {"grey": "gray", "violet": "purple", "beige": "tan", "gold": "yellow",
               "golden": "yellow", "silver": "gray", "crimson": "red", "navy": "blue",
               "turquoise": "cyan", "teal": "cyan", "cream": "white",
               "light blue": "cyan"}  # fmt: skip

_LIKE_COLOR = {"grass": "green", "the grass": "green", "leaves": "green", "a leaf": "green",
               "the sky": "blue", "sky": "blue", "the sea": "blue", "the ocean": "blue",
               "blood": "red", "fire": "red", "a fire engine": "red", "snow": "white",
               "milk": "white", "the sun": "yellow", "sunshine": "yellow", "coal": "black",
               "the night": "black"}  # fmt: skip
for _thing, _c in _LIKE_COLOR.items():  # 'the block the colour of grass', 'as blue as the sky'
    for _form in ("color of {}", "same color as {}", "the same color as {}", "colored like {}"):
        COLOR_WORDS[_form.format(_thing)] = _c

SUPERLATIVES: dict[str, tuple[str, str]] = {
    "biggest": ("size", "max"), "largest": ("size", "max"), "bigger": ("size", "max"),
    "smallest": ("size", "min"), "littlest": ("size", "min"), "tiniest": ("size", "min"),
    "smaller": ("size", "min"), "longest": ("length", "max"), "shortest": ("height", "min"),
    "tallest": ("height", "max"), "highest": ("height", "max"), "lowest": ("height", "min"),
    "heaviest": ("size", "max"), "lightest": ("size", "min"), "widest": ("size", "max"),
    "leftmost": ("left", "max"), "left most": ("left", "max"), "far left": ("left", "max"),
    "rightmost": ("right", "max"), "right most": ("right", "max"),
    "far right": ("right", "max"), "frontmost": ("front", "max"), "front most": ("front", "max"),
    "backmost": ("front", "min"), "furthest back": ("front", "min"),
    "farthest": ("front", "min"), "furthest": ("front", "min"), "nearest me": ("front", "max"),
    "closest to me": ("front", "max"), "nearest to me": ("front", "max"),
    # the robot stands at the back of the table, the user at the front
    "closest to the robot": ("front", "min"), "nearest the robot": ("front", "min"),
    "nearest to the robot": ("front", "min"), "closest to the arm": ("front", "min"),
    "nearest the arm": ("front", "min"), "closest to you": ("front", "min"),
    "nearest you": ("front", "min"), "nearest to you": ("front", "min"),
    "farthest from the robot": ("front", "max"), "furthest from the robot": ("front", "max"),
    "farthest from you": ("front", "max"), "furthest from you": ("front", "max"),
    "farthest from me": ("front", "min"), "furthest from me": ("front", "min"),
}  # fmt: skip
"""Adjectives that pick one object by a measured quantity: (quantity, max|min)."""

NEAREST = ("closest to", "nearest to", "nearest", "closest", "nearer to", "closer to")
FARTHEST = ("furthest from", "farthest from", "furthest away from", "farthest away from",
            "furthest to", "farthest to")  # fmt: skip
"""'the fruit nearest the soap': picks by distance to a reference."""

SIZE_ADJ = {"big": ("size", "max"), "large": ("size", "max"), "small": ("size", "min"),
            "little": ("size", "min"), "tiny": ("size", "min"), "long": ("length", "max"),
            "tall": ("height", "max"), "short": ("height", "min"), "heavy": ("size", "max"),
            "heavier": ("size", "max")}  # fmt: skip
"""Plain size adjectives: between two of a kind they pick the bigger/smaller one."""

POSITION_ADJ = {"left": ("left", "max"), "right": ("right", "max"), "front": ("front", "max"),
                "back": ("front", "min"), "rear": ("front", "min")}  # fmt: skip

ORDER_WORDS = (
    "order", "alphabetical", "alphabetically", "alphabetic", "reverse", "reversed",
    "backwards", "ascending", "descending", "increasing", "decreasing", "size", "based on",
    "according to", "in order of", "depending on", "ordered by", "sorted by", "sides", "side",
    "corners", "corner", "vertices", "edges",
    "number of", "the number of", "fewest", "least", "most", "fewer", "more", "bottom", "top",
    "base", "sided", "first", "last", "left to right", "right to left",
)  # fmt: skip

SHAPE_WORDS = {"round": "round", "circular": "round", "spherical": "round", "ball": "round",
               "square": "square", "rectangular": "rectangular", "flat": "flat",
               "long": "long", "thin": "long"}  # fmt: skip

UNSUPPORTED_VERBS = (
    "throw at", "wash", "clean", "eat", "peel", "cut", "slice", "open", "close", "break",
    "smash", "kick", "hit", "hammer", "screw", "fill", "pour", "cook", "dance", "sing", "turn",
    "flip", "rotate", "spin", "shake", "wave", "push", "pull", "roll", "squeeze", "paint",
    "draw", "write", "read", "tell", "say", "count", "find", "show", "look", "see", "bake",
    "drink", "play", "jump", "fly", "stir", "heat", "cool", "hide", "nail", "boil", "fry",
    "tighten", "loosen", "fasten", "unscrew",
)  # fmt: skip
"""Actions pfea cannot do: refused by name rather than misread as a move."""

KEEP_WORDS = (
    "alone", "untouched", "in place", "where it is", "where they are", "where it was",
    "where they were", "as it is", "as they are", "as is", "out of it", "out of this",
    "be", "put", "in its place", "in their place", "on its own", "unmoved", "still",
    "exactly where it is", "exactly where they are", "there",
    "out",
)  # fmt: skip
"""What may follow 'leave X' / 'keep X' when X is to stay where it is."""

SYMMETRY = {"symmetric": True, "symmetrical": True, "geometrically symmetric": True,
            "mirror symmetric": True, "look the same in a mirror": True,
            "looks the same in a mirror": True, "look the same in the mirror": True,
            "looks the same in the mirror": True, "mirror image of themselves": True,
            "asymmetric": False, "asymmetrical": False, "non symmetric": False,
            "nonsymmetric": False, "unsymmetric": False, "unsymmetrical": False}  # fmt: skip

STACK_NOUNS = ("tower", "stack", "pile", "column", "heap", "pyramid")
STAY_WORDS = ("stay", "stays", "stay put", "stays put", "remain", "remains", "stay there",
              "stays there", "stay here", "stays here", "staying", "remaining where")  # fmt: skip
"""'the pear stays put', 'the cup and the banana should stay where they are'."""
HANDS_OFF = ("hands off", "keep your hands off", "keep away from", "stay away from",
             "keep off", "steer clear of", "avoid")  # fmt: skip
"""'keep your hands off the pear': leave it alone."""
KEEP_VERBS = ("leave", "keep", "touch", "move", "disturb", "mess with", "touching", "moving",
              "disturbing", "bumping", "bump", "knocking", "knock")  # fmt: skip
MATCH_WORDS = ("same", "match", "matching", "matches", "matched", "own", "corresponding",
               "its own", "their own", "its", "their", "same as")  # fmt: skip
MISMATCH_WORDS = ("different", "non matching", "nonmatching", "mismatched", "another",
                  "wrong", "other", "not matching", "doesn't match", "don't match",
                  "does not match", "do not match", "a different", "differently",
                  "differently colored", "a differently colored", "unmatched",
                  "unmatching", "un matching", "mismatching")  # fmt: skip
CHOICE_WORDS = ("whichever", "whichever is easier", "whichever you like", "either",
                "doesn't matter which", "it doesn't matter which", "does not matter which",
                "no matter which", "either one", "any of them", "either of them",
                "whichever one", "you choose", "your choice", "up to you")  # fmt: skip
SEQUENCE = ("then", "and then", "after that", "afterwards", "next", "finally", "and finally",
            "followed by", "and after that", "later")  # fmt: skip
CORRECTION = ("no wait", "wait", "sorry", "i mean", "i meant", "no sorry", "no no", "oops",
              "scratch that", "make that", "or rather", "rather", "no i mean", "no",
              "actually", "not that", "i said", "that means", "which means", "meaning",
              "namely", "that is to say")  # fmt: skip
GLUE = ("use", "used", "using", "come", "comes", "made", "has", "have", "having", "got", "find",
        "you'd", "you would", "would", "might", "normally", "usually",
        "is", "are", "people", "someone", "something", "anything", "one", "things",
        "ones", "in it", "on it", "in them", "on them", "the alphabet", "in the alphabet",
        "alphabet", "letter", "earlier", "later", "than", "like", "look", "looks", "for",
        "with", "of", "in", "on", "to", "at", "by", "can", "could", "you", "your",
        "we", "as", "in that order", "in this order", "in the order i said",
        "in the order i named them", "in that sequence")  # fmt: skip
"""Words of a relative clause inside a description ('the things you use in the bathroom',
'the letters that come before G in the alphabet'): read only around a tag or test."""

QUESTION_WORDS = ("what", "what's", "whats", "how", "why", "when", "who", "which", "where's",
                  "is it", "are you", "do you", "can i", "tell me", "how's")  # fmt: skip


@dataclass(frozen=True)
class Entry:
    kind: str
    """NAME, CAT, GEN, COLOR, TAG, SUP, SIZE, POS, SHAPE, NUM, QUANT, DET, VERB, REL, LOC,
    CONJ, NEG, EXCEPT, REST, FILLER, AUX, ORDER, UNSUP, QUESTION, NEAREST, LETTER."""
    value: Any = None


def _verb_forms(verb: str) -> tuple[str, ...]:
    """'put' -> 'putting'; 'place' -> 'placing', 'placed'; 'pick up' -> 'picking up', 'picked
    up': the forms 'would you mind putting ...' and 'I'd like the apple placed ...' use."""
    first, _, rest = verb.partition(" ")
    tail = f" {rest}" if rest else ""
    if first in ("put", "set", "get", "cut"):
        return (first + first[-1] + "ing" + tail,)
    if first.endswith("e") and first not in ("see",):
        return (first[:-1] + "ing" + tail, first + "d" + tail)
    if (
        len(first) >= 3
        and first[-1] in "pgtb"
        and first[-2] in "aeiou"
        and first[-3] not in "aeiou"
    ):
        return (first + first[-1] + "ing" + tail, first + first[-1] + "ed" + tail)
    if first in ("go", "goes", "take", "make", "build", "hold", "bring", "throw", "lay", "give"):
        return ()
    return (first + "ing" + tail, first + "ed" + tail)


def _plural(word: str) -> tuple[str, ...]:
    if word.endswith(("s", "x", "ch", "sh")):
        return (word + "es",)
    if word.endswith("y") and word[-2:-1] not in "aeiou":
        return (word[:-1] + "ies",)
    if word.endswith("f"):
        return (word + "s", word[:-1] + "ves")
    return (word + "s",)


def _object_phrases() -> dict[str, set[str]]:
    """Phrase -> catalog names it names (singular and plural forms)."""
    out: dict[str, set[str]] = {}
    for name, e in catalog().items():
        phrases = {e.label.lower(), name.replace("_", " "), *(a.lower() for a in e.aliases)}
        if e.letter:
            low = e.letter.lower()
            phrases |= {f"letter {low}", f"{low} block", f"block {low}", f"letter {low} block"}
            phrases.discard(low)  # bare letters: tokens.py reads them by context
        for ph in phrases:
            for form in (ph, *_plural_phrase(ph)):
                out.setdefault(form, set()).add(name)
    return out


def _plural_phrase(phrase: str) -> tuple[str, ...]:
    head, _, last = phrase.rpartition(" ")
    if " of " in phrase:  # 'bag of chips' -> 'bags of chips'
        first, _, rest = phrase.partition(" of ")
        return tuple(f"{p} of {rest}" for p in _plural(first))
    return tuple(f"{head} {p}".strip() for p in _plural(last))


_CONTAINER_HEADS = frozenset({"plate", "plates", "dish", "dishes", "bowl", "bowls"})


@lru_cache(maxsize=1)
def _head_nouns() -> dict[str, set[str]]:
    """'bar' -> the chocolate bar and the bar of soap, 'hammer' -> the hammer and the claw
    hammer, 'plate' -> every plate: what the head word of a name can mean, so 'the bar' is
    understood (and asked about when several are in view)."""
    labels = {e.label.lower() for e in catalog().values()}
    nouns = {w for words in CATEGORY_NOUNS.values() for w in words} - _CONTAINER_HEADS
    out: dict[str, set[str]] = {}
    for phrase, names in _object_phrases().items():
        words = phrase.split()
        if len(words) < 2:
            continue
        of = len(words) > 2 and words[1] == "of"
        head = words[0] if of else words[-1]
        if len(head) < 3 or head in nouns or (of and head in labels):
            continue
        out.setdefault(head, set()).update(names)
    for phrase, names in _object_phrases().items():  # 'hammer' also means the hammer itself
        if phrase in out:
            out[phrase] |= names
    return out


@lru_cache(maxsize=1)
def plural_forms() -> frozenset[str]:
    """Name phrases that are plurals ('plates', 'apples', 'bags of chips')."""
    out: set[str] = set()
    for name, e in catalog().items():
        for ph in {e.label.lower(), name.replace("_", " "), *(a.lower() for a in e.aliases)}:
            out |= set(_plural_phrase(ph)) - {ph}
    return frozenset(out)


CATEGORY_NOUNS: dict[str, tuple[str, ...]] = {
    "letter": ("letter", "letter block", "letters", "letter blocks", "alphabet block",
               "alphabet blocks", "alphabet"),
    "block": ("block", "blocks", "cube", "cubes", "shape", "shapes", "brick", "bricks"),
    "bowl": ("bowl", "bowls"),
    "fruit": ("fruit", "fruits", "piece of fruit", "pieces of fruit", "fruity things"),
    "plate": ("plate", "plates", "dish", "dishes"),
    "snack": ("snack", "snacks", "treat", "treats", "junk food"),
    "daily": ("daily-use item", "daily-use items", "daily use item", "daily use items",
              "daily item", "daily items", "everyday item", "everyday items", "everyday object",
              "everyday objects", "toiletry", "toiletries", "household item", "household items",
              "personal items", "daily use stuff"),
    "tool": ("tool", "tools", "hand tool", "hand tools"),
    "box": ("box", "boxes"),
    "stationery": ("stationery", "stationary", "office supplies", "office supply",
                   "desk item", "desk items", "office item", "office items", "desk stuff",
                   "office stuff", "school supplies"),
}  # fmt: skip


@lru_cache(maxsize=1)
def lexicon() -> dict[str, Entry]:
    """Phrase -> meaning. Later tables win, so object names override generic readings."""
    lex: dict[str, Entry] = {}

    def add(words: Any, kind: str, value: Any = None) -> None:
        for w in words:
            lex[w] = Entry(kind, value if value is not None else w)

    add(GLUE, "GLUE")
    add(AUX, "AUX")
    add(FILLERS, "FILLER")
    add(DETERMINERS, "DET")
    add(CONJUNCTIONS, "CONJ")
    add(ORDER_WORDS, "ORDER")
    add(NEGATIONS, "NEG")
    add(EXCEPT, "EXCEPT")
    add(UNSUPPORTED_VERBS, "UNSUP")
    for verb in UNSUPPORTED_VERBS:  # 'the thing for turning screws', 'what hits nails'
        first, _, rest = verb.partition(" ")
        third = first + ("es" if first.endswith(("sh", "ch", "ss", "x", "o")) else "s")
        add((*_verb_forms(verb), third + (f" {rest}" if rest else "")), "UNSUP", verb)
    add(QUESTION_WORDS, "QUESTION")
    for word, sym in SYMMETRY.items():
        lex[word] = Entry("SYM", sym)
    add(STACK_NOUNS, "STACKNOUN")
    add(("starting with", "beginning with", "start with", "begin with", "starting from",
         "beginning from", "start from"), "STARTW")  # fmt: skip
    add(
        (
            "touch",
            "touching",
            "disturb",
            "disturbing",
            "bump",
            "bumping",
            "knock",
            "knocking",
            "mess with",
        ),
        "KEEPV",
    )
    add(KEEP_WORDS, "KEEPW")
    add(STAY_WORDS, "KEEPV", "stay")
    add(HANDS_OFF, "KEEPV", "off")
    add(CHOICE_WORDS, "CHOICE")
    add(SEQUENCE, "SEQ")
    add(MATCH_WORDS, "MATCH")
    add(MISMATCH_WORDS, "MISMATCH")
    for phrase in CORRECTION:
        if phrase not in lex or lex[phrase].kind in ("FILLER", "AUX", "GLUE"):
            lex[phrase] = Entry("CORR", phrase)
    add(
        (
            "nothing else",
            "nothing more",
            "no more",
            "and that's it",
            "that's all",
            "that is all",
            "only that",
            "and nothing else",
            "no others",
        ),
        "FILLER",
    )
    add(
        (
            "on top of each other",
            "on top of one another",
            "one on top of the other",
            "one on top of another",
            "on each other",
            "each other",
            "one another",
            "side by side",
            "together",
            "in a row",
            "in a line",
        ),
        "TOGETHER",
    )
    add(
        (
            "the other way round",
            "the other way around",
            "instead",
            "vice versa",
            "as before",
            "like before",
            "like you did",
            "for me please",
        ),
        "FILLER",
    )
    add(("color", "colors", "colored"), "COLORWORD")
    for kind, verbs in VERBS.items():
        for v in verbs:
            for form in (v, *_verb_forms(v)):
                prev = lex.get(form)
                kinds = (prev.value if prev and prev.kind == "VERB" else ()) + (kind,)
                lex[form] = Entry("VERB", kinds)
    add(("matching", "matched"), "MATCH")  # 'in its matching bowl': not the verb 'match'
    for word, (qty, direction) in {**SIZE_ADJ}.items():
        lex[word] = Entry("SIZE", (qty, direction))
    for word, pos in POSITION_ADJ.items():
        lex[word] = Entry("POS", pos)
    for word, shape in SHAPE_WORDS.items():
        lex[word] = Entry("SHAPE", shape)
    for word, rel in RELATIONS.items():
        lex[word] = Entry("REL", rel)
    add(NEAREST, "NEAREST")
    add(FARTHEST, "FARTHEST")
    for word, sup in SUPERLATIVES.items():
        lex[word] = Entry("SUP", sup)
    for word, q in QUANTIFIERS.items():
        lex[word] = Entry("QUANT", q)
    for word, n in NUMBER_WORDS.items():
        lex.setdefault(word, Entry("QUANT", n))
    for word, n in ORDINALS.items():
        lex.setdefault(word, Entry("ORD", n))
    add(LOCATIONS, "LOC")
    add(REST, "REST")
    add(GENERIC, "GEN")
    for cat, nouns in CATEGORY_NOUNS.items():
        add(nouns, "CAT", cat)
    colors = {e.color for e in catalog().values()}
    for c in colors:
        lex[c] = Entry("COLOR", c)
        lex[c + "ish"] = Entry("COLOR", c)
        lex[c + " colored"] = Entry("COLOR", c)
    for word, c in COLOR_WORDS.items():
        lex[word] = Entry("COLOR", c)
    for phrase, tag in tag_phrases().items():
        lex[phrase] = Entry("TAG", tag)
    category_words = {w for words in CATEGORY_NOUNS.values() for w in words} - _CONTAINER_HEADS
    for phrase, names in _object_phrases().items():
        if phrase not in category_words:  # 'cubes' are the blocks, not just the square one
            lex[phrase] = Entry("NAME", frozenset(names))
    for head, names in _head_nouns().items():
        current = lex.get(head)
        if current is None or current.kind in ("NAME", "CAT", "LOC", "WORD"):
            merged = set(names) | (
                set(current.value) if current and current.kind == "NAME" else set()
            )
            lex[head] = Entry("NAME", frozenset(merged))
    for phrase, entry in list(lex.items()):
        if "-" in phrase:  # tokens.py splits hyphenated words
            lex.setdefault(phrase.replace("-", " "), entry)
    for phrase in CORRECTION:
        if lex[phrase].kind in ("FILLER", "AUX", "GLUE"):
            lex[phrase] = Entry("CORR", phrase)
    lex["a"] = Entry("DET", "a")
    lex["one"] = Entry("GEN", "one")
    return lex


@lru_cache(maxsize=1)
def max_phrase_words() -> int:
    return max(len(p.split()) for p in lexicon())


def is_function(kind: str) -> bool:
    return kind in FUNCTION_KINDS
