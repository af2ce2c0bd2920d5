"""The closed classes of English a tabletop command uses, as data: verbs, relations,
quantifiers, fillers, negations, corrections ... (language/lexicon.py turns them, with the
catalog's object phrases, into what each phrase means)."""

from __future__ import annotations

from typing import Any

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
    "to finish", "to finish off",
    "hi", "hello", "hi there", "hello there", "hey there", "thanks a lot", "thanks so much",
    "thank you so much", "thanks a bunch", "much appreciated", "maybe", "perhaps", "at all",
    "that'd be great", "that would be great", "that'd be lovely", "that would be lovely",
    "that'd be nice", "that would be nice", "if you can also", "great", "awesome", "lovely",
    "good job", "nice one", "really", "i'd really appreciate it if you could",
    "i would really appreciate it if you could", "i'd really like you to", "could you maybe",
    "can you maybe", "i guess", "i think", "obviously", "of course", "honestly", "itself",
    "themselves", "any way you like", "in any order", "in whatever order", "whatever order",
    "in whichever order", "the order doesn't matter", "order doesn't matter",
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
        "fetch", "collect", "gather", "pile", "put back", "stash", "plonk", "slip",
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

BESIDE_RELATIONS = frozenset({"near", "left_of", "right_of", "in_front_of", "behind"})
"""Relations that put a thing by another (not in or on it)."""

TOP_FIRST = "in that order top first"
"""What normalise makes of 'from top to bottom', 'starting from the top': the order said,
its first on top (stacking reads it; plain 'in that order' puts the first at the bottom)."""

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
    "earliest": ("letter", "min"), "latest": ("letter", "max"),
    # the camera looks from the user's side
    "closest to the camera": ("front", "max"), "nearest the camera": ("front", "max"),
    "nearest to the camera": ("front", "max"), "furthest from the camera": ("front", "min"),
    "farthest from the camera": ("front", "min"),
    "farthest from the robot": ("front", "max"), "furthest from the robot": ("front", "max"),
    "farthest from you": ("front", "max"), "furthest from you": ("front", "max"),
    "farthest from me": ("front", "min"), "furthest from me": ("front", "min"),
}  # fmt: skip
for _side, _q in (("left", ("left", "max")), ("right", ("right", "max")),
                  ("front", ("front", "max")), ("back", ("front", "min"))):  # fmt: skip
    for _form in ("furthest to the {}", "farthest to the {}", "furthest on the {}",
                  "farthest on the {}", "most to the {}", "the most to the {}",
                  "furthest over to the {}", "farthest over to the {}", "all the way to the {}",
                  "all the way on the {}", "all the way over on the {}", "way over on the {}",
                  "way over to the {}", "closest to the {} edge", "nearest the {} edge",
                  "nearest to the {} edge", "closest to the {}", "nearest the {}",
                  "nearest to the {}", "furthest {}", "farthest {}"):  # fmt: skip
        SUPERLATIVES.setdefault(_form.format(_side), _q)
SUPERLATIVES.update({"furthest forward": ("front", "max"), "farthest forward": ("front", "max"),
                     "most forward": ("front", "max")})  # fmt: skip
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
                "whichever one", "you choose", "your choice", "up to you",
                "i don't mind which", "i don't mind which two", "i don't mind which one",
                "i honestly don't mind which", "i honestly don't mind which two",
                "i don't care which", "i don't care which one")  # fmt: skip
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
        "in the order i named them", "in that sequence", TOP_FIRST)  # fmt: skip
"""Words of a relative clause inside a description ('the things you use in the bathroom',
'the letters that come before G in the alphabet'): read only around a tag or test."""

QUESTION_WORDS = ("what", "what's", "whats", "how", "why", "when", "who", "which", "where's",
                  "is it", "are you", "do you", "can i", "tell me", "how's")  # fmt: skip

STARTING_WITH = (
    "starting with",
    "beginning with",
    "start with",
    "begin with",
    "starting from",
    "beginning from",
    "start from",
)
"""'stack them starting with the hexagon': the bottom of a stack."""

TOUCH_WORDS = (
    "touch",
    "touching",
    "disturb",
    "disturbing",
    "bump",
    "bumping",
    "knock",
    "knocking",
    "mess with",
)
"""What a leave-alone forbids ('without touching the cup')."""

NOTHING_ELSE = (
    "nothing else",
    "nothing more",
    "no more",
    "and that's it",
    "that's all",
    "that is all",
    "only that",
    "and nothing else",
    "no others",
)
"""'... and nothing else': said after a command, no content of its own."""

TOGETHER_WORDS = (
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
)
"""An arrangement of several things ('on top of each other', 'in a row')."""

ASIDE_WORDS = (
    "the other way round",
    "the other way around",
    "instead",
    "vice versa",
    "as before",
    "like before",
    "like you did",
    "for me please",
)
"""Asides with no content ('vice versa', 'like you did')."""
