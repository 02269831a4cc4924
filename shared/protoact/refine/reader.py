"""The rules note reader: a reviewer's note -> clauses (see `checks.py`).

It reads notes the way reviewers write them, not one template per note:

- addressing: protocol steps ("In Step (2)", "step b", "steps 3-4"), subtask numbers of the revision
  reviewed ("subtask 12", "subtasks 8–14"), quoted text (“discard the aorta”), operations by name
  with ordinals ("before the first centrifugation", "after each wash"), waits ("after 48 h of
  culture", "on day 3"), "at the end of";
- operations by name and their synonyms, in active, passive and nominal form ("discard the
  supernatant", "the supernatant must be discarded", "removal of the supernatant");
- what is asked: include/insert (a sequence), a procedure made of listed operations, a repeat to a
  total ("three washes", "a total of 3 times", "twice"), removal ("must not be discarded"),
  rewriting or splitting quoted text, a value (also from a ratio: "1 mL per 0.1 g, 3 g of tissue"),
  a move ("should come after"), a condition to wait for ("allowed to stand for 5 min").

Quantities are read through `compose` (the parser's quantity reader). What the reader cannot read
is reported, never guessed: a note whose sentences yield no clause is "not understood", with why.
"""

from __future__ import annotations

import re
import unicodedata
from dataclasses import dataclass, field

from protoact.refine import compose
from protoact.refine.checks import (
    Absent,
    Anchor,
    Clause,
    Drop,
    Monitor,
    Order,
    Procedure,
    RepeatCount,
    Rewrite,
    Scope,
    Sequence,
    Value,
)
from protoact.refine.compose import MICROSCOPE_AREA, WASTE, WORKSPACE
from protoact.refine.wants import Want, same_value, transfer_solid_want


@dataclass
class NotePlan:
    clauses: list[Clause] = field(default_factory=list)
    unread: list[str] = field(default_factory=list)  # sentences (or parts) not understood
    problem: str | None = None  # the whole note cannot be read (empty, another language...)


# ---------------------------------------------------------------------------- text helpers

_ORDINALS = {"first": 1, "1st": 1, "second": 2, "2nd": 2, "third": 3, "3rd": 3, "fourth": 4, "4th": 4, "fifth": 5,
             "last": -1, "final": -1, "each": 0, "every": 0, "both": 0, "all": 0}
_NUMBER_WORDS = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "once": 1, "twice": 2, "thrice": 3}
_MODAL = r"(?:must|should|needs? to|has to|have to|is to|are to|shall|will|ought to|is|are|be|been|was|were)"
_NEG = re.compile(r"\b(?:must|should|need|needs|do|does|is|are|shall|can|will|may)\s+not\b|\bmustn't\b|\bshouldn't\b|"
                  r"\bthere (?:is|are|should be|must be) no\b|\bno (?:separate |additional |extra |further |second )?(?:removal|discard\w*|addition|wash\w*|rins\w*|"
                  r"centrifugation|spin|transfer|step|shak\w*|resuspension)\b|\bsays? nothing about\b|\b(?:does|do)n'?t (?:say|mention)\b|"
                  r"\bnot mentioned\b|\bno mention of\b|\bskip\w*\b|\bleave (?:it |them |this )?out\b|\bomit\w*\b|\bpointless\b|"
                  r"\bunnecessary\b|\bnot (?:needed|necessary|wanted)\b|\bno need\b|\bsuperfluous\b|\bredundant\b|\bdoes nothing\b|"
                  r"\bshould go\b|\bhas to go\b|\bmust go\b|"
                  r"\bdon't\b|\bdoesn't\b|\bnever\b|\bno longer\b|\bisn't\b|\baren't\b|\bnot\s+(?:be|to)\b|\bwithout\s+(?:discard|remov|centrifug|wash|add)\w*",
                  re.I)
_ENGLISH = frozenset(["the", "a", "an", "and", "of", "to", "in", "on", "at", "for", "with", "must", "should", "be", "is", "are", "after", "before", "then", "this", "that", "from", "into", "it", "not", "no", "each", "all", "step", "steps", "subtask", "subtasks", "add", "added", "remove", "removed", "please", "use", "parse", "parsed", "include", "included", "cells", "cell", "medium", "supernatant", "centrifuge", "centrifugation", "wash", "washes", "washing", "also", "here", "there", "need", "needs", "missing", "instead", "only", "one", "two", "three", "times", "once", "twice", "per"])
_FOREIGN = frozenset(["der", "die", "das", "und", "nicht", "mit", "nach", "vor", "im", "ist", "sind", "werden", "muss", "soll", "le", "la", "les", "et", "est", "dans", "avec", "après", "avant", "doit", "être", "el", "los", "las", "y", "en", "con", "después", "antes", "debe", "ser", "il", "lo", "gli", "di", "che", "dopo", "deve", "essere", "een", "het", "en", "niet", "moet", "na", "voor"])


def _normalise(text: str) -> str:
    text = unicodedata.normalize("NFKC", text)
    text = text.replace("“", '"').replace("”", '"').replace("‘", "'").replace("’", "'").replace("´", "'")
    text = re.sub(r"\s+", " ", text).strip()
    return text


def _language_problem(text: str) -> str | None:
    letters = [c for c in text if c.isalpha()]
    if not letters:
        return "the note has no words"
    latin = sum(1 for c in letters if "LATIN" in unicodedata.name(c, ""))
    if latin / len(letters) < 0.6:
        return "the note is not in English (it is written in another script); it was not read"
    words = re.findall(r"[a-zà-ÿ]+", text.lower())
    english = sum(1 for w in words if w in _ENGLISH)
    foreign = sum(1 for w in words if w in _FOREIGN)
    if foreign >= 2 and foreign > english:
        return "the note is not in English; it was not read"
    return None


_ABBREV = re.compile(r"\b(?:e\.g|i\.e|approx|vs|etc|cf|no|fig)\.$", re.I)


def _sentences(text: str) -> list[str]:
    out: list[str] = []
    buf = ""
    for part in re.split(r"(?<=[.!?])\s+", text):
        buf = f"{buf} {part}".strip() if buf else part
        if _ABBREV.search(buf) or (re.search(r"\bStep\s*\(?\w\)?\.$", buf) and len(buf) < 12):
            continue
        out.append(buf)
        buf = ""
    if buf:
        out.append(buf)
    return [s.strip() for s in out if s.strip(" .;")]


# ---------------------------------------------------------------------------- addressing

_LABEL = r"(?:\(\s*(?:\d{1,2}|[a-h])\s*\)|\d{1,2}(?![\d.]*\s*(?:mL|ml|min|h|g|%|°))|[a-h](?![\w'-]))"
_STEP_REF = re.compile(rf"\bsteps?\s*(?P<list>{_LABEL}(?:\s*(?:,|and|&|to|-|–|through)\s*{_LABEL})*)", re.I)
_SUBTASK_REF = re.compile(r"\bsub-?tasks?\s*#?\s*(?P<a>\d+)(?:\s*(?:-|–|—|to|through|and|,)\s*(?P<b>\d+))?", re.I)
_QUOTE = re.compile(r'"([^"]{3,200})"|\'([^\']{3,200})\'')


def _step_labels(group: str) -> list[str]:
    parts = re.findall(r"\d{1,2}|\b[a-h]\b", group, re.I)
    labels = [p.lower() for p in parts]
    if re.search(r"\b(?:to|through)\b|[-–]", group) and len(labels) == 2 and labels[0].isdigit() and labels[1].isdigit():
        a, b = int(labels[0]), int(labels[1])
        if 0 < b - a < 20:
            labels = [str(k) for k in range(a, b + 1)]
    return labels


def read_scope(text: str) -> tuple[Scope, str]:
    """The addressing of a sentence, and the sentence with it taken out."""
    scope = Scope()
    rest = text
    for m in _STEP_REF.finditer(text):
        labels = _step_labels(m.group("list"))
        if labels:
            scope.steps.extend(lb for lb in labels if lb not in scope.steps)
            rest = rest.replace(m.group(0), " ")
    for m in _SUBTASK_REF.finditer(text):
        a = int(m.group("a"))
        b = int(m.group("b")) if m.group("b") else a
        sep = text[m.start("a"): m.start("b")] if m.group("b") else ""
        nums = [a, b] if re.search(r"and|,", sep) else list(range(a, b + 1)) if b >= a else [a]
        scope.subtasks.extend(n for n in nums if n not in scope.subtasks)
        rest = rest.replace(m.group(0), " ")
    q = _QUOTE.search(text)
    if q:
        scope.quote = (q.group(1) or q.group(2)).strip(" .,")
    rest = re.sub(r"^\s*(?:in|for|at|within|during|of)\s*,?\s*", "", rest.strip(), flags=re.I)
    rest = re.sub(r"\s+(?:in|of)\s*([,.]|$)", r"\1", rest)
    return scope, rest.strip(" ,")


# ---------------------------------------------------------------------------- operations

@dataclass
class Mention:
    """An operation named in a note."""

    kind: str
    wants: list[Want]
    start: int
    negated: bool = False
    text: str = ""
    wait: str | None = None  # "cultured for 24 h": the wait that follows


_DEVICE_WORDS = r"(?:incubator|centrifuge(?!\s+tubes?)|shaker|water bath|shaking water bath|thermomixer|rotator|heating block|oven|refrigerator|freezer|mixer|device|equipment|instrument|bath)"

# "culture" and "incubation" as verbs, not as names ("culture flask", "incubation parameters")
_CULTURE_VERB = r"\b(?:incubat(?:e|ed|es|ing)|cultur(?:e|ed|es|ing))\b(?!\s+(?:flasks?|dish|dishes|medium|media|plates?|vessels?|tubes?|bottles?|wells?|parameters?|conditions?|stage|period|time))"
_SOLID = r"\b(?:tissues?|pieces|fragments?|organs?|aorta|particles|explants?|biops(?:y|ies)|arter(?:y|ies)|specimens?|chunks)\b"

# (kind, trigger) in order of precedence within one phrase
_TRIGGERS: list[tuple[str, re.Pattern[str]]] = [(k, re.compile(p, re.I)) for k, p in [
    ("repeat_only", r"^\s*repeat\b(?!.*\b(?:add|wash|rinse)\b)"),
    ("rinse_filter", r"\b(?:rins|wash|flush)\w*\b[^,.;]*\b(?:strainer|screen|mesh|sieve|filter)\b|\b(?:strainer|screen|mesh|sieve|filter)\b[^,.;]*\b(?:rins|flush|wash)\w*"),
    ("filter", r"\b(?:filter(?:ed|ing)?|filtration|strain(?:ed|ing)?)\b(?!\s+tip)"),
    ("replace_medium", r"\b(?:replac\w*|chang\w*|refresh\w*|renew\w*|exchang\w*)\b[^,.;]*\b(?:medium|media)\b|\b(?:medium|media)\b[^,.;]*\b(?:replac\w*|chang\w*|refresh\w*|exchang\w*|renew\w*)|\bre-?feed\w*"),
    ("count", r"\bcount(?:s|ed|ing)?\b|\btrypan\b|\bhemocytometer\b|\bhaemocytometer\b"),
    ("dilute", r"\bdilut\w*"),
    ("seed", r"\bseed(?:s|ed|ing)?\b|\bplat(?:e|ed|ing)\s+(?:out|the cells)\b"),
    ("measure", r"\babsorbance\b|\bplate reader\b|\boptical density\b|\bread\w*\b(?=[^,.;]*\b(?:plate|absorbance|\d{3}\s*nm|OD)\b)|\bA\d{3}\b"),
    ("observe", r"\b(?:observ\w*|examin\w*|inspect\w*|check\w*|look\w* at|microscop\w*)\b"),
    ("start", r"\b(?:start\w*|switch\w* on|turn\w* on|run(?:s|ning)?)\b(?=[^,.;]*(?:" + _DEVICE_WORDS + r"|\bit\b|\bthem\b))|\b" + _DEVICE_WORDS + r"[^,.;]*\b(?:start\w*|switched on|turned on)\b"),
    ("set", r"\b(?:set|setting|program\w*|adjust\w*|configur\w*)\b|\bparameters?\b|\bsettings?\b"),
    ("discard", r"\b(?:discard\w*|remov\w*|aspirat\w*\s+off|aspirat\w*[^,.;]*waste|decant\w*|pour\w* off|dispos\w*|throw\w* away|thrown away|drain\w*|"
                r"(?:come|comes|came|coming|take|taken|takes|taking|took) off)\b|\bwaste\b|"
                r"\b(?:be|is|are|been|being)\s+aspirated\b(?![^,.;]*\b(?:into|dispens\w*|and add\w*))"),
    ("centrifuge", r"\bcentrifug(?:e|ed|ing|ation)\b(?!\s+tubes?)|\bspin(?:s|ning)?\b|\bspun\b|\bpellet(?:ed|ing)?\b(?=\s+the)"),
    ("stand", r"\b(?:stand|sit|rest|settle)\b[^,.;]*\bfor\b|\bleft\b[^,.;]*\bfor\b\s+\d|\bwait\w*\b"),
    ("take_out", r"\b(?:remov\w*|tak\w*|taken|retriev\w*|lift\w*)\b[^,.;]*\b(?:from|out of)\s+(?:the\s+)?" + _DEVICE_WORDS + r"|\btak\w*\s+out\b"),
    ("put_into", r"\b(?:plac\w*|put\w*|insert\w*|load\w*|return\w*|transferr?\w*|mov\w*|put back)\b[^,.;]*\b(?:in|into|inside|to|back in)\s+(?:the\s+|a\s+)?" + _DEVICE_WORDS),
    ("move_to", r"\b(?:mov\w*|plac\w*|transferr?\w*|bring\w*|brought|return\w*|put\w*)\b[^,.;]*\b(?:work ?space|work area|bench|observation area|microscope)\b"),
    ("transfer_object", r"\b(?:transferr?\w*|mov\w*|plac\w*|discard\w*|remov\w*)\s+(?:all\s+)?(?:of\s+)?(?:the\s+)?(?:[\w-]+\s+){0,3}?" + _SOLID + r"|"
                        + _SOLID + r"[^,.;]{0,40}?\b(?:be|is|are|get|gets)\s+(?:\w+\s+)?(?:transferred|moved|placed|discarded)\b"),
    ("transfer_liquid", r"\b(?:transferr?\w*|mov\w*|collect\w*|pour\w*|decant\w*)\b[^,.;]*\b(?:suspension|filtrate|supernatant|digest\w*|liquid|mixture|cells|lysate|solution)\b|"
                        r"\b(?:suspension|filtrate|supernatant|digest\w*|liquid|mixture|cells|lysate)\b[^,.;]*\b(?:transferr?\w*|moved|collected|poured(?!\s+off))\b"),
    ("resuspend", r"\bre-?suspen\w*|\bpipett\w* up and down\b|\btriturat\w*|\bblow\w* and beat\w*"),
    ("shake", r"\b(?:shak(?:e|en|ing)|swirl\w*|agitat\w*|rock\w*|tilt\w*|tap\w*|invert\w*|mix\w* gently|gently mix\w*)\b(?![^,.;]*\b(?:water bath|incubator)\b)"),
    ("wash", r"\b(?:wash\w*|rins\w*)\b(?!\s+(?:solution|medium|media|buffer|liquid|step|procedure|cycles?|operations?))"),
    ("add", r"\badd(?:s|ed|ing|ition)?\b|\bsupplement\w*\b|\bfill\w*\b|\bpipett\w* in\b|\baspirat\w*\b|\bdispens\w*|\bcover\w*\b"),
    ("incubate", _CULTURE_VERB + r"(?=[^,.;]*\bfor\b\s+(?:an?\s+(?:additional|further)\s+)?\d)|" + _CULTURE_VERB + r"[^,.;]*\bincubator\b"),
]]

_DEVICE_NAMES = ("shaking water bath", "water bath", "thermostatic shaker", "orbital shaker", "temperature-controlled shaker",
                 "shaker", "thermomixer", "rotator", "heating block", "oven", "refrigerator", "freezer", "mixer")


def _device_in(text: str) -> str | None:
    low = text.lower()
    if re.search(r"\bincubat(?:or|ion)\b", low):
        return "incubator"
    if re.search(r"\bcentrifug(?:e|ation)\b(?!\s+tubes?)", low):
        return "centrifuge"
    for name in _DEVICE_NAMES:
        if name in low:
            found = compose.devices(text)
            return next((n for _, n in found if n not in ("incubator", "centrifuge")), name)
    return None


_LIQUID_START = re.compile(r"\b(?:add(?:s|ed|ing)?|addition of|supplement(?:ed)? with|fill(?:ed)? with|aspirat\w*|with|of|"
                           r"cover\w*(?: \w+)? with|containing)\s+(?:an?\s+|the\s+|another\s+|fresh\s+|more\s+|additional\s+)*", re.I)
_SUBJECT = re.compile(r"^\s*(?:then,?\s+|also\s+|and\s+|next,?\s+)?(?:an?\s+|the\s+|some\s+|fresh\s+|additional\s+)*"
                      r"(?P<np>[^,;]+?)\s+(?:must|should|needs? to|has to|is|are|shall|will|can)\b", re.I)


def _liquid(seg: str) -> str | None:
    """The liquid a phrase adds, discards or names."""
    vol = re.search(r"(?:\d+(?:\.\d+)?\s*(?:mL|ml|μL|µL|uL|ul|L)|\b[VX]\s*mL)\s+of\s+(?:the\s+|fresh\s+)?", seg)
    if vol:
        name = compose.liquid_after(seg, vol.end())
        if name:
            return _trim_liquid(name)
    m = _SUBJECT.match(seg)
    if m and compose.is_liquid_word(m.group("np")) and not compose.first_container(m.group("np")):
        return _trim_liquid(compose.clean_name(m.group("np")))
    for m in _LIQUID_START.finditer(seg):
        name = compose.liquid_after(seg, m.end())
        if name and compose.is_liquid_word(name) and not compose.first_container(name):
            return _trim_liquid(name)
    for w in ("supernatant", "culture medium", "medium", "PBS", "solution"):
        if re.search(rf"\b{re.escape(w)}\b", seg, re.I):
            return w
    for m in re.finditer(r"[\w%/-]+", seg):
        if compose.is_liquid_word(m.group(0)) and not compose.first_container(seg[m.start():m.end() + 12]):
            return m.group(0)
    return None


def _trim_liquid(name: str) -> str:
    name = re.sub(r"\s+(?:must|should|is|are|be|solution must|has|have|rinses?|wash(?:es)?|in)\b.*$", "", name, flags=re.I)
    name = re.sub(r"^(?:also|then|an?|the)\s+", "", name, flags=re.I)
    return name.strip(" .,")


def _into(seg: str) -> str | None:
    return compose.container_after(seg, ("into", "onto", "to")) or compose.container_after(seg, ("in", "inside"))


def _from(seg: str) -> str | None:
    found = compose.container_after(seg, ("from", "out of"))
    if found is None and compose.container_after(seg, ("into", "onto", "to")):
        found = compose.container_after(seg, ("in",))  # "the solution in the dish must be moved into a tube"
    return found


def _settings(seg: str) -> dict[str, str]:
    out: dict[str, str] = {}
    for key, fn in (("temp", compose.temperature), ("time", compose.duration), ("speed", compose.speed),
                    ("force", compose.force), ("CO2", compose.co2)):
        v = fn(seg)
        if v:
            out[key] = v
    if out.get("force") and re.search(r"\d\s*g\s+of\b", seg):
        del out["force"]  # "3 g of tissue" is a mass
    return out


def mentions(text: str, device_hint: str | None = None) -> list[Mention]:
    """The operations a phrase names, in order."""
    out: list[Mention] = []
    for seg_start, seg in _segments(text):
        triggers = _triggers(seg)
        if not triggers:
            continue
        wants, wait = None, None
        kind, match = triggers[0]
        for hit in triggers:  # the first word that reads as an operation here
            wants, wait = _wants_for(hit[0], seg, device_hint)
            if wants is not None:
                kind, match = hit
                break
        if wants is None:
            if any(k in _MUST_READ for k, _ in triggers):
                out.append(Mention("unread", [], seg_start + match.start(), False, seg.strip()))
            continue
        alt = re.search(r"\s+or\s+", seg)
        if alt and len(wants) == 1:
            other = _first_trigger(seg[alt.end():])
            left = _first_trigger(seg[: alt.start()])
            if other and left:
                w2, _ = _wants_for(other[0], seg[alt.end():], device_hint)
                w1, _ = _wants_for(left[0], seg[: alt.start()], device_hint)
                if w1 and w2 and len(w1) == 1 and len(w2) == 1:
                    w = w1[0]
                    w.alts = tuple(dict.fromkeys((*w.alts, w2[0].action, *w2[0].alts)))
                    w.label = f"{w.describe()} or {w2[0].describe()}"
                    wants = [w]
        if kind in ("start", "set", "put_into", "take_out"):
            device_hint = _device_in(seg) or device_hint
        negated = bool(_NEG.search(seg[: match.end() + 20]))
        previous = out[-1] if out else None
        if kind == "discard" and previous is not None and previous.kind == "add" and re.match(r"\s*(?:then\s+)?dispens", seg, re.I) \
                and re.match(r"\s*(?:then\s+)?aspirat", previous.text, re.I):
            # "aspirate the medium, and dispense it into the waste container": one removal
            liquid = previous.wants[0].slots.get("object")
            for w in wants:
                if liquid and not w.hints.get("liquid"):
                    w.hints["liquid"] = liquid
                w.label = f"remove {_the(liquid)}" if liquid else w.label
            out.pop()
        out.append(Mention(kind, wants, seg_start + match.start(), negated, seg.strip(), wait))
    return out


# Operation words that, when the phrase around them cannot be read as an action, leave part of the
# note not understood (others, such as "set" or "observed" in a condition, may be only words).
_MUST_READ = {"count", "add", "put_into", "transfer_object", "transfer_liquid", "filter", "seed", "dilute", "measure", "centrifuge"}


def _triggers(seg: str) -> list[tuple[str, re.Match[str]]]:
    hits = []
    for kind, rx in _TRIGGERS:
        m = rx.search(seg)
        if m:
            hits.append((kind, m))
    priority = [k for k, _ in _TRIGGERS]
    # the first operation word of a phrase is its verb ("add the washing medium" adds; the washing is
    # a name); the precedence order decides between triggers that start at the same word
    hits.sort(key=lambda h: (_word_start(h[1]), priority.index(h[0])))
    return hits


def _first_trigger(seg: str) -> tuple[str, re.Match[str]] | None:
    hits = _triggers(seg)
    return hits[0] if hits else None


def _word_start(m: re.Match[str]) -> int:
    return m.start()


_SPLIT = re.compile(r"\s*(?:;|,\s*(?:and\s+|then\s+|and then\s+)?|\band then\b|\bthen\b|\bfollowed by\b|\bafter which\b|"
                    r"\bbefore\b(?=\s+\w+ing\b)|:)\s*", re.I)


def _segments(text: str) -> list[tuple[int, str]]:
    """Phrases of a sentence that each name at most one operation."""
    out: list[tuple[int, str]] = []
    pos = 0
    for piece in _SPLIT.split(text):
        if not piece or not piece.strip():
            continue
        start = text.find(piece, pos)
        pos = max(pos, start + len(piece))
        out.extend(_split_and(piece, start))
    return out


def _split_and(piece: str, offset: int) -> list[tuple[int, str]]:
    for m in re.finditer(r"\s+and\s+", piece):
        left, right = piece[: m.start()], piece[m.end():]
        if re.search(r"\bwaste\b", right) and not re.search(r"\bwaste\b", left):
            continue
        if _first_trigger(left) and _first_trigger(right) and (
                re.search(rf"\b{_MODAL}\b", right) or (re.match(r"\s*(?:then\s+)?[a-z]+(?:s|e)?\b", right) and _verb_first(right))):
            return [(offset, left), *_split_and(right, offset + m.end())]
    return [(offset, piece)]


def _verb_first(text: str) -> bool:
    first = re.match(r"\s*(?:then\s+|gently\s+|carefully\s+|immediately\s+)?([a-z-]+)", text, re.I)
    if not first:
        return False
    word = first.group(1).lower()
    return bool(re.match(r"(?:add|discard|remov|resuspend|shak|swirl|centrifug|spin|transfer|mov|plac|put|return|set|start|"
                         r"observ|examin|count|dilut|seed|filter|rins|wash|incubat|cultur|aspirat|dispens|collect|tak|replac|"
                         r"mix|agitat|rock|allow|let|leav|wait|stand|kept|keep)", word))


def _container_phrase(seg: str, *words: str) -> str | None:
    return compose.container_after(seg, words) if words else compose.first_container(seg)


def _wants_for(kind: str, seg: str, device_hint: str | None) -> tuple[list[Want] | None, str | None]:
    vol = compose.volume(seg)
    if kind == "add":
        liquid = _liquid(seg)
        if liquid is None or liquid == "supernatant":
            return None, None
        slots = {"object": liquid}
        if vol:
            slots["amount"] = vol
        into = _into(seg)
        if into:
            slots["place"] = into
        return [Want("aspirate", slots, alts=("add_reagent_to_plate",), label=f"add {_the(liquid)}")], None
    if kind == "discard":
        low = seg.lower()
        if re.search(r"\b(?:from|out of)\s+(?:the\s+)?(?:incubator|centrifuge(?!\s+tube)|shaker|water bath)\b", low):
            return _wants_for("take_out", seg, device_hint)
        if any(re.search(rf"\b{w}\b", low) for w in ("tissue", "pieces", "fragments", "organ", "aorta", "particles")):
            return _wants_for("transfer_object", seg, device_hint)
        direct = re.search(r"\b(?:remov\w*|discard\w*|tak\w*)\s+(?:out\s+)?(?:the\s+|a\s+)?(?P<np>[^,;]+)", seg, re.I)
        if direct and compose.first_container(direct.group("np")) and not compose.is_liquid_word(direct.group("np").split(" from ")[0]) \
                and device_hint and compose.container_after(direct.group(0), ("remove", "removed", "take", "taken")):
            return _wants_for("take_out", seg, device_hint)  # "remove the tube" after a run: out of the device
        source = _from(seg) or _container_phrase(seg)
        if source and "waste" in source.lower():
            source = None
        slots = {"object": source} if source else {}
        if "supernatant" in low:
            return [Want("discard_supernatant", slots, alts=("discard_medium",), label="discard the supernatant")], None
        liquid = _liquid(seg)
        label = f"remove {_the(liquid)}" if liquid else "remove the liquid"
        return [Want("discard_medium", slots, alts=("discard_supernatant",), label=label,
                     hints={"liquid": liquid} if liquid else {})], None
    if kind == "resuspend":
        obj = _into(seg) if re.search(r"\bin\s+(?:the\s+)?\w*\s*tube", seg) else _container_phrase(seg)
        resuspend = Want("resuspension", {"object": obj} if obj else {}, label="resuspend the cells")
        into = re.search(r"\bre-?suspen\w*\b[^,.;]*?\b(?:in|with|using)\s+(?:an?\s+|the\s+)?(?P<rest>[^,.;]+)", seg, re.I)
        if into and (vol or compose.is_liquid_word(into.group("rest"))) and not re.match(r"(?:the\s+)?(?:\w+\s+)?tube\b", into.group("rest")):
            # "resuspend the cells in 2 mL of medium": the medium is added, then the cells resuspended
            liquid = _liquid(into.group("rest")) if vol else _trim_liquid(compose.clean_name(into.group("rest")))
            if liquid:
                slots = {"object": liquid, **({"amount": vol} if vol else {})}
                return [Want("aspirate", slots, alts=("add_reagent_to_plate",), label=f"add {_the(liquid)}"), resuspend], None
        return [resuspend], None
    if kind == "shake":
        obj = _container_phrase(seg)
        return [Want("shake", {"object": obj} if obj else {}, label=f"shake {_the(obj) if obj else 'the vessel'}")], None
    if kind == "centrifuge":
        s = _settings(seg)
        setting = {k: v for k, v in s.items() if k in ("force", "speed", "time")}
        tube = _container_phrase(seg)
        tube_slot = {"object": tube} if tube and "tube" in tube.lower() else {}
        return [Want("put_into_centrifuge", dict(tube_slot), label="put the tube into the centrifuge"),
                Want("set_centrifuge", setting, label="set the centrifuge"),
                Want("start_device", {"device": "centrifuge"}, label="start the centrifuge"),
                Want("take_out_centrifuge", dict(tube_slot), label="take the tube out of the centrifuge")], None
    if kind == "take_out":
        device = _device_in(seg) or device_hint or "incubator"
        obj = _container_phrase(seg)
        slots = {"object": obj} if obj else {}
        if device == "incubator":
            return [Want("take_out_incubator", slots, alts=("transfer",), label="take the vessel out of the incubator")], None
        if device == "centrifuge":
            return [Want("take_out_centrifuge", slots, label="take the tube out of the centrifuge")], None
        return [Want("take_out_device", {**slots, "device": device}, label=f"take it out of the {device}")], None
    if kind == "put_into":
        device = _device_in(seg) or device_hint
        if device is None:
            return None, None
        obj = _container_phrase(seg)
        slots = {"object": obj} if obj else {}
        if device == "incubator":
            return [Want("put_into_incubator", slots, label="place the vessel into the incubator")], None
        if device == "centrifuge":
            return [Want("put_into_centrifuge", slots, label="place the tube into the centrifuge")], None
        return [Want("put_into_device", {**slots, "device": device}, label=f"place it into the {device}")], None
    if kind == "set":
        device = _device_in(seg) or device_hint
        if device is None:
            return None, None
        s = _settings(seg)
        if device == "incubator":
            slots = {k: v for k, v in s.items() if k in ("temp", "CO2")}
            return [Want("set_incubator", slots, label="set the incubator")], None
        if device == "centrifuge":
            return [Want("set_centrifuge", {k: v for k, v in s.items() if k in ("force", "speed", "time")},
                         label="set the centrifuge")], None
        return [Want("set_device", {**s, "device": device}, label=f"set the {device}")], None
    if kind == "start":
        device = _device_in(seg) or device_hint
        if device is None:
            return None, None
        return [Want("start_device", {"device": device}, label=f"start the {device}")], None
    if kind == "incubate":
        t = compose.duration(seg)
        obj = _container_phrase(seg)
        slots = {"object": obj} if obj else {}
        s = _settings(seg)
        return [Want("put_into_incubator", slots, label="place the vessel into the incubator"),
                Want("set_incubator", {k: v for k, v in s.items() if k in ("temp", "CO2")}, label="set the incubator"),
                Want("start_device", {"device": "incubator"}, label="start the incubator", hints={"wait": t} if t else {})], t
    if kind == "observe":
        if not re.search(r"microscop|cell state|morpholog|confluen|cells? (?:under|with)|observ", seg, re.I):
            return None, None
        obj = _container_phrase(seg)
        if obj and re.search(r"hemocytometer|counting", obj, re.I):
            return None, None
        return [Want("microscopic_observe", {"object": obj} if obj else {}, label="observe the cells under a microscope")], None
    if kind == "move_to":
        target, source = _places(seg)
        obj = _container_phrase(seg)
        slots = {"target": target, **({"object": obj} if obj else {}), **({"source": source} if source else {})}
        # taking a vessel out of a device puts it on the bench (or, said so, at the microscope)
        alts = ("take_out_incubator", "take_out_centrifuge", "take_out_device") if target == WORKSPACE else ("take_out_incubator",)
        return [Want("transfer", slots, alts=alts, label=f"move it to the {target}")], None
    if kind == "transfer_object":
        m = re.search(r"\b((?:[A-Za-z-]+\s+){0,2}?)(tissue pieces|tissue fragments|tissue|pieces|fragments|organ|aorta|particles|explants?|biopsy|artery|specimen)\b", seg, re.I)
        lead = [w for w in (m.group(1).split() if m else []) if not re.match(r"(?:the|a|an|all|cleaned|washed|minced|prepared|cut|remaining|\w+ed)$", w, re.I)]
        obj = " ".join([*lead, m.group(2)]) if m else "tissue"
        target = WASTE if re.search(r"\bwaste\b|\bdiscard", seg, re.I) else _into(seg)
        if target is None:
            return None, None
        return [transfer_solid_want(obj, _from(seg), target)], None
    if kind == "transfer_liquid":
        target = _into(seg)
        if target is None or re.search(r"\bwaste\b", seg, re.I):
            return (_wants_for("discard", seg, device_hint) if target is None and re.search(r"\bwaste\b", seg, re.I) else (None, None))
        what = re.search(r"\b(cell suspension|suspension|filtrate|supernatant|digest\w*|mixture|cells|lysate)\b", seg, re.I)
        slots = {"target": target}
        src = _from(seg)
        if src and src != target:
            slots["source"] = src
        return [Want("transfer_liquid", slots, alts=("filter_cell_suspension",), label=f"transfer the liquid into {_the(target)}",
                     hints={"what": what.group(1)} if what else {})], None
    if kind == "filter":
        tool = _named_tool(seg)
        slots = {"filter_tool": tool} if tool else {}
        into = compose.container_after(seg, ("into", "in", "on"))
        if into and (tool is None or into not in tool):
            slots["target"] = into
        return [Want("filter_cell_suspension", slots, label=f"filter through {_the(tool) if tool else 'the strainer'}")], None
    if kind == "rinse_filter":
        # which strainer is told by where the rinse goes (after its filtration), not by its name,
        # which reviewers and parsers word differently ("200-mesh", "nylon screen")
        tool = _named_tool(seg)
        rinse = Want("dispense", {"place": "inner surface", **({"amount": vol} if vol else {})},
                     label=f"rinse {_the(tool) if tool else 'the strainer'}", hints={"tool": tool} if tool else {})
        liquid = _wash_liquid(seg) or (_liquid(seg) if vol else None)
        if liquid and liquid not in ("solution", "supernatant"):
            slots = {"object": liquid, **({"amount": vol} if vol else {})}
            return [Want("aspirate", slots, label=f"take up {_the(liquid)} for the rinse"), rinse], None
        return [rinse], None
    if kind == "count":
        means = (re.search(r"\b(?:with|using|by|on)\s+(?:an?\s+|the\s+)?([\w-]+(?:\s+[\w-]+)?)", seg, re.I)
                 or re.search(r"\buse\s+(?:an?\s+|the\s+)?([\w-]+(?:\s+[\w-]+)?)\s+to\b", seg, re.I))
        if means and not re.search(r"trypan|hemocytometer|haemocytometer|counting chamber|chamber|microscope|stain|blue|dye",
                                   means.group(1), re.I):
            return None, None  # counting by other means (a laser, flow cytometry) is no trypan-blue count
        return [Want("count_cells_trypan_blue", {}, label="count the cells")], None
    if kind == "dilute":
        dens = compose.density(seg)
        return [Want("cell_dilution", {"density": dens} if dens else {}, label="dilute the cell suspension")], None
    if kind == "seed":
        plate = next((n for _, n in compose.containers(seg) if re.search(r"plate|flask|dish|well", n, re.I)), None)
        slots = {}
        if plate:
            slots["plate"] = plate
        if vol:
            slots["volume"] = vol
        return [Want("cell_seed", slots, label="seed the cells")], None
    if kind == "measure":
        wl = compose.wavelength(seg) or (f"{m.group(1)}nm" if (m := re.search(r"\bA(\d{3})\b", seg)) else None)
        return [Want("measure_cell_viability", {"wavelength": wl} if wl else {}, label="measure the absorbance")], None
    if kind == "replace_medium":
        new = re.search(r"\bwith\s+(?:fresh\s+|new\s+)?(.+?)(?:[,.;]|$)", seg, re.I)
        medium = _trim_liquid(new.group(1)) if new and compose.is_liquid_word(new.group(1)) else "culture medium"
        obj = _container_phrase(seg)
        slots = {"object": obj} if obj else {}
        add = {"object": medium, **({"amount": vol} if vol else {})}
        return [Want("discard_medium", slots, label="remove the old medium", hints={"liquid": "culture medium"}),
                Want("aspirate", add, label=f"add {_the(medium)}")], None
    if kind == "wash":
        named = re.search(r"\b((?:[\w%/+-]+\s+){0,2}?[\w%/+-]+)\s+(?:rinses?|wash(?:es)?)\b", seg, re.I)
        liquid = _wash_liquid(seg)
        if liquid is None and named and compose.is_liquid_word(named.group(1)):
            liquid = _trim_liquid(compose.clean_name(named.group(1)))  # "the PBS rinse"
        if liquid is None:
            liquid = _liquid(seg)
        if liquid in ("supernatant", "solution"):
            liquid = None
        if liquid is None:
            return [Want("aspirate", {}, label="add the wash liquid"), Want("shake", {}, label="agitate"),
                    Want("discard_medium", {}, alts=("discard_supernatant",), label="remove the wash liquid")], None
        slots = {"object": liquid, **({"amount": vol} if vol else {})}
        return [Want("aspirate", slots, label=f"add {_the(liquid)}"), Want("shake", {}, label="agitate"),
                Want("discard_medium", {}, alts=("discard_supernatant",), label=f"remove {_the(liquid)}",
                     hints={"liquid": liquid})], None
    if kind == "stand":
        return [], compose.duration(seg)
    return None, None


_PLACE = r"(?P<{}>work ?space|work area|bench|(?:microscopic )?observation area|microscope(?: stage)?)"


def _place_name(word: str) -> str:
    return MICROSCOPE_AREA if re.search(r"observation|microscope", word, re.I) else WORKSPACE


def _places(seg: str) -> tuple[str, str | None]:
    """(where a vessel goes, where it comes from) among the bench and the microscope area."""
    to = re.search(r"\b(?:to|into|onto|on|in|at|back to)\s+(?:the\s+|a\s+)?" + _PLACE.format("p"), seg, re.I)
    src = re.search(r"\bfrom\s+(?:the\s+|a\s+)?" + _PLACE.format("p"), seg, re.I)
    if to is None:
        any_place = re.search(_PLACE.format("p"), seg, re.I)
        target = _place_name(any_place.group("p")) if any_place else WORKSPACE
    else:
        target = _place_name(to.group("p"))
    source = _place_name(src.group("p")) if src else None
    return target, source if source != target else None


def _named_tool(seg: str) -> str | None:
    """The strainer a phrase names, when it says which one (a size, a mesh, a material)."""
    tool = compose.filter_tool(seg)
    if tool is None:
        return None
    tool = re.sub(r"^(?:(?:implicit|additional|extra|separate|same|each|both|two|three|of|the)\s+)+", "", tool, flags=re.I)
    if not re.search(r"\d|nylon|cell|steel|gauze|cotton", tool, re.I):
        return None
    return tool


def _wash_liquid(seg: str) -> str | None:
    m = re.search(r"\b(?:with|in|using)\s+(?:\d+(?:\.\d+)?\s*(?:mL|ml|μL)\s+(?:of\s+)?)?(?:the\s+)?(.+?)(?:\s+(?:by|per|each|for|after|before|until)\b|[,.;]|$)", seg, re.I)
    if m and compose.is_liquid_word(m.group(1)):
        return _trim_liquid(m.group(1))
    return None


def _the(name: str) -> str:
    return name if re.match(r"^(?:the|a|an)\b", name, re.I) else f"the {name}"


# ---------------------------------------------------------------------------- anchors

_ANCHOR = re.compile(r"\b(?P<side>before|after|prior to|following|at the end of|at the beginning of|at the start of|at the close of|"
                     r"once|when|upon|on completion of|on)\s+(?P<what>.+?)(?=\s*,|\s*$|\s+(?:the|a|an|\d+)\s+[\w -]{0,60}?\b(?:must|should|needs?|has|have)\b)",
                     re.I)
_WAIT = re.compile(r"(?:(?P<n>\d+(?:\.\d+)?)\s*(?:-\s*)?(?P<u>h|hours?|hrs?|min(?:utes?)?|days?|d)\b(?:\s+of\s+(?:culture|culturing|incubation|digestion|treatment))?"
                   r"|\bday\s*(?P<day>\d+))", re.I)


def read_anchor(phrase: str, side: str, device_hint: str | None) -> Anchor | None:
    side_word = side.lower()
    norm = {"prior to": "before", "following": "after", "once": "after", "when": "after", "upon": "after",
            "on completion of": "after", "on": "after", "at the end of": "end", "at the beginning of": "start",
            "at the start of": "start", "at the close of": "end"}.get(side_word, side_word)
    low = phrase.lower().strip()
    if norm in ("end", "start") and (_STEP_REF.search(phrase) or re.match(r"^(?:the\s+)?(?:step|procedure|protocol|this step)", low)):
        return Anchor(side=norm, text=f"{side} {phrase}")
    ordinal = 1
    om = re.search(r"\b(first|1st|second|2nd|third|3rd|fourth|4th|fifth|last|final|each|every|both|all)\b", low)
    if om:
        ordinal = _ORDINALS[om.group(1)]
    if side_word == "on" and not re.match(r"^day\s*\d", low):
        return None
    wm = _WAIT.search(phrase)
    if wm and (re.search(r"cultur|incubat|day|digest|treat", low) or re.match(r"^(?:the\s+)?(?:additional\s+|subsequent\s+|further\s+)?\d", low)):
        if wm.group("day"):
            return Anchor(side="after", wait=f"{wm.group('day')}d", ordinal=1, text=f"{side} {phrase}")
        unit = wm.group("u").lower()
        u = "h" if unit.startswith("h") else "min" if unit.startswith("min") else "d"
        n = wm.group("n")
        if not re.search(r"\bcentrifug|\bspin", low):
            return Anchor(side="before" if norm == "before" else "after", wait=f"{n}{u}", ordinal=ordinal if om else 1,
                          text=f"{side} {phrase}")
    found = mentions(phrase, device_hint)
    if not found:
        return None
    mention = found[0]
    run = None
    if mention.kind == "centrifuge":
        run = "centrifuge"
        want = next(w for w in mention.wants if w.action == "start_device")
    elif mention.kind == "incubate":
        run = "incubator"
        want = next(w for w in mention.wants if w.action == "start_device")
    elif mention.kind == "wash":
        # "after washing": after the washing itself (the agitation), where the liquid is still in
        want = Want("shake", {}, alts=("resuspension",), label="the wash") if norm == "after" else mention.wants[0]
        if ordinal == 1 and norm == "after" and not om:
            ordinal = -1
    elif mention.kind == "replace_medium":
        want = mention.wants[0]
        if norm == "after":
            return Anchor(side="after", want=mention.wants[0], then=mention.wants[-1], ordinal=ordinal, text=f"{side} {phrase}")
    else:
        want = mention.wants[0] if mention.wants else None
    if want is None:
        return None
    return Anchor(side=norm if norm in ("before", "after") else "after", want=want, ordinal=ordinal, run=run,
                  text=f"{side} {phrase}")


def _anchors(sentence: str, device_hint: str | None) -> tuple[Anchor | None, str]:
    """The anchor phrase of a sentence, and the sentence without it."""
    for m in _ANCHOR.finditer(sentence):
        what = m.group("what").strip(" ,")
        if re.match(r"^(?:one|each|a|the)\s+complete\s+\w+\s+cycle", what, re.I):
            continue  # "after one complete washing cycle": the repeat's own wording
        anchor = read_anchor(what, m.group("side"), device_hint)
        if anchor is not None:
            rest = (sentence[: m.start()] + " " + sentence[m.end():]).strip(" ,")
            return anchor, rest
    return None, sentence


# ---------------------------------------------------------------------------- values

def inferred_volume(text: str) -> tuple[str, str] | None:
    """(volume, how) from "1 mL per 0.1 g" and "3 g of tissue"; None when there is no ratio."""
    ratio = compose.volume_ratio(text)
    if ratio is None:
        return None
    v, vunit, per, per_unit, span = ratio
    others = [m for m in compose.masses(text) if not (span[0] <= m[2][0] < span[1])]
    amount = next((m for m in others if re.match(r"\s*(?:of\s+)?(?:[\w-]+\s+){0,3}?(?:tissue|sample|material|cells|pellet)", text[m[2][1]:], re.I)),
                  others[0] if others else None)
    if amount is None:
        return None
    grams = {"g": 1.0, "mg": 0.001}
    if per_unit not in grams or amount[1] not in grams or per <= 0:
        return None
    value = v * amount[0] * grams[amount[1]] / (per * grams[per_unit])
    unit = "mL" if vunit.lower() == "ml" else vunit
    return f"{value:g}{unit}", f"{text[span[0]:span[1]]} for {amount[0]:g} {amount[1]}"


def _stated_volume(text: str) -> str | None:
    """A volume stated outright (not the numerator of a ratio)."""
    ratio = compose.volume_ratio(text)
    cleaned = text if ratio is None else text[: ratio[4][0]] + " " + text[ratio[4][1]:]
    cleaned = re.sub(r"\btotal volume\b[^,.;]*", " ", cleaned, flags=re.I)
    return compose.volume(cleaned)


_VALUE_CUE = re.compile(r"\b(?:interpreted as|should be|must be|is|are|set to|changed? to|correct(?:ed)? to|use|using|to be|"
                        r"instead of|rather than|not)\b", re.I)


# ---------------------------------------------------------------------------- the reader

_REPEAT_TOTAL = re.compile(r"\b(?:a\s+)?total\s+of\s+(?P<n>\d+|one|two|three|four|five|six)\b|\b(?P<m>\d+|two|three|four|five|six)\s+(?:[\w-]+\s+)?(?:times|washes|rinses|cycles|rounds|washing cycles)\b|"
                           r"\b(?P<w>once|twice|thrice)\b|\bx\s?(?P<x>[2-6])\b", re.I)
_REWRITE = re.compile(r"\bshould be (?:parsed|read|written|treated|interpreted|represented|split)\s+(?:as|into)\b|\bparsed (?:as|into)\b|"
                      r"\bsplit (?:it\s+)?into\b|\b(?:as|into) (?:two|three|separate) (?:operations|subtasks|steps)\b|\binstead of\b", re.I)


def _total(text: str) -> int | None:
    m = _REPEAT_TOTAL.search(text)
    if not m:
        return None
    raw = (m.group("n") or m.group("m") or m.group("w") or m.group("x") or "").lower()
    return _NUMBER_WORDS.get(raw) or (int(raw) if raw.isdigit() else None)


_POLITE = re.compile(r"^\s*(?:(?:could|would|can|will) you(?: please| kindly)?|please|kindly|i think|i believe|i'd suggest|"
                     r"i would suggest|it would be good to|we need to|you need to)\s+(?:(?:make sure|ensure|check|see)\s+(?:that\s+)?)?", re.I)
# "the rinse (add PBS, swirl, take it off)": a list in brackets defines what it names
_PAREN_LIST = re.compile(r"\s*\(([^()]*,[^()]*)\)")
_RATIONALE = re.compile(r"\s*(?:,\s*)?\b(?:because|since|so that|in order to|as this|as the|given that|which means)\b.*$", re.I)
_CONCESSIVE = re.compile(r"^\s*(?:although|though|even though|while|whereas|even if)\b[^,]*,\s*", re.I)
_PURPOSE = re.compile(r"\bfor\s+(?:the\s+)?(?:(?:first|second|third|next|subsequent|later|final|further)\s+)?"
                      r"(?:centrifugation|counting|digestion|culture|seeding|dilution|filtration|washing|use|analysis)\b", re.I)
_OBLIGATION = re.compile(r"\b(?:must|should|need|needs|needed|has to|have to|is to|are to|shall|required?|requires|include|includes|"
                         r"included|including|add|please|missing|forgot|lacks?|instead|rather|only|never|do not|don't|"
                         r"parse[ds]?|interpreted|treat|use|make sure|ensure|remove|delete|drop|move|repeat\w*|split)\b|^\s*[A-Z][a-z]+\b", re.I)
_CONTINUES = re.compile(r"^\s*(?:it|they|this|these|then|after that|afterwards|next|subsequently|finally|also|the same)\b", re.I)


def _requirement(sentence: str) -> bool:
    """Does the sentence ask for something (not only explain)?"""
    if re.search(r"\bcan be (?:calculated|computed|derived|estimated|worked out|found)\b", sentence, re.I) and not re.search(
            r"\b(?:must|should)\b", sentence, re.I):
        return False
    return bool(_OBLIGATION.search(sentence))


def read_note(text: str, protocol: str = "") -> NotePlan:
    text = _normalise(text or "")
    if not text:
        return NotePlan(problem="the note is empty")
    problem = _language_problem(text)
    if problem:
        return NotePlan(problem=problem)
    plan = NotePlan()
    state = _State()
    for sentence in _sentences(text):
        core = _CONCESSIVE.sub("", _RATIONALE.sub("", _POLITE.sub("", sentence))).strip()
        core = _PAREN_LIST.sub(lambda m: ": " + m.group(1) + ",", core)
        core = _PURPOSE.sub(" ", core).strip()
        if not core:
            continue
        edge = _EDGE.search(core)
        scope, rest = read_scope(core)
        if edge:
            rest = f"at the {edge.group('side')} of this step, " + _EDGE_LEFT.sub("", rest, count=1).lstrip(" ,")
        if scope.empty:
            scope = Scope(steps=list(state.scope.steps), subtasks=list(state.scope.subtasks))
        elif not state.scope.steps and not state.scope.subtasks:
            state.scope = Scope(steps=list(scope.steps), subtasks=list(scope.subtasks))
        state.device = _device_in(rest) or state.device
        made = _read_sentence(rest, sentence, scope, plan, state, protocol)
        if made is None:
            if _requirement(core):
                plan.unread.append(sentence)
            continue
        state.last = made[-1] if made else state.last
    if not plan.clauses and not plan.unread:
        plan.problem = "the note asks for nothing this reader understands"
    return plan


_EDGE = re.compile(r"\bat the (?P<side>end|beginning|start|close) of (?:this |that |the same )?step\b", re.I)
_EDGE_LEFT = re.compile(r"\bat the (?:end|beginning|start|close)(?: of)?(?: this| that| the same)?\b(?: step\b)?", re.I)


@dataclass
class _State:
    """What earlier sentences of the same note set up for the later ones."""

    scope: Scope = field(default_factory=Scope)
    device: str | None = None
    last: Clause | None = None

    @property
    def seq(self) -> Sequence | None:
        return self.last if isinstance(self.last, Sequence) else None

    @property
    def proc(self) -> Procedure | None:
        return self.last if isinstance(self.last, Procedure) else None


_PROCEDURE_HEAD = re.compile(r"\b(?:wash\w*|rins\w*|procedure|cycle|operation of|sequence|centrifugation wash)\b", re.I)
_LIST_CUE = re.compile(r"\b(?:include|includes|including|consist of|consists of|comprise|comprises|be|is|follow(?:s|ing)?|"
                       r"made up of|composed of)\b[^:]*:", re.I)


def _read_sentence(rest: str, sentence: str, scope: Scope, plan: NotePlan, state: _State,
                   protocol: str) -> list[Clause] | None:
    """Clauses from one sentence, added to `plan` (None: the sentence was not understood)."""
    low = rest.lower()
    device = state.device

    # "delete subtask 8", "subtasks 12-13 should be removed"
    if scope.subtasks and re.search(r"\b(?:delet\w*|remov\w*|drop\w*|omit\w*|strik\w*|get rid of|take out|cut)\b|\bnot (?:needed|wanted|necessary)\b|\bredundant\b|\bsuperfluous\b", low) \
            and not re.search(r"\bfrom the (?:incubator|centrifuge|shaker|water bath)\b", low):
        clause = Drop(scope=Scope(subtasks=list(scope.subtasks)), text=sentence)
        plan.clauses.append(clause)
        return [clause]

    # rewriting quoted text: "discard the aorta" should be parsed as a transfer ...
    rw = _REWRITE.search(rest)
    if scope.quote and rw:
        wants = _wants_of(rest[rw.end():], device)
        if wants:
            split = bool(re.search(r"\binto (?:two|three|separate)\b|\bsplit\b|\bseparate\b", rest, re.I))
            clause = Rewrite(scope=Scope(quote=scope.quote, steps=scope.steps), text=sentence, wants=wants, split=split)
            plan.clauses.append(clause)
            return [clause]

    # a procedure defined by a list: "the wash should include the following operations: a, b, c"
    if ":" in rest and _LIST_CUE.search(rest):
        head, listed = rest[: rest.index(":")], rest[rest.index(":") + 1:]
        wants = [w for m in mentions(listed, device) if not m.negated and not (m.kind == "wash" and _total(m.text))
                 for w in m.wants]
        if wants:
            anchor, head_body = _anchors(head, device)
            head_mentions = [m for m in mentions(head_body, device) if m.kind not in ("wash",)]
            if not _PROCEDURE_HEAD.search(head) or re.search(r"complete sequence|sequence for|operation of|as with other", head, re.I):
                seq = Sequence(scope=scope, anchor=anchor, text=sentence, wants=_dedupe(head_mentions, wants))
                plan.clauses.append(seq)
                return [seq]
            members = list(wants)
            liquid = _wash_liquid(head) or _liquid(head)
            if liquid and liquid not in ("supernatant", "solution"):
                members.append(Want("aspirate", {"object": liquid}))
                members.append(Want("discard_medium", {}, alts=("discard_supernatant",)))
            members += [w for m in head_mentions for w in m.wants]
            total = None if re.search(r"\bby default\b[^.]*\bonce\b|\bperformed once\b", sentence, re.I) else _total(sentence)
            previous = state.proc
            if previous is not None and (re.search(r"\beach\b|\bevery\b|\bthe (?:wash|rins)", head, re.I) or previous.scope == scope):
                previous.wants, previous.members = wants, previous.members + members
                previous.total = total or previous.total
                previous.text += " " + sentence
                return [previous]
            clause = Procedure(scope=scope, anchor=anchor, text=sentence, wants=wants, members=members, total=total)
            plan.clauses.append(clause)
            return [clause]

    # a repeat to a total: "... repeated until a total of two washes has been completed", "two washes in total"
    count_only = not re.sub(r"\b(?:a\s+)?total\s+of\b|\bin (?:total|all)\b|\b(?:\d+|one|two|three|four|five|six|once|twice|thrice)\b|"
                            r"\b(?:times?|washes|rinses|wash(?:ing)?|rins(?:e|ing)|cycles?|rounds?|repeat\w*|each|are|is|done|performed|needed|required|"
                            r"by default|this|that|the|procedure|step|should be|must be|only|just|[.,;:])\b|[.,;:]",
                            "", low).strip()
    if (re.search(r"\brepeat\w*\b", low) or count_only) and _total(rest) and state.last is not None:
        total = _total(rest) or 2
        if state.proc is not None:
            state.proc.total = total if total > 1 else None  # "performed once": no repeat
            state.proc.text += " " + sentence
            return [state.proc]
        if state.seq is not None:
            clause = RepeatCount(scope=state.seq.scope, anchor=state.seq.anchor, text=sentence, wants=list(state.seq.wants), total=total)
            plan.clauses.append(clause)
            return [clause]

    # "Centrifugation is not included in the washing procedure"
    if state.proc is not None and re.search(r"\bnot\b[^.]*\b(?:include|part of|belong)", low):
        excluded = [w for m in mentions(re.sub(r"\bnot\b", "", rest), device) for w in m.wants]
        if excluded:
            state.proc.excluded += excluded
            state.proc.text += " " + sentence
            return [state.proc]

    anchor, body = _anchors(rest, device)
    if anchor is None and _CONTINUES.match(rest) and state.last is not None:
        anchor = state.last.anchor
    body, lead, trail, wait_anchor = _relations(body, device)
    if anchor is None and wait_anchor is not None:
        anchor = wait_anchor
    found = mentions(body, device)

    values = _value_clauses(body, sentence, scope, anchor, found, protocol)
    if values is not None:
        plan.clauses.extend(values)
        return values

    if not found:
        return None
    total = _total(body) if re.search(r"\b(?:wash|rins)\w*", body, re.I) else None
    made: list[Clause] = []
    pending: list[Want] = []
    unread = [f"{m.text} (not an operation the robot has)" for m in found if m.kind == "unread"]
    found = [m for m in found if m.kind != "unread"]
    if not found:
        return None
    for m in found:
        if m.kind == "stand":
            if m.wait:
                if pending:
                    made.append(_sequence(scope, anchor, sentence, _collapse(pending), state, plan))
                    anchor = Anchor(side="after", want=pending[-1], ordinal=1, text="after that")
                    pending = []
                made.append(Monitor(scope=scope, anchor=anchor, text=sentence,
                                    sentence=f"The sample has been allowed to stand for {compose.human_value('time', m.wait)}",
                                    monitor={"type": "wait_time", "time": m.wait}))
            continue
        if m.negated:
            for w in (m.wants[:1] if m.kind != "centrifuge" else [m.wants[2]]):
                made.append(Absent(scope=scope, anchor=anchor, text=sentence, want=w))
            continue
        if m.kind == "wash" and total and total > 1:
            made.append(Procedure(scope=scope, anchor=anchor, text=sentence, wants=m.wants, members=list(m.wants), total=total))
            continue
        pending += m.wants
    if pending and (lead or trail):
        pending = [*lead, *pending, *trail]
    merged = None
    if pending:
        seq = _sequence(scope, anchor, sentence, _collapse(pending), state, plan)
        if seq is state.seq:
            merged = seq
        else:
            made.append(seq)
    plan.clauses.extend(made)
    result = [*made, merged] if merged is not None else made
    if result:
        plan.unread.extend(unread)
        plan.unread.extend(_unplaced(body, result))
    return result or None


def _unplaced(body: str, clauses: list[Clause]) -> list[str]:
    """Quantities the note states that no clause uses: a note whose numbers are dropped is not
    done, whatever else of it is (the part is reported as not understood)."""
    text = re.sub(r"\bto (?:bring|make|give) (?:the )?(?:total|final)[^,.;]*", " ", body, flags=re.I)
    used: list[tuple[str, str]] = []
    for c in clauses:
        for w in [*getattr(c, "wants", []), getattr(c, "want", None), *getattr(c, "members", [])]:
            if w is not None:
                used += list(w.slots.items()) + [("time", v) for k, v in w.hints.items() if k == "wait"]
        if isinstance(c, Value):
            used.append((c.key, c.value))
        if isinstance(c, Monitor):
            used += [(k, str(v)) for k, v in c.monitor.items()]
    out = []
    for key, value, written in compose.stated(text):
        if not any(same_value(key, value, v) for k, v in used if k == key or (key == "amount" and k in ("amount", "volume"))):
            out.append(f"“{written}” in “{body.strip()[:80]}” (no operation of the note takes this value)")
    return out


_RELATION = re.compile(r"\s+\b(?P<side>before|after|prior to|following|until)\s+(?P<what>(?:the\s+|a\s+|an\s+|\d|cell|each|every)[^,;]*|\w+ing\b[^,;]*)$", re.I)


def _relations(body: str, device: str | None) -> tuple[str, list[Want], list[Want], Anchor | None]:
    """ "Y must be included before Z" / "... after Z": Z is an operation Y is placed against. It becomes
    part of the sequence, so that Y goes where the note says among what the parse has. Returns
    (the phrase without the relation, what comes before Y, what comes after Y, a wait anchor)."""
    m = _RELATION.search(body)
    if not m:
        return body, [], [], None
    side = m.group("side").lower()
    anchor = read_anchor(m.group("what"), side, device)
    if anchor is None:
        return body, [], [], None
    head = body[: m.start()]
    if anchor.wait:
        return head, [], [], anchor
    found = mentions(m.group("what"), device)
    if not found or not found[0].wants:
        return body, [], [], None
    wants = found[0].wants
    if side in ("before", "prior to", "until"):
        return head, [], [wants[0]], None
    return head, [wants[-1]], [], None


def stated_operations(text: str) -> list[Want]:
    """Every operation a piece of protocol text may ask for (each operation word read on its own:
    "in each wash the cells are resuspended" states the resuspension as well as the wash)."""
    out: list[Want] = []
    for _, seg in _segments(text):
        if _NEG.search(seg):
            continue
        for kind, _ in _triggers(seg):
            wants, _ = _wants_for(kind, seg, None)
            out += wants or []
    return out


def _wants_of(text: str, device: str | None) -> list[Want]:
    return [w for m in mentions(text, device) if not m.negated for w in m.wants]


def _sequence(scope: Scope, anchor: Anchor | None, sentence: str, wants: list[Want], state: _State, plan: NotePlan) -> Sequence:
    """A sequence clause; a sentence that only goes on with what the previous one asked (no place
    of its own, the same scope) extends that sequence instead."""
    prev = state.seq
    if prev is not None and any(c is prev for c in plan.clauses) and (anchor is None or anchor is prev.anchor) and prev.scope == scope:
        prev.wants = _collapse(prev.wants + wants)
        prev.text += " " + sentence
        return prev
    return Sequence(scope=scope, anchor=anchor, text=sentence, wants=wants)


def _collapse(wants: list[Want]) -> list[Want]:
    """Drop a want that repeats the one before it ("placing the dish in the incubator, including placing it ...")."""
    out: list[Want] = []
    for w in wants:
        prev = out[-1] if out else None
        if prev is not None and prev.action == w.action and all(
                same_value(k, prev.slots[k], v) or same_value(k, v, prev.slots[k]) for k, v in w.slots.items() if k in prev.slots):
            if len(w.slots) > len(prev.slots):
                out[-1] = w
            continue
        out.append(w)
    return out


def _dedupe(head: list[Mention], listed: list[Want]) -> list[Want]:
    return _collapse([w for m in head for w in m.wants] + listed)


def _value_clauses(body: str, sentence: str, scope: Scope, anchor: Anchor | None, found: list[Mention],
                   protocol: str) -> list[Clause] | None:
    """A value the note sets: an amount (stated or from a ratio), a centrifuge or device setting, a
    name ("the medium added must be X")."""
    inferred = inferred_volume(sentence)
    stated = _stated_volume(body)
    volume = stated or (inferred[0] if inferred else None)
    low = body.lower()
    cue = _VALUE_CUE.search(body)
    add = next((m for m in found if m.kind in ("add",) and not m.negated), None)
    if add is not None and volume and (inferred or re.search(r"interpreted as|should be|must be|not\b|instead|rather|correct|change|use\b", low)):
        w = add.wants[0]
        liquid = w.slots.get("object")
        if liquid:
            target = Want(w.action, {"object": liquid}, w.alts, w.label)
            return [Value(scope=scope, anchor=anchor, text=sentence, want=target, key="amount", value=volume, every=False)]
    of = re.search(r"\b(?:volume|amount) of (?:the\s+)?(?P<liq>.+?)\s+(?:specified|given|stated|written|described|added|used|should|must|is|to)\b", body, re.I)
    if add is None and volume and of and compose.is_liquid_word(of.group("liq")):
        return [Value(scope=scope, anchor=anchor, text=sentence,
                      want=Want("aspirate", {"object": _trim_liquid(of.group("liq"))}, ("add_reagent_to_plate",)), key="amount", value=volume)]
    if add is None and volume and inferred:
        liquid = _liquid(body)
        if liquid and liquid not in ("supernatant", "solution"):
            return [Value(scope=scope, anchor=anchor, text=sentence, want=Want("aspirate", {"object": liquid}, ("add_reagent_to_plate",)),
                          key="amount", value=volume)]
    # "the culture medium added in Step b must be the DMEM supplemented with 10% FBS"
    name = re.match(r"^\s*(?:the\s+)?(?P<what>[\w\s/%.-]*?(?:medium|solution|buffer|reagent|liquid))\s+(?:added|used)\b[^,]*?\s+"
                    r"(?:must|should)\s+be\s+(?:the\s+)?(?P<name>.+?)(?:\s+(?:specified|named|described|given|mentioned|listed)\b.*)?$", body.strip(" ."), re.I)
    if name:
        what, new = compose.clean_name(name.group("what")), name.group("name").strip(" .")
        return [Value(scope=scope, anchor=anchor, text=sentence, want=Want("aspirate", {"object": what}, ("add_reagent_to_plate",)),
                      key="object", value=new, every=True)]
    rename = re.search(r'"(?P<old>[^"]+)"[^"]*?\b(?:is|means|refers to|stands for)\s+(?:the\s+)?(?P<new>[^;,]+?)(?:\s+(?:named|specified|given)\b.*)?(?:[;,.]|$)', sentence)
    if rename and compose.is_liquid_word(rename.group("new")):
        return [Value(scope=scope, anchor=anchor, text=sentence, want=Want("aspirate", {"object": rename.group("old")}, ("add_reagent_to_plate",)),
                      key="object", value=rename.group("new").strip(), every=True)]
    spin = next((m for m in found if m.kind == "centrifuge"), None)
    if spin is not None and cue and re.search(r"instead|rather|should be|must be|not\b|change|correct|set", low):
        s = _settings(body)
        clauses: list[Clause] = []
        for key in ("force", "speed", "time"):
            if s.get(key):
                clauses.append(Value(scope=scope, anchor=anchor, text=sentence, want=Want("set_centrifuge", {}), key=key, value=s[key]))
        if clauses:
            return clauses
    dev = next((m for m in found if m.kind in ("set",) and m.wants and m.wants[0].action == "set_device"), None)
    if dev is not None:
        settings = {k: v for k, v in dev.wants[0].slots.items() if k != "device"}
        wanted_keys = _setting_keys(body)
        if settings or wanted_keys:
            device = dev.wants[0].slots.get("device", "")
            clauses = [Value(scope=scope, anchor=anchor, text=sentence, want=Want("set_device", {"device": device}), key=k, value=v)
                       for k, v in settings.items()]
            for k in wanted_keys:
                if k not in settings:
                    clauses.append(Value(scope=scope, anchor=anchor, text=sentence, want=Want("set_device", {"device": device}),
                                         key=k, value=_protocol_setting(protocol, device, k) or ""))
            return clauses or None
    return None


def _setting_keys(text: str) -> list[str]:
    keys = []
    for key, rx in (("temp", r"\btemperature\b"), ("speed", r"\b(?:rotational |rotation )?speed\b|\brpm\b"),
                    ("time", r"\b(?:operating |running |incubation )?(?:time|duration)\b")):
        if re.search(rx, text, re.I):
            keys.append(key)
    return keys


def _protocol_setting(protocol: str, device: str, key: str) -> str | None:
    """The value the protocol states for one setting of a device (in the sentence naming it)."""
    head = device.split()[-1] if device else ""
    for sentence in re.split(r"(?<=[.;])\s+", protocol):
        if head and head.lower() in sentence.lower():
            value = {"temp": compose.temperature, "time": compose.duration, "speed": compose.speed}[key](sentence)
            if value:
                return value
    return None


_unused = (Order,)
