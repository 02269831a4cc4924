"""A shallow reading of one protocol sentence for the safety checker.

The sentence is tokenised with `protoact.nlp.tokenize`, every word reduced to a lemma, and the cue
tables of `protoact.safety.lexicon` looked up (longest entry first). What comes out is a `Reading`:

- liquid events: a verb that discards, takes or keeps something, with its object (the first
  liquid or sample named after it in the clause, the antecedent of "it"/"them", or for a passive
  "was discarded" the nearest one before it), whether it is negated, and for a take verb
  ("aspirate", "remove") whether it sends the object to waste or keeps it;
- device events: a device named after a source preposition ("from", "out of": taken out) or a
  destination one ("into", "to", "in": put in), negated or not, and the verbs that run a device;
- prepositional phrases: the words after each source and destination preposition, to compare with
  the source and destination parameters of an item;
- whether the sentence is optional / an alternative, or conditional.

Readings are cached per sentence: review() is called once per program item and most sentences
give several items.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

from protoact.nlp.tokenize import tokenize
from protoact.safety import lexicon as lx

# --- lemmas --------------------------------------------------------------------------------------


def _entries(table) -> list[tuple[str, ...]]:
    return [e if isinstance(e, tuple) else (e,) for e in table]


_TABLES = [v for k, v in vars(lx).items() if k.isupper() and isinstance(v, frozenset)]
VOCAB = frozenset(w for t in _TABLES for e in _entries(t) for w in e) | frozenset(lx.IRREGULAR.values()) | {
    w for t in lx.DEVICES.values() for e in _entries(t) for w in e} | set(lx.TRIGGERS)


def _british(w: str) -> str:
    for gb, us in (("isation", "ization"), ("ise", "ize"), ("ised", "ized"), ("ising", "izing"), ("yse", "yze"),
                   ("ysed", "yzed"), ("ysing", "yzing"), ("our", "or"), ("ae", "e"), ("oe", "e")):
        if w.endswith(gb) or (gb in ("ae", "oe") and gb in w):
            return w.replace(gb, us) if gb in ("ae", "oe") else w[: -len(gb)] + us
    return w


@lru_cache(maxsize=8192)
def lemma(word: str) -> str:
    """The lemma of a (lower-case) word as the cue tables spell it; unknown words lose a plural -s."""
    w = word.lower().replace("’", "'")
    if w in lx.IRREGULAR:
        return lx.IRREGULAR[w]
    if w in VOCAB:
        return w
    for form in (w, _british(w)):
        candidates = []
        if form.endswith("ies"):
            candidates.append(form[:-3] + "y")
        if form.endswith("es"):
            candidates.append(form[:-2])
        if form.endswith("s"):
            candidates.append(form[:-1])
        if form.endswith("ed"):
            candidates += [form[:-2], form[:-1]]
            if len(form) > 4 and form[-3] == form[-4]:
                candidates.append(form[:-3])
        if form.endswith("ing"):
            candidates += [form[:-3], form[:-3] + "e"]
            if len(form) > 5 and form[-4] == form[-5]:
                candidates.append(form[:-4])
        for c in candidates:
            if c in VOCAB:
                return c
        if form in VOCAB:
            return form
    return w[:-1] if len(w) > 3 and w.endswith("s") and not w.endswith("ss") else w


def content_lemmas(text: str) -> list[str]:
    """Lemmas of the meaningful words of a parameter value or phrase."""
    return [lem for t in tokenize(text) if (lem := lemma(t.text)) not in lx.FUNCTION_WORDS and (t.text[0].isalnum())]


# --- matching tables -----------------------------------------------------------------------------


_COMBINED: dict[str, list[tuple[int, tuple[str, ...]]]] = {}


class _Index:
    """A cue table: its (multi-word) entries are looked up once per sentence (`Reading.hits`)."""

    def __init__(self, *tables) -> None:
        self.id = len(_INDEXES)
        _INDEXES.append(self)
        for table in tables:
            for e in _entries(table):
                _COMBINED.setdefault(e[0], []).append((self.id, e))
        for v in _COMBINED.values():
            v.sort(key=lambda x: len(x[1]), reverse=True)


_INDEXES: list[_Index] = []


_NO_HITS: dict[int, int] = {}  # shared, never written


def _hits(lemmas: list[str]) -> list[dict[int, int]]:
    """For every position, the cue tables with an entry starting there -> the entry's length (longest)."""
    out = []
    for i, lem in enumerate(lemmas):
        entries = _COMBINED.get(lem)
        if entries is None:
            out.append(_NO_HITS)
            continue
        here: dict[int, int] = {}
        for index_id, e in entries:
            if index_id not in here and (len(e) == 1 or tuple(lemmas[i:i + len(e)]) == e):
                here[index_id] = len(e)
        out.append(here)
    out.append(_NO_HITS)  # one past the end: look-ups at n find nothing
    return out


DISCARD = _Index(lx.DISCARD_VERBS)
TAKE = _Index(lx.TAKE_VERBS)
KEEP = _Index(lx.KEEP_VERBS)
DELIVER = _Index(lx.DELIVER_VERBS)
WASTE = _Index(lx.WASTE_LIQUIDS)
SAMPLE = _Index(lx.SAMPLES)
NEUTRAL = _Index(lx.NEUTRAL_LIQUIDS)
NOT_THING = _Index(lx.NOT_THINGS)
TO_WASTE = _Index(lx.TO_WASTE)
NEG = _Index(lx.NEGATION)
OPTION = _Index(lx.OPTION)
CONDITION = _Index(lx.CONDITION)
SOURCE = _Index(lx.SOURCE_PREPS)
TARGET = _Index(lx.TARGET_PREPS)
DEVICE_PREP = _Index(lx.DEVICE_PREPS)
PHRASE_STOP = _Index(lx.PHRASE_STOP, lx.CLAUSE_BREAK)
ANY_VERB = _Index(lx.DISCARD_VERBS, lx.TAKE_VERBS, lx.KEEP_VERBS, lx.DELIVER_VERBS, lx.PLACE_VERBS,
                  lx.REMOVE_VERBS, lx.RUN_VERBS)
DEVICES = {name: _Index(terms) for name, terms in lx.DEVICES.items()}
RUN = _Index(lx.RUN_VERBS)
STAY = _Index(lx.STAY_VERBS)
SPIN = _Index(lx.SPIN_VERBS)
REMOVE = _Index(lx.REMOVE_VERBS)
PLACE = _Index(lx.PLACE_VERBS)
PRONOUNS = frozenset({"it", "them", "this", "these", "those"})
BE = frozenset({"is", "are", "was", "were", "be", "been", "being", "get", "gets", "got"})
HARD_BREAK = frozenset({";", ".", ":", "!", "?", "(", ")", "then"})
SKIPPABLE = frozenset({"the", "a", "an", "all", "each", "any", "remaining", "entire", "whole", "your", "its"})

# --- the reading ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Thing:
    """A liquid or sample named in the sentence."""

    category: str  # "waste" | "sample" | "sample_liquid" | "neutral"
    text: str
    position: int


@dataclass(frozen=True)
class LiquidEvent:
    kind: str  # "discard" | "keep" | "take_discard" | "take_keep"
    verb: str
    position: int
    negated: bool
    object: Thing | None
    solid: str | None = None  # a discard of a column, a tip, a tube...: the solid's word


@dataclass(frozen=True)
class DeviceEvent:
    kind: str  # "from" | "into"
    device: str
    position: int
    negated: bool


@dataclass
class Reading:
    words: list[str]
    lemmas: list[str]
    things: list[Thing] = field(default_factory=list)
    liquid: list[LiquidEvent] = field(default_factory=list)
    devices: list[DeviceEvent] = field(default_factory=list)
    run_verbs: list[tuple[str, int]] = field(default_factory=list)  # (lemma, position)
    sources: list[list[str]] = field(default_factory=list)  # content lemmas after each source preposition
    targets: list[list[str]] = field(default_factory=list)
    hits: list[dict[int, int]] = field(default_factory=list)
    thing_at: dict[int, Thing] = field(default_factory=dict)  # every word position of a thing -> it
    spin_position: int | None = None  # the last centrifugation verb
    option: str | None = None
    condition: str | None = None
    has_duration: bool = False

    def hit(self, i: int, index: _Index) -> int:
        """Length of the entry of `index` starting at word i (0: none)."""
        return self.hits[i].get(index.id, 0) if 0 <= i < len(self.hits) else 0

    def noun_at(self, i: int) -> bool:
        """The word at i follows a determiner or a preposition ("the plate", "into culture"): not a verb."""
        return i > 0 and self.words[i - 1] in _NOT_A_VERB_AFTER

    def stays(self, i: int) -> bool:
        """The verb that governs the preposition at i leaves the object where it is put ("return it to",
        "put it back in")."""
        if self.lemmas[i] == "back":
            return True
        for j in range(i - 1, max(-1, i - 9), -1):
            if self.lemmas[j] in HARD_BREAK or self.lemmas[j] in (",", "and"):
                return False
            if STAY.id in self.hits[j]:
                return True
        return False

    def negated(self, i: int) -> bool:
        """A negation cue within reach before position i, in the same clause."""
        lemmas = self.lemmas
        for j in range(i - 1, max(-1, i - 1 - lx.NEGATION_SCOPE), -1):
            if lemmas[j] in HARD_BREAK or lemmas[j] == ",":
                return False
            if self.hit(j, NEG):
                return True
        return False


_DURATION_UNITS = frozenset({"s", "sec", "second", "min", "minute", "h", "hr", "hour", "d", "day", "overnight",
                             "night", "week", "o/n"})


_DETERMINERS = frozenset({"the", "a", "an", "this", "these", "each", "all", "of"})
_OUTCOMES = frozenset({"collect", "harvest", "isolate", "recover", "gather", "obtain"})
_ADVERBS = frozenset({"then", "also", "now", "again", "first", "immediately", "subsequently", "next", "further",
                      "not", "never"})
_STATE = frozenset({"already", "previously", "earlier"})
_NOT_A_VERB_AFTER = _DETERMINERS | {"into", "in", "from", "onto", "on", "per", "your", "its", "their",
                                    "fresh", "new", "another", "second"}


@lru_cache(maxsize=2048)
def read(sentence: str) -> Reading:
    tokens = [t for t in tokenize(sentence) if t.text not in ("-", "–", "'", "’")]
    words = [t.text.lower() for t in tokens]
    lemmas = [lemma(w) if w[0].isalnum() else w for w in words]
    r = Reading(words, lemmas, hits=_hits(lemmas))
    n = len(lemmas)
    _things(r, n)
    r.thing_at = {t.position + k: t for t in r.things for k in range(len(t.text.split()))}
    depth = 0  # inside brackets: a remark, not a step
    for i in range(n):
        lem = lemmas[i]
        depth += (lem == "(") - (lem == ")")
        if (lem in _DURATION_UNITS and i > 0 and words[i - 1][0].isdigit()) or lem in ("overnight", "until"):
            r.has_duration = True
        if not r.hits[i]:
            continue
        if r.option is None and (k := r.hits[i].get(OPTION.id, 0)):
            r.option = " ".join(words[i:i + k])
        if r.condition is None and (k := r.hits[i].get(CONDITION.id, 0)) and not (lem == "if" and r.hits[i].get(OPTION.id, 0)):
            r.condition = " ".join(words[i:i + k])
        if r.hits[i].get(RUN.id, 0):
            r.run_verbs.append((lem, i))
        if SPIN.id in r.hits[i] and depth <= 0 and not (i > 0 and words[i - 1] in _NOT_A_VERB_AFTER) and not (
                i + 1 < n and lemmas[i + 1] in lx.KEEP_CONTAINERS):
            r.spin_position = i  # a verb: not "the centrifuge", not "a centrifuge tube"
    first = next((w for w in words if w[0].isalpha()), "")
    if r.condition is None and first in ("should", "were", "had"):
        r.condition = first  # "Should the pellet be loose, ...": an inverted condition
    _liquid_events(r, n)
    _device_events(r, n)
    _phrases(r, n)
    return r


def _things(r: Reading, n: int) -> None:
    lemmas, i = r.lemmas, 0
    while i < n:
        if not r.hits[i]:
            i += 1
            continue
        best = 0
        category = ""
        for cat, index in (("none", NOT_THING), ("sample", SAMPLE), ("waste", WASTE), ("neutral", NEUTRAL)):
            k = r.hits[i].get(index.id, 0)
            if k > best:
                best, category = k, cat
        if category == "none" or (best and category == "sample" and i + best < n
                                  and (lemmas[i + best] in lx.NOT_SAMPLE_AFTER
                                       or lemmas[i + best] in lx.KEEP_CONTAINERS)):
            i += best  # "flow cell", "cell strainer", "sample tube": not a sample
            continue
        if best and category == "sample" and i > 0 and lemmas[i - 1] in lx.WASTE_MODIFIERS:
            category = "waste"  # "the contaminating DNA", "dead cells"
        if best:
            entry = tuple(lemmas[i:i + best])
            key = entry if len(entry) > 1 else entry[0]
            if (category == "sample" and key in lx.SAMPLE_LIQUIDS) or (category in ("waste", "neutral") and _carries_sample(r, i + best, n)):
                category = "sample_liquid"
            previous = r.things[-1] if r.things else None
            if previous is not None and previous.position + len(previous.text.split()) == i:
                # "cell culture medium", "DNA pellet": one noun phrase, named by its last word
                r.things[-1] = Thing(category, previous.text + " " + " ".join(r.words[i:i + best]), previous.position)
            else:
                r.things.append(Thing(category, " ".join(r.words[i:i + best]), i))
            i += best
        else:
            i += 1


def _carries_sample(r: Reading, j: int, n: int) -> bool:
    """'medium containing the cells': a sample named just after a carrying word."""
    lemmas = r.lemmas
    for a in range(j, min(n, j + 2)):
        if lemmas[a] in lx.CARRIES:
            for b in range(a + 1, min(n, a + 4)):
                if lemmas[b] in lx.WASTE_MODIFIERS or (lemmas[a] == "with" and lemmas[b] in ("a", "an")):
                    return False  # "containing unwanted DNA"; "with a tissue" is an instrument
                if r.hits[b].get(SAMPLE.id, 0):
                    return True
                if lemmas[b] in HARD_BREAK:
                    return False
    return False


def coordinated(r: Reading, thing: Thing) -> list[Thing]:
    """`thing` and the things joined to it by "and" / "or" / "," ("the pellet and remaining liquid")."""
    out = [thing]
    k = r.things.index(thing) if thing in r.things else -1
    while 0 <= k < len(r.things) - 1:
        current, following = r.things[k], r.things[k + 1]
        between = r.lemmas[current.position + len(current.text.split()):following.position]
        if not between or between[0] not in ("and", "or", ",") or len(between) > 3 or any(w in HARD_BREAK for w in between):
            break
        if any(ANY_VERB.id in r.hits[p] for p in range(following.position - len(between) + 1, following.position)):
            break  # "keep the pellet and discard the supernatant": a second verb, not a second object
        out.append(following)
        k += 1
    return out


def accompanying(r: Reading, position: int) -> list[Thing]:
    """Things joined to what the verb at `position` acts on by "together with" / "along with"
    ("collect them together with the medium")."""
    out, lemmas = [], r.lemmas
    for a in range(position + 1, min(len(lemmas) - 1, position + 6)):
        if lemmas[a] in HARD_BREAK or lemmas[a] == ",":
            break
        if lemmas[a] in ("together", "along") and lemmas[a + 1] == "with":
            found = _thing_at_or_after(r, a + 2, min(len(lemmas), a + 5))
            if found is not None:
                out.append(found)
            break
    return out


def _thing_at_or_after(r: Reading, start: int, stop: int) -> Thing | None:
    for t in r.things:
        if start <= t.position < stop:
            return t
    return None


def _clause_end(r: Reading, i: int, n: int) -> int:
    for j in range(i, n):
        if r.lemmas[j] in HARD_BREAK:
            return j
    return n


def _object(r: Reading, i: int, k: int, n: int) -> Thing | None:
    """What the verb at i (k words long) acts on."""
    lemmas = r.lemmas
    end = _clause_end(r, i + k, n)
    j = i + k
    if j < n and lemmas[j] in PRONOUNS:
        before = [t for t in r.things if t.position < i]
        return before[-1] if before else None
    # passive ("the supernatant was carefully discarded"): what it acts on comes before the verb
    a = i - 1
    while a >= 0 and a > i - 3 and (r.words[a] in _ADVERBS or r.words[a].endswith("ly")):
        a -= 1  # "was then carefully removed"
    start = max((b for b in range(0, a + 1) if lemmas[b] in HARD_BREAK), default=-1)
    before = [t for t in r.things if start < t.position < i]
    if before and a >= 0 and r.words[a] in BE:
        return before[-1]
    # the first thing after the verb in its clause, before a comma, a preposition, or an "and" that
    # follows other words ("aspirate and discard the medium" reaches the medium; "discard the column
    # and place the tube with the RNA" does not reach the RNA)
    comma = end
    content = False
    for a in range(j, end):
        lem = lemmas[a]
        if lem == "to" and a > j and lemmas[a - 1] == "up" and r.words[a + 1:a + 2] and r.words[a + 1][0].isdigit():
            continue  # "transfer up to 600 µL of supernatant": a quantity, not a destination
        if lem == "," or lem in lx.OBJECT_STOP or ((lem == "and" or lem == "or") and content):
            comma = a
            break
        if r.thing_at.get(a) is not None:
            break
        if lem not in lx.FUNCTION_WORDS and lem not in ("and", "or") and r.words[a][0].isalpha():
            content = True
    found = _thing_at_or_after(r, j, comma)
    if found is not None:
        return found
    # a verb at the end of its clause ("centrifuge the supernatant and discard")
    at_end = j >= end or lemmas[j] in HARD_BREAK or lemmas[j] in (",", "and", "or")
    if before and (at_end or (r.words[i].endswith(("ed", "en")) and comma < end and lemmas[comma] == ",")):
        return before[-1]
    return None


def _liquid_events(r: Reading, n: int) -> None:
    lemmas = r.lemmas
    i = 0
    while i < n:
        if not r.hits[i]:
            i += 1
            continue
        k_d, k_t, k_k = r.hits[i].get(DISCARD.id, 0), r.hits[i].get(TAKE.id, 0), r.hits[i].get(KEEP.id, 0)
        k = max(k_d, k_t, k_k)
        if not k:
            i += 1
            continue
        if r.noun_at(i) and not r.words[i].endswith("ed"):
            i += k  # "after the transfer": a noun
            continue
        if i > 0 and (((r.words[i - 1] in _DETERMINERS or r.words[i - 1] in _STATE) and r.words[i].endswith("ed"))
                      or (r.words[i - 1] == "to" and k_k == k and not k_d and lemmas[i] in _OUTCOMES)):
            # "the collected fraction" (an adjective), "organs already removed" (a state, not a step),
            # "... to collect the cells" (a purpose)
            i += k
            continue
        verb = " ".join(r.words[i:i + k])
        negated = r.negated(i)
        obj = _object(r, i, k, n)
        if k_d == k:
            r.liquid.append(LiquidEvent("discard", verb, i, negated, obj, None if obj else _solid(r, i + k, n)))
        elif k_t == k:
            kind = _take_kind(r, i, k, n, obj)
            if kind:
                r.liquid.append(LiquidEvent(kind, verb, i, negated, obj))
        elif obj is not None:
            r.liquid.append(LiquidEvent("keep", verb, i, negated, obj))
        elif lemmas[i] in lx.PRODUCT_VERBS:  # "elute": the eluate is kept, named or not
            r.liquid.append(LiquidEvent("keep", verb, i, negated, Thing("sample_liquid", lx.PRODUCT_VERBS[lemmas[i]], i)))
        i += k


def _solid(r: Reading, j: int, n: int) -> str | None:
    """The solid a discard verb acts on ("discard the column"), when the next noun is one."""
    for a in range(j, min(n, j + 4)):
        lem = r.lemmas[a]
        if lem in lx.SOLIDS:
            return r.words[a]
        if lem not in lx.FUNCTION_WORDS and lem not in lx.WASTE_MODIFIERS and lem not in ("empty", "dirty", "spin"):
            return None
    return None


def _take_kind(r: Reading, i: int, k: int, n: int, obj: Thing | None) -> str | None:
    """Whether a take verb ("aspirate", "remove") sends its object to waste or keeps it."""
    lemmas = r.lemmas
    end = _clause_end(r, i + k, n)
    for j in range(i + k, end):
        if r.hits[j].get(TO_WASTE.id, 0) or r.hits[j].get(DISCARD.id, 0):
            return "take_discard"
    other_verb = False  # a destination after another verb is that verb's ("... and add PBS into the flask")
    for j in range(i + k, n):
        if lemmas[j] == ";":
            break
        if not other_verb and r.hits[j].get(TARGET.id, 0) and j < end:
            for a in range(j + 1, min(end, j + 6)):
                if lemmas[a] in lx.KEEP_CONTAINERS or lemmas[a] in lx.FRESH:
                    return "take_keep"
        if j in r.thing_at or r.noun_at(j):
            continue  # "the upper layer", "from the plate": a noun, not the verb "layer" or "plate"
        if ANY_VERB.id in r.hits[j]:
            other_verb = True
        if (kk := r.hits[j].get(DELIVER.id, 0)) or (kk := r.hits[j].get(KEEP.id, 0)):
            if j + kk < n and (lemmas[j + kk] in PRONOUNS or r.hits[j + kk].get(TARGET.id, 0)):
                return "take_keep"  # "... and transfer it", "... and move to a new tube"
            at_end = j + kk >= n or lemmas[j + kk] in HARD_BREAK
            if at_end and not any(i + k <= t.position < j and t is not obj for t in r.things):
                return "take_keep"  # "aspirate the cells and transfer." (not "... and the pellet kept.")
            if lemmas[j] in lx.NEW_MATERIAL_VERBS:
                continue  # "remove the medium and add fresh medium": what is added is new
            moved = _thing_at_or_after(r, j + kk, _clause_end(r, j + kk, n))
            if obj is not None and moved is not None and moved.text == obj.text:
                return "take_keep"
    if obj is None:
        # "aspirate" alone empties what it is used on; "remove"/"take" alone names nothing
        phrase = lemmas[i] if k == 1 else tuple(lemmas[i:i + k])
        return "take_discard" if phrase in lx.TAKE_EMPTIES else None
    if obj.category in ("sample", "sample_liquid"):
        return "take_keep"
    return "take_discard" if obj.category == "waste" else None


def _device_events(r: Reading, n: int) -> None:
    ids = [index.id for index in DEVICES.values()]
    if not any(h and any(d in h for d in ids) for h in r.hits):
        return
    def named(a: int) -> str | None:
        name = next((d for d, index in DEVICES.items() if r.hits[a].get(index.id, 0)), None)
        if name is not None and r.lemmas[a + 1:a + 2] and r.lemmas[a + 1] in lx.KEEP_CONTAINERS:
            return None  # "a microcentrifuge tube" is a tube, not the centrifuge
        return name

    r.devices.extend(_after_prepositions(r, named))
    # "take the plate out" (a particle, no "of"): out of the device the sentence names
    mentions = [(a, name) for a in range(n) if (name := named(a)) is not None and not _verb_use(r, a)]
    if not mentions:
        return
    for i in range(n):
        if REMOVE.id not in r.hits[i] or r.noun_at(i):
            continue
        for a in range(i + 1, min(n, i + 6)):
            lem = r.lemmas[a]
            if lem in HARD_BREAK or lem in (",", "and"):
                break
            if lem == "out" and r.lemmas[a + 1:a + 2] != ["of"]:
                name = min(mentions, key=lambda m: abs(m[0] - a))[1]
                r.devices.append(DeviceEvent("from", name, a, r.negated(i)))
                break


def _verb_use(r: Reading, a: int) -> bool:
    """'Centrifuge the tubes': the device word used as a verb (sentence- or clause-initial)."""
    return a == 0 or r.lemmas[a - 1] in HARD_BREAK or r.lemmas[a - 1] in (",", "and", "then")


def _after_prepositions(r: Reading, named) -> list[DeviceEvent]:
    """A device (`named(position)` -> its name) a few words after a source or destination preposition."""
    lemmas, hits, n, out = r.lemmas, r.hits, len(r.lemmas), []
    for i in range(n):
        k_src, k_dst = hits[i].get(SOURCE.id, 0), hits[i].get(DEVICE_PREP.id, 0)
        if not (k_src or k_dst):
            continue
        k = max(k_src, k_dst)
        for a in range(i + k, min(n, i + k + 6)):
            if lemmas[a] in _DEVICE_PHRASE_END or SOURCE.id in hits[a] or DEVICE_PREP.id in hits[a]:
                break
            name = named(a)
            if name is not None:
                if k_src == k or _placed(r, i):
                    out.append(DeviceEvent("from" if k_src == k else "into", name, i, _negated_clause(r, i)))
                break
    return out


def _placed(r: Reading, i: int) -> bool:
    """A destination preposition at i that puts something in: a firm one ("into", "back in"), or a loose
    one ("in") after a placing or running verb of its clause ("place it in", not "after a day in")."""
    if r.lemmas[i] not in _LOOSE_PREPS:
        return True
    for j in range(i - 1, max(-1, i - 9), -1):
        if r.lemmas[j] in HARD_BREAK or r.lemmas[j] == ",":
            return False
        if (PLACE.id in r.hits[j] or RUN.id in r.hits[j] or DELIVER.id in r.hits[j]) and not r.noun_at(j):
            return True
    return False


_LOOSE_PREPS = frozenset({"in", "within", "on"})
_DEVICE_PHRASE_END = HARD_BREAK | lx.KEEP_CONTAINERS | {",", "and", "or", "with", "for", "at"}


def _negated_clause(r: Reading, i: int) -> bool:
    """A negation cue earlier in the clause of position i (a preposition's verb is a few words back)."""
    lemmas = r.lemmas
    for j in range(i - 1, max(-1, i - 9), -1):
        if lemmas[j] in HARD_BREAK or lemmas[j] in ("and", "then", ","):
            return False
        if r.hits[j].get(NEG.id, 0):
            return True
    return False


def device_terms_in(r: Reading, terms: list[str]) -> list[DeviceEvent]:
    """Device events for a device named by the item itself ("water bath"): its last content lemma."""
    if not terms:
        return []
    head = terms[-1]
    return _after_prepositions(r, lambda a: head if r.lemmas[a] == head else None)


def _phrases(r: Reading, n: int) -> None:
    lemmas = r.lemmas
    i = 0
    while i < n:
        if not r.hits[i]:
            i += 1
            continue
        k_src, k_dst = r.hits[i].get(SOURCE.id, 0), r.hits[i].get(TARGET.id, 0)
        k = max(k_src, k_dst)
        if not k:
            i += 1
            continue
        phrase = []
        for a in range(i + k, min(n, i + k + 8)):
            lem = lemmas[a]
            if r.hits[a].get(PHRASE_STOP.id, 0) or lem == "," or r.hits[a].get(SOURCE.id, 0) or r.hits[a].get(TARGET.id, 0):
                break
            if a == i + k and r.hits[a].get(ANY_VERB.id, 0):  # "to remove": an infinitive, not a place
                break
            if lem not in lx.FUNCTION_WORDS and r.words[a][0].isalnum():
                phrase.append(lem)
        if phrase:
            (r.sources if k_src == k else r.targets).append(phrase)
        i += k
