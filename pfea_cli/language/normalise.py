"""Instruction text -> normalised words: lower case, British spellings, contractions (also typed
without the apostrophe), digits, and the phrasings the grammar reads in another form ('so its
behind', '..., which goes in', 'one per bowl', 'the letters of my initials', recognition slips
such as 'Sack the blocks')."""

from __future__ import annotations

import re

from pfea_cli.language.words import TOP_FIRST

SPELLING = {
    "colour": "color", "colours": "colors", "coloured": "colored", "grey": "gray",
    "organise": "organize", "organised": "organized", "centre": "center",
    "favourite": "favorite", "metre": "meter", "neighbouring": "neighboring",
    "tidy-up": "tidy up", "teh": "the", "hte": "the", "th": "the", "te": "the",
    "plz": "please", "pls": "please", "thx": "thanks", "u": "you", "ur": "your",
    "gimme": "give me", "wanna": "want to", "gonna": "going to", "lemme": "let me",
    "that's": "that is", "it's": "it is", "they're": "they are", "there's": "there is",
    "what's": "what is", "i'm": "i am", "you're": "you are", "we're": "we are",
    "won't": "will not", "can't": "cannot", "cannot": "can not", "shouldn't": "should not",
    "mustn't": "must not", "wouldn't": "would not", "couldn't": "could not",
    "didn't": "did not", "don't": "don't", "doesn't": "doesn't", "isn't": "isn't",
    "aren't": "aren't", "infront": "in front",
    # typed without the apostrophe
    "thats": "that is", "whats": "what is", "theyre": "they are", "youre": "you are",
    "dont": "don't", "doesnt": "doesn't", "isnt": "isn't", "arent": "aren't",
    "didnt": "did not", "cant": "can not", "wont": "will not", "shouldnt": "should not",
    "mustnt": "must not", "wouldnt": "would not", "couldnt": "could not",
    "thatd": "that'd", "itd": "it'd", "id": "i'd", "youd": "you'd", "plase": "please",
    "plese": "please", "pleas": "please", "pleae": "please", "pleease": "please",
}  # fmt: skip
DIGITS = {"1": "one", "2": "two", "3": "three", "4": "four", "5": "five", "6": "six",
          "7": "seven", "8": "eight"}  # fmt: skip
PUNCT = {",": ",", ".": ".", "!": ".", "?": "?", ";": ".", ":": ",", "—": ",", "–": ","}
_WORD = re.compile(r"[a-z0-9]+(?:'[a-z]+)?|[,.!?;:—–]")


def normalise(text: str) -> list[str]:
    """Lower-case words with British spellings, contractions and digits made uniform."""
    s = text.lower().replace("’", "'").replace("‘", "'").replace("`", "'")
    s = s.replace("-", " ").replace("/", " ").replace("&", " and ")
    s = re.sub(r"(\d)(st|nd|rd|th)\b", r"\1", s)
    s = re.sub(r"\b(left|right)[ -]hand\b", r"\1", s)  # 'the left-hand side', 'right hand'
    s = _sides_said(s)
    # 'to its left', 'on their right': to the left of it / them
    s = re.sub(
        r"\b(?:to|on|at) (its|their) (left|right)\b",
        lambda m: f"to the {m.group(2)} of {'it' if m.group(1) == 'its' else 'them'}",
        s,
    )
    s = _misheard(s)
    # 'right so i need ...', 'ok right, put ...': 'right' opening a sentence is no side
    s = re.sub(r"(^|[.!?] *)((?:ok |okay |so |um |uh |and |well )*)right\b(?! *(?:of|side|hand|one|"
               r"ones|block|blocks|plate|bowl|bowls|most|end|corner|edge|to|at|on|in|next))",
               r"\1\2", s)  # fmt: skip
    s = _towers(s)
    s = _orders_and_ends(s)
    s = _said_as_wishes(s)
    # 'one block per bowl', 'two per plate': one in each bowl
    s = re.sub(r"\b(one|two|three|1|2|3) (?:\w+ )?per\b", r"\1 in each", s)
    # 'the thing on the left end': on the far left
    s = re.sub(r"\b(?:on|at) the (?:far |very )?(left|right)(?: hand)? end\b", r"on the far \1", s)
    # 'the letters of my initials, f and p': the letters f and p
    s = re.sub(r"\b(?:the ones |the letters )?(?:of|from|in) my (?:initials|name)\b,?", r"", s)
    # ', nothing else moves', 'and nothing else should be moved': nothing else
    s = re.sub(r"\bnothing else (?:should |will |must |can |may |is to |gets? |is |be )*"
               r"(?:moves?|moved|changes?|goes anywhere|touched)\b", "nothing else", s)  # fmt: skip
    # '..., that one you leave alone': leave that one alone
    s = re.sub(r"\b(that one|this one|those|that|it|them) you (?:can |should |just )?"
               r"(leave|keep|don't touch|do not touch)\b", r"\2 \1", s)  # fmt: skip
    # '... except the green block, which goes in the blue bowl': put it in the blue bowl
    s = re.sub(r"(,|;|\.) ?(?:which|that|and that) (?:one )?(?:goes|go|should go|needs to go|"
               r"belongs|can go|has to go)\b", r"\1 put it", s)  # fmt: skip
    # 'leave that one alone', '..., not that one.': it
    s = re.sub(r"\b(?:that|this) one\b(?=\s*(?:alone|where|too|as well|$|[,.;!?]))", "it", s)
    # 'so its behind the box' (typed without the apostrophe): it is
    s = re.sub(r"\bits (?=(?:behind|in|inside|on|next|beside|near|left|right|between|under)\b)",
               "it is ", s)  # fmt: skip
    # 'grab the banana and put that one on the plate': it
    s = re.sub(
        r"\b(?:that|this) one (?=(?:on|in|into|onto|next|beside|near|to|behind)\b)", "it ", s
    )
    # 'move the marker so it's / so that it is to the right of ...': the place it goes
    s = re.sub(r"\bso (?:that )?(?:it's|it is|they're|they are|"
               r"(?:it|they) (?:ends? up|sits?|stands?|lies|lie)) ", "", s)  # fmt: skip
    words: list[str] = []
    for w in _WORD.findall(s):
        w = SPELLING.get(w, w)
        w = DIGITS.get(w, w)
        w = PUNCT.get(w, w)
        words += w.split()
    return _elided_counts(words)


def _sides_said(s: str) -> str:
    """'on the left side', 'to the cup's left', '... while leaving X where it is'."""
    s = re.sub(r"\b(on|to|at) the (left|right) side\b", r"\1 the \2", s)  # 'on the left side'
    # 'to the cup's left', 'on the plates right side': to the left of the cup
    s = re.sub(r"\b(?:on|to|at) the (\w+?)(?:'s|s') (left|right)(?: side)?\b",
               r"to the \2 of the \1", s)  # fmt: skip
    s = re.sub(r"\b(?:on|to|at) the (cup|plate|box|bowl|tray|stapler|marker|mug)s (left|right)"
               r"(?: side)?\b", r"to the \2 of the \1", s)  # fmt: skip
    # '... while leaving everything else where it is': and leave
    s = re.sub(
        r",? (?:while|whilst) (leaving|keeping)\b",
        lambda m: f", and {m.group(1)[:-3] if m.group(1) != 'leaving' else 'leave'}",
        s,
    )
    return s


def _said_as_wishes(s: str) -> str:
    """'the lemon can go on the plate', 'i would like the apple to go next to the cup': the
    placement, said as what may or should happen."""
    # 'with four or more sides': at least four
    s = re.sub(r"\b(\w+) or (more|fewer|less) (sides|corners|edges)\b",
               lambda m: f"at {'least' if m.group(2) == 'more' else 'most'} {m.group(1)} "
               f"{m.group(3)}", s)  # fmt: skip
    # 'mix them up so every block sits in a bowl that's not its colour': put every block in ...
    s = re.sub(r"\b(?:mix|shuffle|swap) (?:them|the \w+|those|these)(?: up| around| round)? so "
               r"(?:that )?(every|each|all the|the) (\w+) (?:sits?|goes|go|is|are|ends? up|"
               r"lands?) in\b", r"put \1 \2 in", s)  # fmt: skip
    # 'the letter with the curvy bit': with a curve
    s = re.sub(r"\b(curvy|curved|round|rounded|straight|pointy) (?:bit|part|line|side|edge)s?\b",
               r"\1", s)  # fmt: skip
    # 'the one left', 'the ones that are left', 'what's left': what remains, not the left side
    s = re.sub(
        r"\bthe (one|ones|thing|things)(?: that is| that's| that are| which is| which are)?"
        r" left\b(?! (?:of|side|hand|end|corner|edge))",
        lambda m: "the other one" if m.group(1) in ("one", "thing") else "the others",
        s,
    )
    s = re.sub(r"\b(?:what's|whats|what is|whatever is|whatever's) (?:left|remaining)\b(?! of)",
               "the rest", s)  # fmt: skip
    # 'the lemon can go on the plate': goes
    s = re.sub(r"\b(?:can|could|should|will|must|shall|may|might|has to|have to|needs to|need to)"
               r" (?:go|be put|be placed|be moved|end up|sit)\b", "go", s)  # fmt: skip
    # 'next to the box on the left': to the left of the box
    s = re.sub(r"\b(?:next to|beside|by) (the (?:\w+ )?\w+) on (?:the|its|their) (left|right)"
               r"(?: side)?\b", r"to the \2 of \1", s)  # fmt: skip
    # 'i would like the apple to go next to the cup': put the apple next to the cup
    s = re.sub(r"\b(?:i would like|i'd like|id like|i want|i need|i'd love|i would love) ((?:the |"
               r"all the |both )[a-z ]+?) to (?:go|be|end up|sit|get put|be put|be placed) ",
               r"put \1 ", s)  # fmt: skip
    return s


def _towers(s: str) -> str:
    """How people describe a stack's layers, in the form the stack grammar reads."""
    # 'the largest at the bottom working up to the smallest': the smallest on top
    s = re.sub(r",? (?:working|going|building|moving|and so on|all the way)(?: all the way)? up to "
               r"(the \w+(?: one)?)\b", r" and \1 on top", s)  # fmt: skip
    # 'the green block at the base of a tower': at the bottom
    s = re.sub(r"\bat the (?:base|bottom|foot) of (?:a|the|one) (?:little |single )?"
               r"(?:tower|stack|pile)\b", "at the bottom", s)  # fmt: skip
    # '... and leave them as two little towers': how the stacks end up, said again
    s = re.sub(r"[,.]? ?(?:and )?leave (?:them|it|those) (?:as|like|in) (?:two|2|three|separate)"
               r"(?: little| small| separate)? (?:towers|stacks|piles)\b", "", s)  # fmt: skip
    # 'make two towers: the triangle on the square, ...': the placements say what the towers are
    s = re.sub(r"\b(?:(?:make|build|do|create) (?:me )?)?(?:two|2|three|3|a couple of|a few|some|"
               r"separate) (?:little |small |separate )?(?:towers|stacks|piles)\b(?: of (?:two|2))?"
               r"(?: please)? ?[,:;.]? ?(?:with |of |like this |like so )?", "", s)  # fmt: skip
    # 'stack the letters so the a is at the bottom the f is on top of it then the h': then the f
    if re.search(r"\b(?:stack|tower|pile)", s):
        s = re.sub(r"(?:,? (?:and|then))?,? ((?:the )?\w+(?: block| one| letter)?) (?:is|goes|sits)"
                   r" on(?: top of)? (?:it|that|that one)\b", r" then \1", s)  # fmt: skip
    # 'stack the blocks, triangle last': the last one goes on top
    s = re.sub(r"\b(stack|pile|tower|top of each other|on one another)\b(.*?),? (?:with )?"
               r"((?:the )?\w+(?: block| one| letter)?) (?:last|at the end)\b",
               r"\1\2 with \3 on top", s)  # fmt: skip
    return s


_HEARD_VERB = {"sack": "stack", "tack": "stack", "stap": "stack", "stuck": "stack",
               "up": "put", "pot": "put", "but": "put", "pu": "put", "pur": "put",
               "puth": "put"}  # fmt: skip
"""What a recogniser makes of a command's first word ('Sack the letter blocks', 'Up the
apple on the plate'): read as the verb when an object follows."""


def _misheard(s: str) -> str:
    """Recognition slips in the words around the objects, which no object name corrects."""
    s = re.sub(r"^(\w+)(?= (?:the|all|each|every|a)\b)",
               lambda m: _HEARD_VERB.get(m.group(1), m.group(1)), s)  # fmt: skip
    # 'stack them and / an alphabetical order': in
    s = re.sub(r"\b(?:and|an|on|at) (ascending|descending|alphabetical|reverse) order\b",
               r"in \1 order", s)  # fmt: skip
    # 'split the fruit evenly across the plates': between
    s = re.sub(r"\b((?:divide|split|share|distribute|spread)\b.*?) (?:evenly |equally |fairly )?"
               r"(?:across|among|amongst|over)\b", r"\1 between", s)  # fmt: skip
    s = re.sub(r"\b(divide|split|share|distribute|spread)(.*?) (?:evenly|equally|fairly)\b",
               r"\1\2", s)  # fmt: skip
    # 'now put the banana on it too': on it (the 'too' is in the pronoun)
    s = re.sub(r"\b((?:in|on|into|onto) (?:it|them)),? (?:too|as well|also)\b", r"\1", s)
    # 'the A right at the top', 'at the very bottom': at the top
    s = re.sub(r"\bright (?=(?:at|on|to) (?:the )?(?:very )?(?:top|bottom|base)\b)", "", s)
    s = re.sub(r"\bthe very (?=top|bottom)", "the ", s)
    # 'in abc order', 'in a to z order': alphabetical
    s = re.sub(r"\b(?:abc|a b c|a to z|a through z)(?= order\b)", "alphabetical", s)
    # 'the eff', 'letters aitch and pee': a letter spelled out (as a recogniser writes it)
    s = re.sub(r"\b(the|letter|letters|and|or|a|an|on|of|with) (ay|bee|dee|eff|gee|aitch|haitch|"
               r"jay|kay|ell|pee|cue|ess|tee|vee|ex|zed|zee)\b",
               lambda m: f"{m.group(1)} {_SPELLED[m.group(2)]}", s)  # fmt: skip
    s = re.sub(r"\b(ay|bee|dee|eff|gee|aitch|haitch|jay|kay|ell|pee|cue|ess|tee|vee|ex|zed|zee)"
               r"(?= (?:and|or|block|blocks)\b)", lambda m: _SPELLED[m.group(1)], s)  # fmt: skip
    # 'put em in the box': them
    s = re.sub(r"(?<!the )(?<!letter )\bem\b", "them", s)
    # 'the block that says h', 'the one marked p', 'the capital a', 'the block with an a on it'
    s = re.sub(r"\b(block|one|cube|letter)s? (?:that says|that reads|saying|marked|labelled|"
               r"labeled|showing|with the letter|with an?) ([a-z])(?: on it)?\b", r"letter \2",
               s)  # fmt: skip
    s = re.sub(r"\b(?:capital|uppercase|upper case|big letter) ([a-z])\b", r"\1", s)
    # 'the letter closest to the end of the alphabet': the last one in alphabetical order
    s = re.sub(r"\b(?:closest|nearest) to the (?:end|start|beginning) of the alphabet\b",
               lambda m: "last in the alphabet" if "end" in m.group(0) else "first in the alphabet",
               s)  # fmt: skip
    # 'in the bowls but not the matching ones', '..., just not its own colour': a mismatch
    s = re.sub(r"\b(bowls?|plates?)[,]? (?:but |just |only |as long as it's |so long as it's )?"
               r"not (?:in )?(?:the |their |its )?(?:matching (?:ones?|bowls?|plates?)|"
               r"(?:ones?|bowls?|plates?) (?:of|in|with) (?:the same|their own|its own|their|its)"
               r" colou?rs?|(?:ones?|bowls?|plates?) that match(?:es)?(?: it| them| their colou?rs?"
               r"| its colou?r)?|(?:its|their) own colou?rs?|(?:its|their) colou?rs?|same colou?r)"
               r"(?: ones?| bowls?)?\b", r"\1 that don't match their color", s)  # fmt: skip
    # 'place summer fruits into the white plate': some of the fruits
    return re.sub(r"\bsummer (?=fruits?|things|blocks|items|tools|snacks)", "some of the ", s)


_SPELLED = {"ay": "a", "bee": "b", "dee": "d", "eff": "f", "gee": "g", "aitch": "h",
            "haitch": "h", "jay": "j", "kay": "k", "ell": "l", "pee": "p", "cue": "q", "ess": "s",
            "tee": "t", "vee": "v", "ex": "x", "zed": "z", "zee": "z"}  # fmt: skip
"""Letter names as words."""

COUNTED_NOUNS = frozenset({"corners", "corner", "sides", "side", "edges", "edge", "points",
                            "vertices", "legs", "holes"})  # fmt: skip
"""What a shape is counted by ('with three corners')."""
_COUNT_WORDS = frozenset({"one", "two", "three", "four", "five", "six", "seven", "eight"})


def _elided_counts(words: list[str]) -> list[str]:
    """'the shape with three corners on the one with four': four corners (the noun said once)."""
    noun, out = "", []
    for k, w in enumerate(words):
        out.append(w)
        prev = words[k - 1] if k else ""
        nxt = words[k + 1] if k + 1 < len(words) else ""
        if w in _COUNT_WORDS and prev in ("with", "has", "have", "having"):
            if nxt in COUNTED_NOUNS:
                noun = nxt if nxt.endswith("s") else nxt + "s"
            elif noun and (nxt in _ENDERS or not nxt.isalpha()):
                out.append(noun if w != "one" else noun[:-1])
    return out


_ENDERS = frozenset(
    {
        "",
        "on",
        "in",
        "into",
        "onto",
        "and",
        "then",
        "next",
        "to",
        "at",
        "is",
        "please",
        "beside",
        "under",
        "below",
        "above",
        "behind",
    }
)


def _stack_direction(s: str) -> str:
    """'stack p, h, f and a from the bottom up' / 'bottom to top': in the order said, the first
    at the bottom; 'top to bottom' / 'from the top down': the first on top. 'In order of how
    many sides they have': by number of sides."""
    s = re.sub(
        r",? (?:from )?(?:the )?bottom (?:to (?:the )?top|up(?:wards)?)\b", " in that order", s
    )
    s = re.sub(r",? (?:from )?(?:the )?top (?:to (?:the )?bottom|down(?:wards)?)\b",
               f" {TOP_FIRST}", s)  # fmt: skip
    s = re.sub(r",? starting (?:from|at|with) the top\b", f" {TOP_FIRST}", s)
    s = re.sub(r",? starting (?:from|at|with) the bottom\b", " in that order", s)
    return re.sub(r"\bin order of how many (sides|corners|edges|points)(?: (?:they|it) (?:have|has"
                  r"|got))?", r"by number of \1", s)  # fmt: skip


def _orders_and_ends(s: str) -> str:
    """The request said as a wish ('what i want you to do is ...'), stacks said bottom up or top
    down, the ends of a row or of the alphabet, 'non food items', 'what you use to ...'."""
    s = _requests(s)
    s = re.sub(r"\bnon (\w+) (items|things|stuff|objects|ones)\b", r"\2 that aren't \1", s)
    # 'the letter made only of straight lines': the lines, not 'only' that letter
    s = re.sub(
        r"\b(made|consisting|built)(?: entirely| only| just| purely)? (?:out )?of\b", r"\1 of", s
    )
    s = re.sub(r"\bwith (?:only|just) (straight|curved|curvy|round)\b", r"with \1", s)
    s = re.sub(r"(^|\bput |\bmove |\btake )what (?=you (?:use|need|want) (?:to|for)\b)",
               r"\1the thing ", s)  # fmt: skip
    # 'so what i want you to do is take ...', 'what i'd like is for you to ...': the request
    s = re.sub(r"\b(?:so |and |ok |okay )?what (?:i|we) (?:want|need|would like|'d like|d like)"
               r" (?:you to do |for you to do )?is (?:for you to |to |that you )?", "",
               s)  # fmt: skip
    # 'so the first letter of the alphabet is on top': the earliest letter (one description)
    s = re.sub(
        r"\bthe (first|last) letter (?:of|in) the alphabet\b",
        lambda m: "the earliest letter" if m.group(1) == "first" else "the latest letter",
        s,
    )
    # 'the last fruit on the right', 'the first block on the left': the one at that end
    s = re.sub(r"\b(?:very )?(?:last|first) ((?:\w+ )?)(?:one )?on the (?:far |very )?"
               r"(left|right)\b", r"\1on the far \2", s)  # fmt: skip
    return _stack_direction(s)


_TABLE = r"(?:my |the |this |your )?(?:desk|table|workspace|tabletop)"
_SHAPE_SIDES = {"triangle": "three", "square": "four", "pentagon": "five", "hexagon": "six"}


def _requests(s: str) -> str:
    """How people wrap a request: 'here's what i need', 'sort the blocks by putting each one
    into ...', 'pack up', 'but do it in alphabetical order', 'skip the h', 'the toothbrush
    should not be moved'."""
    s = re.sub(r"\b(?:so |ok |okay )?here(?:'s| is) what (?:i|we) (?:need|want|would like|'d like)"
               r"(?: you to do)?\b", "", s)  # fmt: skip
    s = re.sub(r"\b(?:sort|tidy|organi[sz]e|clean|clear|arrange)(?: up)? (.+?),? by (?:putting|"
               r"placing|moving|dropping) (?:each one |each of them |them all |them |it |every one"
               r" |all of them )?",
               lambda m: "put " if re.fullmatch(_TABLE, m.group(1)) else f"put {m.group(1)} ",
               s)  # fmt: skip
    s = re.sub(r"\b(pack|box) up\b", r"\1", s)
    # 'whatever's on the far left' (but 'whatever's left' is the rest, _said_as_wishes)
    s = re.sub(r"\bwhatever(?:'s| is)\b(?! (?:left|remaining)\b)", "the thing", s)
    s = re.sub(r"\b(on the (?:far |very )?(?:left|right)) of the (?:desk|table)\b", r"\1", s)
    # 'of the letters on the table, take the one after f': the one after f
    s = re.sub(r"^(?:of|from|out of) (?:all )?the \w+(?: on the (?:table|desk)| here)?,? "
               r"(?=(?:take|put|move|grab|pick up|get) the one\b)", "", s)  # fmt: skip
    # 'the one that comes next after f': after f; 'backwards through the alphabet': reversed
    s = re.sub(r"\b(?:that|which) (?:comes?|is) (?:next |right |just |directly |straight )?"
               r"(after|before)\b", r"\1", s)  # fmt: skip
    s = re.sub(r"\b(?:going |counting )?backwards? (?:through|in) the alphabet\b",
               "in reverse alphabetical order", s)  # fmt: skip
    # 'the five-sided block': the block with five sides
    s = re.sub(r"\bthe (three|four|five|six|[3-6]) sided (block|shape|one|piece)\b",
               r"the \2 with \1 sides", s)  # fmt: skip
    # '... the fewest sides at the bottom and the one with the most at the top': the most sides
    s = re.sub(r"(\bwith the (?:most|fewest|least) (sides|corners|edges)\b.*?\bwith the "
               r"(?:most|fewest|least))\b(?! (?:sides|corners|edges))", r"\1 \2", s)  # fmt: skip
    # 'the one with more corners than the square': more than four (a shape's name says how many)
    s = re.sub(r"\b(more|fewer|less) (sides|corners|edges) than (?:the |a )?(triangle|square|"
               r"pentagon|hexagon)(?: block| one| shape)?\b",
               lambda m: f"{m.group(1)} than {_SHAPE_SIDES[m.group(3)]} {m.group(2)}",
               s)  # fmt: skip
    # 'so the one with the fewest sides is at the bottom': with the fewest sides at the bottom
    s = re.sub(r"\b(?:so (?:that )?)?the one (with the (?:most|fewest|least) (?:sides|corners|"
               r"edges)) (?:is|goes|sits|ends up) (at the bottom|on (?:the )?top|at the top)\b",
               r"\1 \2", s)  # fmt: skip
    # 'and then stick the clip on top': on top of the pile just made
    s = re.sub(r"\b((?:then|and) (?:stick|put|place|set|pop|add) (?:the |that )?\w+(?: \w+)? on "
               r"top)(?= *$| *[,.])", r"\1 of it", s)  # fmt: skip
    # 'move the f so its just to the left of the a': to the left of the a
    s = re.sub(r",? so (?:that )?(?:it's|its|it is|they're|theyre|they are|it ends up|it sits)"
               r" (?:just |right |directly |now )?(?=(?:to the|to its|next to|in front|behind"
               r"|beside|on|in|near|left of|right of|between)\b)", " ", s)  # fmt: skip
    # 'okay three things: put ...', 'colour swap time:': a preface, no content
    s = re.sub(r"^(?:(?:ok|okay|so|right|alright) )?(?:two|three|four|a few|couple of) things:?"
               r" |^[a-z ]{0,20} time: ", "", s)  # fmt: skip
    s = re.sub(r"\b(?:,? (?:but|and) )?do (?:it|this|that|them) (alphabetically|in (?:\w+ ){0,2}"
               r"order)\b", r" \1", s)  # fmt: skip
    s = re.sub(r"\b(?:,? (?:but|and) )?(?:skip|leave out|miss out) (the|that|this)\b",
               r" except \1", s)  # fmt: skip
    return re.sub(r"\b(the (?:\w+ ){0,2}?\w+) (?:should|must|shall|will|can|may)(?: not|n't) (?:be "
                  r"moved|be touched|move)\b", r"don't move \1", s)  # fmt: skip
