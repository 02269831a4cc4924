"""Faithful parse records for the rules backend: items with provenance, value origins, sentence
records, the final audit and the safety hook.

- `itemise(y0, block_sources, text, conventions)` maps Y0 once (mapper.py) and gives every subtask and
  monitor line its items: the program entries it stands for, the spans of the protocol sentences it
  was planned from, and one origin per parameter value (`origin_of`). ActSchema then assembles the
  program from the items of Y1 (`assemble`) and never re-reads the planner's English.
- A value's origin is, in this order: a quantity in the item's own source sentence that is the same
  quantity (`protoact.quantities`, compared after normalisation and unit conversion); the same
  quantity stated earlier in the text (a carried setting: "centrifuge again"); a named convention of
  the chosen set (`protoact.conventions`). With `--conventions none` a value with none of these is
  written symbolically where the action space admits it ("appropriate volume"; its origin is the
  sentence that asks for the unstated amount), left out when optional, and otherwise the item is not
  emitted: the sentence record says why and a warning is given. Nothing is dropped silently.
- `attach_stated_values`: a volume, duration, temperature, force or speed (ranges and the symbols
  "room temperature", "on ice", "maximum speed" included) that an item's own sentence states and no
  value carries fills a free field of its kind on an item of that sentence (a wait's temperature, a
  centrifuge run's temperature, a transfer's volume, a shake's time), with the quantity's span as its
  origin; skipped under the `paper_parameters_only` convention (BioP2E gold writes no such fields).
- `sentence_records(text, ...)` accounts for every sentence of every non-blank line: mapped (with the
  program pointers, filled in at ActSchema by `link_sentences`), not_procedural, unsupported or
  not_understood, each with a reason.
- `ITEM_CHECKS`: checks called with each item's body and its source sentence text (`check_item`);
  a check returns None (fine) or a reason, and then the item is not emitted and the sentence is
  not_understood with that reason. The safety review (`protoact.safety.review`) plugs in here.
"""

from __future__ import annotations

from bisect import bisect_left
from collections.abc import Callable, Iterable, Mapping
from dataclasses import replace
from functools import lru_cache, wraps
from typing import Any

from protoact import conventions as conv
from protoact.action_space import validate_program
from protoact.action_space.spec import load_action_space
from protoact.ir import IntermediateParse, IRBlock
from protoact.nlp import fastre as re  # re, with its module-level calls cached and guarded (same answers)
from protoact.nlp.verbs import alternation, coordinated_verbs, run_on_verbs
from protoact.nlp.wordfind import find_name, find_word, iter_words
from protoact.pipeline.rules import lexicon as lx
from protoact.pipeline.rules.clauses import REMOVE_AND_DISCARD, expand_shorthand, is_known_verb, strip_numbered_label
from protoact.pipeline.rules.quantities import EXAMPLE_BRACKET, TOTAL_OF, alternative_start, states_itself
from protoact.provenance import Item, Origin, SentenceRecord, SentenceStatus, Span, ValueOrigin, trace_entry
from protoact.quantities import Kind, Quantity, find_quantities
from protoact.quantities.convert import convert

ItemCheck = Callable[[dict[str, Any], str], "str | None"]

# Checks over (item body, source sentence text) -> None or the reason not to emit the item.
ITEM_CHECKS: list[ItemCheck] = []


@lru_cache(maxsize=1)
def _safety_review() -> ItemCheck | None:
    try:
        from protoact.safety import review  # type: ignore[import-not-found]
    except ImportError:
        return None
    return review  # type: ignore[no-any-return]


def item_checks() -> list[ItemCheck]:
    """ITEM_CHECKS plus the safety review when that module is installed (one place, guarded)."""
    checks = list(ITEM_CHECKS)
    review = _safety_review()
    if review is not None and review not in checks:
        checks.append(review)
    return checks


MEASURED = frozenset({"volume", "force", "speed", "duration", "temperature", "percentage", "density", "wavelength", "size"})
_SYMBOLIC = {"volume": "appropriate volume", "duration": "appropriate time", "density": "appropriate density",
             "size": "appropriate size"}
_CHECKPOINT = re.compile(r"^\W*(?:the\s+)?previous subtasks (?:have been |are )?completed\W*$", re.I)
_STOP = frozenset(["the", "a", "an", "of", "in", "into", "to", "from", "with", "and", "or", "for", "on", "at", "by", "each", "all", "new", "fresh", "same", "its", "it", "this", "that", "previous", "container"])


# ------------------------------------------------------------------------------- value origins
def _kind_of(body: Mapping[str, Any], key: str) -> tuple[str, bool]:
    """(value kind, required) of a parameter of an action or monitor body."""
    item_kind = "monitor" if "type" in body and "action" not in body else "action"
    return _kind_of_label(item_kind, str(body.get("type" if item_kind == "monitor" else "action")), key)


@lru_cache(maxsize=4096)
def _kind_of_label(item_kind: str, label: str, key: str) -> tuple[str, bool]:
    space = load_action_space()
    spec = space.primitive(item_kind, label)  # type: ignore[arg-type]
    if spec is None:
        return "text", False
    vk = space.kind_of(spec, key)
    p = spec.parameters.get(key)
    return (vk.name if vk else "text"), bool(p and p.required)


def _primitive(body: Mapping[str, Any]) -> str:
    return str(body.get("action") or body.get("type") or "")


@lru_cache(maxsize=4096)
def _one(value: str) -> Quantity | None:
    found = find_quantities(value)
    return found[0] if found else None


@lru_cache(maxsize=8192)
def _read(text: str, start: int, end: int) -> tuple[Quantity, ...]:
    return tuple(find_quantities(text[start:end]))


# Kinds by dimension: two kinds of different families never state the same value, whatever their units
# (mass and force share the unit g, so they are one family).
_FAMILY = {Kind.VOLUME: "volume", Kind.SIZE: "volume", Kind.MASS: "g", Kind.FORCE: "g", Kind.DURATION: "time",
           Kind.TEMPERATURE: "temperature", Kind.PERCENT: "percent", Kind.SPEED: "speed", Kind.WAVELENGTH: "length",
           Kind.DENSITY: "density"}


# kinds whose ranges the action space spells ("1-2mL", "55-60℃", "300-400g", "5-10min")
_RANGED = frozenset({Kind.VOLUME, Kind.TEMPERATURE, Kind.FORCE, Kind.SPEED, Kind.DURATION})


@lru_cache(maxsize=32768)  # pure; asked for every quantity of a sentence against every value of its items
def same_quantity(q: Quantity, written: str) -> bool:
    """Does quantity `q` (read off the text) state the value `written` (a program value)?"""
    w = _one(written)
    if w is None:
        return False
    if q.value is None or w.value is None:
        return bool(q.symbolic and w.symbolic and q.symbolic == w.symbolic)
    spelled = q.canonical()
    if spelled is not None and spelled == w.canonical():
        return True
    if _FAMILY.get(q.kind, q.kind) != _FAMILY.get(w.kind, w.kind) and q.kind in _FAMILY and w.kind in _FAMILY:
        return False  # a volume never states a duration: no unit conversion (pint) to find that out
    if (q.high is None) != (w.high is None) and q.kind in _RANGED:
        return False  # the action space spells this range: one end of it is not what the text states
    for v in (q.value, q.high):
        if v is None:
            continue
        try:
            if q.unit == w.unit:
                same = abs(v - w.value) < 1e-9
            else:
                same = abs(convert(v, q.unit, w.unit) - w.value) <= 1e-6 * max(1.0, abs(w.value))  # = replace(q, value=v).to(...)
        except Exception:  # units of different dimensions (pint) or unknown to pint
            same = q.unit == w.unit and abs(v - w.value) < 1e-9
        if same:
            return True
    return False


def same_value(kind: str, a: str, b: str) -> bool:
    if a.replace(" ", "") == b.replace(" ", ""):
        return True
    qa = _one(a)
    return qa is not None and same_quantity(qa, b)


def _memo_by_spans(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Memoise a pure function of (value, text, spans, ...): one parse asks the same question of the
    same sentences many times (every item of a subtask, the earlier text for every carried value)."""
    @lru_cache(maxsize=16384)
    def cached(written: str, text: str, spans: tuple[Span, ...], kw: tuple[tuple[str, Any], ...]) -> Any:
        return fn(written, text, spans, **dict(kw))

    @wraps(fn)
    def wrapper(written: str, text: str, spans: Iterable[Span], **kw: Any) -> Any:
        return cached(written, text, tuple((a, b) for a, b in spans), tuple(sorted(kw.items())))

    return wrapper


def _quantities(text: str, span: Span) -> list[tuple[Quantity, Span]]:
    if span[0] == 0 and span[1] < len(text):  # "earlier in the text": the whole text read once
        return [(q, q.span) for q in _read(text, 0, len(text)) if q.span[1] <= span[1]]
    return [(q, (span[0] + q.span[0], span[0] + q.span[1])) for q in _read(text, span[0], span[1])]


@_memo_by_spans
def _find_quantity(written: str, text: str, spans: Iterable[Span], count: bool = False, near: int | None = None,
                   avoid: tuple[Span, ...] = ()) -> Span | None:
    """The span of the first quantity of `spans` that states `written`; with `near`, of the one closest to
    that offset ("add 10 µL of A and 10 µL of B": B's amount is the second "10 µL"); one of `avoid` (the
    spans earlier items of the sentence took) only where the sentence writes the value nowhere else."""
    spans = tuple(spans)
    first = _first_quantity(written, text, spans, count)
    if first is None or (near is None and first not in avoid):
        return first
    # the other places that write the same quantity the same way (no unit conversion: the reading
    # compared is the first one's)
    q0 = next((q for span in spans for q, w in _quantities(text, span) if w[0] == first[0]), None)
    if q0 is None:
        return first
    same = [found for span in spans for q, w in _quantities(text, span)
            if (q.kind, q.value, q.unit, q.high) == (q0.kind, q0.value, q0.unit, q0.high) and w[0] != first[0]
            and (found := _first_quantity(written, text, ((w[0], span[1]),), count)) is not None and found[0] == w[0]]
    candidates = [w for w in [first, *same] if w not in avoid] or [first, *same]
    return candidates[0] if near is None else min(candidates, key=lambda w: abs(w[0] - near))


def _first_quantity(written: str, text: str, spans: Iterable[Span], count: bool = False) -> Span | None:
    for span in spans:
        found = _quantities(text, span)
        for k, (q, where) in enumerate(found):
            if count:
                if q.kind is Kind.COUNT and q.value is not None and w_count(written) in (q.value, q.value - 1):
                    return where
            elif q.kind is not Kind.COUNT and not q.attributive and not q.alternative and same_quantity(q, written):
                # (a vessel's size, "the 2 mL tube", and one of two alternatives, "20 or 40 µL", state no amount)
                # a number that shares the unit of a later one ("2 or 3 mL"): the span runs to that unit,
                # so that the span read on its own states the value
                for end in [where[1], *(w[1] for _q, w in found[k + 1:k + 4])]:
                    if any(same_quantity(x, written) for x in _read(text, where[0], end)):
                        return (where[0], end)
                # a reading that needs its context ("spin 5'": a prime is minutes after a verb of timing,
                # not in "the 5' end"): the span runs from the sentence's start, which states it
                if any(same_quantity(x, written) for x in _read(text, span[0], where[1])):
                    return (span[0], where[1])
    return None


@_memo_by_spans
def _states_other(written: str, text: str, spans: Iterable[Span]) -> bool:
    """Does a sentence of `spans` state a quantity of the written value's kind (so not this value)?"""
    w = _one(written)
    if w is None or w.kind not in _FAMILY:
        return False
    family = _FAMILY[w.kind]
    return any(_FAMILY.get(q.kind) == family for span in spans for q, _where in _quantities(text, span))


def w_count(written: str) -> float:
    try:
        return float(written)
    except ValueError:
        return -1.0


_WORD = re.compile(r"[A-Za-z][A-Za-z0-9-]{2,}")
_REPEAT_WORD = re.compile(r"\b(?:repeat\w*|again|times|twice|thrice|washes|rinses)\b", re.I)


_CODE_NAME = re.compile(r"[A-Za-z][A-Za-z0-9]{0,2}")  # a kit buffer's code ("PE", "P1"), never a quantity


@_memo_by_spans
def _find_words(written: str, text: str, spans: Iterable[Span]) -> Span | None:
    words = [w for w in _WORD.findall(written) if w.lower() not in _STOP]
    if not words and _CODE_NAME.fullmatch(written.strip()):  # a short code name ("PE", "EB") is found as written
        pattern = lx.compiled(rf"(?<![\w-]){re.escape(written.strip())}(?![\w-])")
        return next(((m.start(), m.end()) for a, b in spans if (m := pattern.search(text, a, b))), None)
    raw = written.split()
    if len(raw) > 1 and words:
        # the head where the whole name is written ("enzyme mix", not the verb "Mix" opening the sentence;
        # "buffer B", not the "buffer" of "buffer A" before it)
        for a, b in spans:
            found = find_name(text, raw, a, b)
            if found:
                head = find_word(text, words[-1], found[0], found[1], ends=False)
                return head or found
    for word in reversed(words):  # the head noun is usually last
        stem = word[:-1] if word.lower().endswith("s") and len(word) > 4 else word
        for a, b in spans:
            found = find_word(text, stem, a, b, plural=True)
            if found:
                return found
    return None



# a repetition asked for with no count and no condition: once more ("repeat if necessary" is a branch)
_REPEAT_ONCE = re.compile(r"\brepeat(?:s|ed)?\b(?![^.;]*\b(?:if|until|unless|as (?:needed|necessary|required))\b)", re.I)


def origin_of(body: Mapping[str, Any], key: str, text: str, source: tuple[Span, ...],
              conventions: str, near: int | None = None, avoid: tuple[Span, ...] = ()) -> ValueOrigin | None:
    """Where the value `body[key]` comes from, or None (see the module docstring). `near`: where the
    item's own name is written; of equal quantities the sentence states, the closest is the item's."""
    kind, _required = _kind_of(body, key)
    written = str(body[key])
    before = source[0][0] if source else len(text)
    earlier = [(0, before)]
    if kind in MEASURED:
        # a block's wait gathers the sentences of all its conditions, oldest first: its time is the one the
        # latest of them states (a condition of the sentence before that conventions off drops may share it)
        where = _find_quantity(written, text, source[::-1] if body.get("type") == "wait_time" else source, near=near, avoid=avoid)
        if where is None and not _states_other(written, text, source):
            # a setting carried from earlier ("spin again") -- never when the item's own sentence states
            # a different quantity of the same kind: then the value contradicts its sentence
            where = _find_quantity(written, text, earlier)
            if where is not None and not _carried(body, key, text, source, where):
                where = None  # the same number elsewhere in the text is no origin: the sentence does not refer to it
        own = next((s for s in source if s[0] <= where[0] < s[1]), None) if where else None
        if own and conv.explaining(_primitive(body), key, written, None) is not None \
                and not _same_clause(body, where, text, own):
            where = None  # a planner default equal to a number of another clause ("centrifuge, then incubate 5 min")
        if where:
            return ValueOrigin.text(*where)
        c = conv.explaining(_primitive(body), key, written, conventions, same_value)
        return ValueOrigin.by_convention(c.name) if c else None
    if kind in ("count", "action_name"):
        count = str(body.get("count", "")) if key == "action_name" or kind == "action_name" else written
        # a total the sentence states ("for a total of three washes") is where the count comes from
        where = next(((a + q.span[0], a + q.span[1]) for a, b in source for q in _read(text, a, b)
                      if q.kind is Kind.COUNT and q.value == w_count(count) + 1
                      and TOTAL_OF.search(text[max(a, a + q.span[0] - 14):a + q.span[0]])), None) \
            or _find_quantity(count, text, source, count=True)
        if where:
            return ValueOrigin.text(*where)
        m = next((_REPEAT_WORD.search(text, a, b) for a, b in source), None)
        if m and kind == "action_name":
            return ValueOrigin.text(m.start(), m.end())
        once = next((r for a, b in source if (r := _REPEAT_ONCE.search(text, a, b))), None)
        if kind == "count" and count == "1" and once is not None \
                and not any(q.kind is Kind.COUNT for span in source for q, _w in _quantities(text, span)):
            # "repeat step 2", "repeat the wash": the text asks for the step once more (a count it states)
            return ValueOrigin.text(once.start(), once.end())
        c = conv.explaining(_primitive(body), "count", count, conventions, same_value)
        return ValueOrigin.by_convention(c.name) if c else None
    # a name: its words in the source sentence, else where the text named it before
    # ("spin" names the centrifuge in its own sentence, before any other sentence's "centrifuge")
    where = _find_words(written, text, source)
    if where is None and (entails := _DEVICE_ENTAILED_BY.get(written.lower())) is not None:
        where = next(((m.start(), m.end()) for a, b in source if (m := entails.search(text, a, b))), None)
    where = where or _find_words(written, text, [(0, before)]) or _find_words(written, text, [(0, len(text))])
    if where:
        return ValueOrigin.text(*where)
    c = conv.explaining(_primitive(body), key, written, conventions)
    return ValueOrigin.by_convention(c.name) if c else None


# A value stated earlier is this item's value only when the item's sentence refers back to it ("spin
# again", "wash as before", "with the same buffer") or when the earlier sentence set the same device
# ("set the centrifuge to 4 °C" ... "spin at 500 x g"). Otherwise an earlier "2 mL" or "5%" that
# happens to equal a planner's default would pass for the text's value.

def _carried(body: Mapping[str, Any], key: str, text: str, source: tuple[Span, ...], where: Span) -> bool:
    # a value equal to a convention's default (2 mL, 5 min, 5% CO2) is indistinguishable from the
    # planner's default: it is carried only when the sentence refers back AND the earlier line set the
    # same device ("centrifuge as in step 2")
    looks_default = conv.explaining(_primitive(body), key, str(body[key]), "biop2e", same_value) is not None
    refers_back = any(lx.REFERS_BACK.search(text, a, b) for a, b in source)
    if refers_back and not looks_default:
        return True
    device = _device_of(body)
    if device is None or (looks_default and not refers_back):
        return False
    line_start = text.rfind("\n", 0, where[0]) + 1
    line_end = text.find("\n", where[1])
    earlier_line = text[line_start:len(text) if line_end < 0 else line_end]
    pattern = _DEVICE_ENTAILED_BY.get(device)
    return bool(re.search(r"\b" + re.escape(device), earlier_line, re.I) or (pattern and pattern.search(earlier_line)))


def _device_of(body: Mapping[str, Any]) -> str | None:
    """The device whose setting the item carries (None for a liquid amount or a wait of no device)."""
    action = str(body.get("action") or body.get("type") or "")
    if action in ("set_centrifuge", "put_into_centrifuge", "take_out_centrifuge"):
        return "centrifuge"
    if action in _USES_INCUBATOR:
        return "incubator"
    device = body.get("device")
    return str(device).lower() if device else None


# Words that name a device's operation so closely that they state the device: a g-force or a spin
# happens in a centrifuge, a CO2 level or days of cell culture in an incubator. "Incubate" alone does
# not: tubes are incubated on a bench, in a water bath or a heat block as often as in an incubator.
# culturing, which runs an incubator; a culture named as a thing ("to split the culture", "a culture of E. coli")
# runs nothing (a medium change, "replace the culture medium", continues the culture it belongs to)
_CULTURE_VERB = (r"(?<!\bthe\s)(?<!\ba\s)(?<!\ban\s)(?<!\bthis\s)(?<!\beach\s)(?<!\byour\s)\bcultur\w*"
                 r"|\bculture\s+medi(?:um|a)\b")
_DEVICE_ENTAILED_BY = {
    "centrifuge": re.compile(r"centrifug\w*|\bspin\w*|\bspun\b|\bpellet\w*|\d\s*(?:×|x)\s?g\b|\brcf\b", re.I),
    "incubator": re.compile(r"\bCO2\b|\bCO₂|" + _CULTURE_VERB, re.I),
}
_USES_INCUBATOR = frozenset({"put_into_incubator", "take_out_incubator", "set_incubator"})


def _incubator_unstated(body: Mapping[str, Any], text: str, source: tuple[Span, ...], conventions: str) -> str | None:
    """The reason an incubator item cannot be emitted: the text never names the device and the
    convention that supplies it is off; None when it is named, entailed or supplied."""
    uses = str(body.get("action")) in _USES_INCUBATOR or str(body.get("device", "")).lower() == "incubator"
    if not uses or "incubation_device" in conv.SETS.get(conventions, ()):
        return None
    if origin_of({"action": "start_device", "device": "incubator"}, "device", text, source, conventions) is not None:
        return None
    return (f"{_primitive(body)}: the incubation names no device (an incubator, a water bath, a heat block or the bench); "
            "the incubator is the convention incubation_device (--conventions biop2e); the item is not emitted")


_INCUBATOR_TO_DEVICE = {"put_into_incubator": "put_into_device", "take_out_incubator": "take_out_device",
                        "set_incubator": "set_device"}


def _on_unnamed_device(body: Mapping[str, Any]) -> dict[str, Any] | None:
    """The incubator item as the same step on an unnamed device (None when it has no such form)."""
    action = str(body.get("action") or "")
    if action in _INCUBATOR_TO_DEVICE:
        rest = {k: v for k, v in body.items() if k not in ("action", "device") and not (action == "set_incubator" and k == "CO2")}
        return {"action": _INCUBATOR_TO_DEVICE[action], "device": UNNAMED_DEVICE, **rest}
    if str(body.get("device", "")).lower() == "incubator":
        return {**body, "device": UNNAMED_DEVICE}
    return None


# With conventions off, a name the text never gives (the planner's "culture dish" for material whose
# vessel is not named, "PBS" for a wash that names no liquid) is written as what it is: a container or
# liquid the protocol leaves unnamed, for the user or the robot's own state to resolve. The robot's
# fixed places are names of its world, not claims about the protocol.
_WORLD_PLACES = frozenset({"workspace", "microscopic observation area", "waste container", "waste"})
_LIQUID_ROLES = frozenset({"aspirate.object", "cell_dilution.diluent", "gradient_dilution.diluent",
                           "add_reagent_to_plate.reagent"})
UNNAMED_LIQUID, UNNAMED_CONTAINER, UNNAMED_TOOL, UNNAMED_DEVICE = "unnamed liquid", "unnamed container", "unnamed filter", "unnamed device"


_STATE_THINGS = re.compile(r"\b(?:cell suspension|filtrate|supernatant|pellet|medium|cells)\b", re.I)


def _state_names_stated(observe: str, text: str) -> bool:
    """Does the text name every container and material a state description speaks of (each of their
    words, so "new centrifuge tube" is not stated by a text that says only "tube")?"""
    phrases = [name for _at, name in lx.containers(observe)] + [m.group(0) for m in _STATE_THINGS.finditer(observe)]
    if re.search(r"\bV\s?mL\b|required volume", observe) and not re.search(r"\bV\s?mL\b|required volume", text, re.I):
        return False  # a seeding calculation ("the required volume V mL ... calculated") the text does not ask for
    removed = re.match(r"^(?:most of the\s+)?(.+?)\s+(?:has been\s+|have been\s+)?removed\b", observe, re.I)
    if removed and not _head_named(removed.group(1), text):
        return False  # "PBS removed" after a wash whose liquid the text does not name
    return all(_words_occur([w for w in _WORD.findall(phrase) if w.lower() not in _STOP and not any(ch.isdigit() for ch in w)], text)
               for phrase in phrases)


def _words_occur(words: Iterable[str], text: str) -> bool:
    """Does each word occur in the text (by its first five letters, so plurals and inflections count)?"""
    return all(find_word(text, w[:5], ends=False) for w in words)


_CONTENT_IN = re.compile(r"^(supernatant|flow-?through|filtrate|eluate|lysate|suspension|cell suspension)\s+in\s+(.+)$", re.I)
_CONTAINER_WORDS = frozenset(w for h in lx.CONTAINER_HEADS for w in [h.split()[-1]])
_NEAR = 48  # characters: a few words before a noun (and fewer after it) qualify it


def _head_named(written: str, text: str) -> bool:
    """Does the text name this thing: its head noun (the last word, singular or plural), and every
    other word of the name somewhere (a planner's "culture medium to prepare a concentration
    gradient" is not named by a text that says only "gradient")?"""
    if (inside := _CONTENT_IN.match(written)) is not None:
        # "supernatant in 1.5 mL tube": the content and its container, each named where the text names it
        return _head_named(inside.group(1), text) and _head_named(inside.group(2), text)
    words = [w for w in _WORD.findall(written) if w.lower() not in _STOP]
    if not words:  # a short code name ("PE", "P1", "EB"): the text writes it as it is
        name = written.strip()
        return bool(_CODE_NAME.fullmatch(name)) and re.search(rf"(?<![\w-]){re.escape(name)}(?![\w-])", text) is not None
    head = words[-1]
    if len(words) > 1 and head.lower() in _CONTAINER_WORDS:
        # a container is named by a container phrase of the text that has all its words ("centrifuge the
        # tube" names a tube, not a "centrifuge tube")
        wanted = {w.lower()[:5] for w in words}
        return any(wanted <= {w.lower()[:5] for w in _WORD.findall(phrase)} for _at, phrase in lx.containers(text))
    stem = head[:-1] if head.lower().endswith("s") and len(head) > 4 else head
    heads = list(iter_words(text, stem, plural=True))
    if not heads:
        return False
    if not words[:-1]:
        return True
    # the other words qualify that noun where the text names it ("centrifuge tube" is not named by a text
    # that says "centrifuge for 5 min" and, elsewhere, "the tube"): they stand near one mention of it
    return any(_words_occur(words[:-1], text[max(0, a - _NEAR):b + _NEAR // 2]) for a, b in heads)


def _unnamed(body: Mapping[str, Any], key: str, text: str, sentence: str = "") -> str | None:
    """The name to write for a name value the text does not give (with conventions off): the value
    itself when named somewhere in the text or a place of the robot's world; the item's own sentence's
    container of the same kind when the planner's name adds words to it ("culture dish" where the
    sentence says "the dish"); None to leave an optional one out; else the unnamed role. A resource
    list keeps only the entries the text names."""
    written = str(body[key])
    if body.get("type") == "resource_ready" and key == "prepare":
        entries = [_as_written_with_plus(e, text) or e for e in (x.strip() for x in written.split(",")) if e]
        kept = [e for e in entries if e.lower() in _WORLD_PLACES or _head_named(e, text)]
        return ", ".join(kept) if kept else None
    if body.get("type") in ("visual_state", "device_state") or key == "state":
        return written  # descriptions are checked as stated or not elsewhere
    if written.lower() in _WORLD_PLACES or written.lower().startswith(UNNAMED_LIQUID.split()[0]) or _head_named(written, text):
        return written
    if (plus := _as_written_with_plus(written, text)) is not None:
        return plus
    if (d := _DEVICE_ENTAILED_BY.get(written.lower())) is not None and d.search(text):
        return written
    head = written.lower().split()[-1].rstrip("s") if written.split() else ""
    # (a "new" or "fresh" one is another vessel than the one in use: never the planner's current container)
    same_head = [name for _at, name in lx.containers(sentence) if name.lower().split()[-1].rstrip("s") == head
                 and not _ANOTHER_VESSEL.match(name)]
    if head and len(same_head) == 1 and same_head[0] not in {str(v) for k, v in body.items() if k != key}:
        return same_head[0]  # (never the item's other container: a transfer from a tube into itself)
    return _unnamed_role(body, key)


_ANOTHER_VESSEL = re.compile(r"^(?:an?\s+|the\s+)?(?:new|fresh|another|second|separate|clean|empty|different)\b", re.I)


def _as_written_with_plus(written: str, text: str) -> str | None:
    """ "DMEM supplemented with 10% FBS" where the text writes "DMEM + 10% FBS" (the clause reader reads "+"
    so): the name as the text writes it."""
    base, sep, supplement = written.partition(" supplemented with ")
    if not sep or not base.strip() or not supplement.strip():
        return None
    m = re.search(re.escape(base.strip()) + r"\s*\+\s*" + re.escape(supplement.strip()), text, re.I)
    return m.group(0) if m else None


def _unnamed_role(body: Mapping[str, Any], key: str) -> str | None:
    """The unnamed role for a name the text does not give (None: the field is optional and left out)."""
    _kind, required = _kind_of(body, key)
    if not required:
        return None
    role = f"{_primitive(body)}.{key}"
    if role in _LIQUID_ROLES:
        return UNNAMED_LIQUID
    if key == "filter_tool":
        return UNNAMED_TOOL
    if key == "device":
        return UNNAMED_DEVICE
    return UNNAMED_CONTAINER


# Amounts a protocol states in words, which the action space admits as symbolic values: a relative
# volume ("an equal volume", "the same volume") or a vague duration ("several minutes").
_WORDED = {
    "volume": re.compile(r"\b(?:equal|same|identical|double|half)\s+volumes?\b|"
                         r"(?<![\w.])[0-9]+(?:\.[0-9]+)?(?:/[0-9]+)?\s(?:volumes?|vol)\b", re.I),  # "2 volumes", "1/10 volume"
    "duration": re.compile(r"\b(?:several|a few|a couple of)\s+(?:seconds|minutes|hours|days)\b", re.I),
}


def _stated_symbol(kind: str, text: str, source: tuple[Span, ...]) -> Span | None:
    pattern = _WORDED.get(kind)
    if pattern is None:
        return None
    return next(((m.start(), m.end()) for a, b in source if (m := pattern.search(text, a, b))), None)


def _sentence_text(text: str, source: tuple[Span, ...]) -> str:
    return " ".join(text[a:b] for a, b in source)


_GENERAL_FORM: dict[str, Callable[[dict[str, Any], str], dict[str, Any]]] = {
    "set_incubator": lambda body, missing: {"action": "set_device", "device": "incubator",
                                            **{k: v for k, v in body.items() if k not in ("action", missing)}},
}


def faithful_item(body: dict[str, Any], source: tuple[Span, ...], text: str, conventions: str,
                  problems: list[tuple[tuple[Span, ...], str]], added_by: ValueOrigin | None = None,
                  assumed: frozenset[str] = frozenset(), near: int | None = None,
                  avoid: tuple[Span, ...] = ()) -> Item | None:
    """The item for one program entry, its values given origins; None (and a problem recorded) when
    it cannot be emitted faithfully or a check refuses it. `assumed`: names the planner chose for what
    the sentence leaves unnamed; with conventions off they are written as unnamed roles."""
    body = dict(body)
    values: dict[str, ValueOrigin] = {}
    if (unstated := _incubator_unstated(body, text, source, conventions)) is not None:
        if conventions != "none" or (general := _on_unnamed_device(body)) is None:
            problems.append((source, unstated))
            return None
        # the text says to incubate (at its temperature, for its time) and names no device: the run is
        # kept on an "unnamed device" for the operator or robot to choose, never in a CO2 incubator
        body = general
        values["device"] = ValueOrigin.text(*source[0]) if source else ValueOrigin.by_note(None)
    if body.get("type") == "visual_state" and _CHECKPOINT.search(str(body.get("observe", ""))):
        if "default_checkpoint" not in conv.SETS.get(conventions, ()):
            return None  # no stated condition: with conventions off there is no checkpoint
        return Item(body=body, source=source, values={"observe": ValueOrigin.by_convention("default_checkpoint")},
                    added_by=ValueOrigin.by_convention("default_checkpoint"))
    if conventions == "none" and body.get("type") == "resource_ready" and body.get("prepare"):
        if assumed:
            body["prepare"] = ", ".join(e for e in (x.strip() for x in str(body["prepare"]).split(",")) if e not in assumed)
        body["prepare"] = _unnamed(body, "prepare", text) if body["prepare"] else None
        if body["prepare"] is None:
            return None  # every resource it lists is one the text leaves unnamed
    # names first: an item's own name places its quantities ("10 µL of B" is the second "10 µL")
    for key in sorted((k for k in body if k not in ("action", "type")), key=lambda k: _kind_of(body, k)[0] in MEASURED):
        kind, required = _kind_of(body, key)
        if conventions == "none" and kind == "text" and key != "prepare":
            named = _unnamed_role(body, key) if body[key] in assumed else _unnamed(body, key, text, _sentence_text(text, source))
            if named is None:
                del body[key]
                continue
            if named != body[key]:
                as_written = named == _as_written_with_plus(str(body[key]), text)
                body[key] = named
                if not as_written:  # an unnamed role or the sentence's own container: the sentence is its origin
                    values[key] = ValueOrigin.text(*source[0]) if source else ValueOrigin.by_note(None)
                    continue
        origin = origin_of(body, key, text, source, conventions, near=near, avoid=avoid if kind in MEASURED else ())
        if origin is not None:
            values[key] = origin
            if near is None and origin.span is not None and origin.span[1] - origin.span[0] < 60:
                # the item's first value (its name, its speed): the rest are the ones written beside it
                near = origin.span[0]
            continue
        if conventions != "none" or kind not in MEASURED | {"count", "action_name"}:
            continue  # names without an anchor are counted by the audit; biop2e keeps its values (warned there)
        if kind in _SYMBOLIC:
            stated = _stated_symbol(kind, text, source)
            if stated is not None:  # the sentence says it in words ("an equal volume", "a few minutes")
                body[key] = text[stated[0]:stated[1]].lower()
                values[key] = ValueOrigin.text(*stated)
            else:
                body[key] = _SYMBOLIC[kind]
                values[key] = ValueOrigin.text(*source[0]) if source else ValueOrigin.by_note(None)
        elif not required:
            del body[key]
        elif (general := _GENERAL_FORM.get(_primitive(body))) is not None:
            # the specific primitive needs a value the text lacks; its general-purpose form carries
            # only the settings stated ("incubate at 37 °C" with no CO2: set_device incubator, temp)
            return faithful_item(general(body, key), source, text, conventions, problems, added_by)
        else:
            problems.append((source, f"{_primitive(body)}: the text states no {key} and conventions are off "
                                     f"(--conventions none); the item is not emitted"))
            return None
    if body.get("action") == "set_device" and set(body) <= {"action", "device"}:
        return None  # "incubate 15 min in the dark": no setting that the text states, nothing to program
    sentence = _sentence_text(text, source)
    for check in item_checks():
        reason = check(body, sentence)
        if reason:
            problems.append((source, reason))
            return None
    values = {k: values[k] for k in body if k in values} | {k: v for k, v in values.items() if k not in body}  # in the body's order
    return Item(body=body, source=source, values=values, added_by=added_by)


# ------------------------------------------------------------------------------- stated or implied
# The words by which a sentence states each primitive. An item whose source sentence contains none of
# its primitive's words was added by the planner because the operation needs it (put the tube into
# the centrifuge before spinning, start the incubator, take the vessel out, discard the supernatant
# after a spin): it is marked `added_by: convention implicit_steps`, so that a reviewer note removing
# it does not contradict the protocol, and the record shows it was not stated.
# a line that opens with a measured liquid ("- 2 ml TrypLE, 37C 4 min", "+ 250 µl buffer"): bench shorthand
# for adding it (the clause reader's bare_volume rule reads it so)
_MEASURED_LINE = (r"(?:^|[\n;:]\s*)(?:[-*•–+]\s*|\d{1,2}[.)]\s*)?(?:then\s+|and\s+|another\s+)?~?\d+(?:[.,]\d+)?\s*"
                  r"(?:ml|μl|µl|ul|l)\s+(?:of\s+)?[a-z]")
# a table row with a cell that is only an amount ("Trypsin-EDTA | 1 mL | 5 min"): that amount of the row's
# reagent is measured in
_MEASURED_CELL = r"(?:^|[|\t])\s*~?\d+(?:[.,]\d+)?\s*(?:ml|μl|µl|ul)\s*(?=[|\t]|$)"
# a vessel that holds a stated amount of a liquid ("into a dish containing 8 ml of medium") has it measured in first
_FILLED_VESSEL = r"(?:contain|hold|has\b|filled\s+with)\w*\s+~?\d+(?:[.,]\d+)?\s*(?:ml|μl|µl|ul)\s"
_STATES = {
    "pick_and_place": r"pick|plac|put|move|transfer|return|set\b|stand",
    "transfer": r"transfer|move|place|put|return|bring|take|remove|carry|lift",
    "repeat": r"repeat|again|times|twice|thrice|washes|rinses|each|\d\s?[x×](?![\w])|(?<![\w])[x×]\s?\d",
    # (an "inverted microscope" is the kind of microscope, no inverting of the vessel)
    "shake": r"shak|swirl|rock|tilt|agitat|mix|invert(?!ed\s+(?:[\w-]+\s+)?microscop)|tap|vortex|flick|rotat",
    "aspirate": _MEASURED_LINE + "|" + _FILLED_VESSEL + "|" + _MEASURED_CELL + r"|aspirat|pipet|add|transfer|remov|wash|rins|resuspend|dissolv|collect|withdraw|draw|take up|tak(?:e|ing)\s+\d|dilut|replac|chang|"
                r"combin|pool|mix\w*:?\s+\d|mix\w*\s+(?:together\s+)?the\s+following|assembl|set\s+up\b|(?:with|using)\s+~?\s*\d+(?:[.,]\d+)?\s*(?:ml|μl|µl|ul|vol)|(?:put|plac|load)\w*\s+~?\d|"
                r"supplement|fill|dispens|load|seed|plate|neutrali|stop|cover|layer|apply|pour|elut|\bin\s+~?\s*\d+(?:[.,]\d+)?\s*(?:ml|μl|µl|ul)\s+(?:of\s+)?(?!(?:[\w-]+\s+)?(?:tubes?|flasks?|plates?|dish|vials?|bottles?|columns?)\b)[a-z]",
    "dispense": _MEASURED_LINE + "|" + _FILLED_VESSEL + "|" + _MEASURED_CELL + r"|dispens|pipet|add|transfer|wash|rins|resuspend|dissolv|collect|discard|dilut|replac|chang|supplement|fill|combin|pool|mix\w*:?\s+\d|mix\w*\s+(?:together\s+)?the\s+following|assembl|set\s+up\b|"
                r"(?:with|using)\s+~?\s*\d+(?:[.,]\d+)?\s*(?:ml|μl|µl|ul|vol)|(?:put|plac)\w*\s+~?\d|"
                r"load|seed|plate|neutrali|stop|cover|layer|apply|pour|elut|remov|aspirat|into|onto|\bin\s+~?\s*\d+(?:[.,]\d+)?\s*(?:ml|μl|µl|ul)\s+(?:of\s+)?(?!(?:[\w-]+\s+)?(?:tubes?|flasks?|plates?|dish|vials?|bottles?|columns?)\b)[a-z]",
    "transfer_liquid": r"transfer|pipet|mov|pour|collect|decant|\bappl(?:y|ied)\b|\bload",
    "discard_supernatant": r"discard|remov|aspirat|decant|pour|supernatant",
    # the medium (or another named liquid) is what is removed: "remove and discard the supernatant" does not state it
    "discard_medium": r"(?:discard|remov|aspirat|decant|pour|tak|draw|pipett?e?\s+off)\w*[^.;]*?\b(?:medium|media|liquid|solution|buffer|"
                      r"fluid|trypsin|pbs|reagent|wash|flow[-–\s]?through|ethanol|etoh|isopropanol|alcohol)|\b(?:replac|chang|refresh)\w*"
                      # a wash or rinse removes its liquid again: adding it three times and never
                      # drawing it off would overflow the vessel
                      r"|\b(?:wash|rins)\w*"
                      # "aspirate each well": the wells' liquid
                      r"|\b(?:aspirat|remov|empt)\w*\s+(?:(?:each|every|all|both)\s+(?:of\s+)?)?(?:the\s+)?wells?\b(?![\s-]*plates?\b)",
    "put_into_centrifuge": r"centrifug|spin|spun|pellet",
    "take_out_centrifuge": r"(?:remove|take)\w*[^.;]*centrifuge",
    "set_centrifuge": r"centrifug|spin|spun|pellet|×\s?g|x\s?g|rpm|rcf",
    "put_into_incubator": r"incubat|cultur|return|place|put|grow|maintain|keep|leave|\bheat|\bwarm|\bbak(?:e|ed|ing)\b|denatur",
    "take_out_incubator": r"(?:remove|take)\w*[^.;]*incubator|out of the incubator",
    "set_incubator": r"incubat|cultur|°C|℃|\d\s?C\b|CO2|CO₂|grow|maintain",
    "start_device": r"\bstart|\brun\b|switch on|turn on",
    "set_device": r"\bset\b|adjust|°C|℃|\d\s?C\b|rpm|speed|temperature|program",
    "put_into_device": r"place|put|insert|load|into the|in the|immerse|transfer",
    "take_out_device": r"remov|take|out of",
    "resuspension": r"resusp|re-suspend|pipet\w* up and down|triturat|mix|disperse|suspend|dissolv|pipet\w* (?:\w+ly )?to (?:break up|dissociate|separate)",
    "microscopic_observe": r"observ|microscop|check|inspect|examin|monitor|look|view|confluen",
    "cell_dilution": r"dilut|adjust|bring",
    "cell_storage": r"stor|freez|froz|aliquot|cryo|vial",
    "cell_seed": r"seed|plate|sow|dispens|distribut",
    "gradient_dilution": r"dilut|gradient|serial|series|concentration",
    "add_reagent_to_plate": r"add|dispens|pipet|well",
    "measure_cell_viability": r"measur|read|absorbance|OD|viabilit|detect|record",
    "count_cells_trypan_blue": r"count|trypan|hemocytometer|haemocytometer|neubauer",  # ("a humid chamber" counts nothing)
    "filter_cell_suspension": r"filter|strain|mesh|sieve|pass\w* through|through",
    "cut_in_piece": r"cut|minc|chop|dice|slice|piece",
}
_STATES_RE = {k: re.compile(v, re.I) for k, v in _STATES.items()}


def stated_by(body: Mapping[str, Any], sentence: str) -> bool:
    """Does the sentence state this primitive (a monitor is stated when it has a text value)?"""
    pattern = _STATES_RE.get(str(body.get("action")))
    return pattern is None or bool(pattern.search(sentence)) or entailed_by(body, sentence)


# A device operation the sentence states entails running the device and unloading it: "spin the tube
# at 300 g" means load, set, start, wait, unload. Starting and unloading are then part of what the
# sentence says, not additions (a program that loads a centrifuge and never starts it, or discards
# medium from a dish still in the incubator, is not what the text asks for). Steps with a meaning of
# their own (discarding the supernatant, moving to a new tube, counting) are not entailed.
_CELL_TIME = r"\d+(?:\.\d+)?(?:\s*[-–]\s*\d+(?:\.\d+)?)?\s*(?:min|mins|minutes|h|hr|hrs|hours|s|sec|secs|seconds)"
_CELL_TEMP = r"-?\d+(?:\.\d+)?\s?(?:°\s?C|℃|C\b)"
_OPERATES = {
    "centrifuge": _STATES_RE["set_centrifuge"],
    # an incubation, or a hold at a stated temperature ("heat ... at 95 °C"), runs the device it is planned on
    "incubator": re.compile(r"incubat|" + _CULTURE_VERB + r"|\bheat|\bwarm|\bbak(?:e|ed|ing)\b|denatur|\bat\s+\d+(?:\.\d+)?\s?(?:°\s?C|℃|C\b)"
                            # a table cell of a time and a temperature ("| 5 min, 37 °C |"): a hold at that temperature
                            r"|(?:^|[|\t])\s*(?:" + _CELL_TIME + r"\s*,?\s*" + _CELL_TEMP + "|" + _CELL_TEMP + r"\s*,?\s*" + _CELL_TIME
                            + r")\s*(?=[|\t]|$)", re.I),
    # "store the DNA at -20 °C" puts it into the cold store the planner calls a freezer or refrigerator
    "freezer": re.compile(r"\bstor(?:e|ed|ing)\b|\bfreez|\bfroze", re.I),
    "refrigerator": re.compile(r"\bstor(?:e|ed|ing)\b|\brefrigerat|\bfridge", re.I),
}
_UNLOADS = {"take_out_centrifuge": "centrifuge", "take_out_incubator": "incubator", "put_into_incubator": "incubator"}


def _operates(device: str, sentence: str) -> bool:
    pattern = _OPERATES.get(device.lower())
    if pattern is not None:
        return bool(pattern.search(sentence))
    return bool(device) and find_word(sentence, device, ends=False) is not None


@lru_cache(maxsize=4096)  # one sentence is read for each of its subtasks
def _expanded(sentence: str) -> str:
    """The sentence as the clause reader saw it: bench shorthand expanded, and without its numbered label
    ("Wash #2: leave 1 min on the bench" states no wash)."""
    return expand_shorthand(strip_numbered_label(_MARK.sub("", sentence, count=1)))

_REMOVALS = frozenset({"discard_supernatant", "discard_medium", "transfer_liquid", "filter_cell_suspension", "cell_storage"})
_REMOVED_STATE = re.compile(r"\bremoved\b", re.I)

_GENERIC_STATE_WORDS = frozenset(["most", "all", "been", "have", "has", "the", "and", "with", "from", "into", "cells", "cell", "previous", "subtasks", "completed", "complete", "done", "ready", "state", "steps", "step"])


def observed_in(observe: str, sentence: str) -> bool:
    """Does the sentence speak of the state a visual_state monitor waits for (a content word, by stem)?"""
    low = sentence.lower()
    if re.search(r"\bremoved\b", observe, re.I) and not _REMOVAL.search(low):
        return False  # "wash buffer removed" after a sentence that adds the buffer and removes nothing
    words = [w for w in re.findall(r"[a-z]{4,}", observe.lower()) if w not in _GENERIC_STATE_WORDS | {"removed"}]
    if not words:
        return True
    return any(w[:5] in low for w in words)


_REMOVAL = re.compile(r"\b(?:remov|discard|aspirat|decant|pour(?:ed|ing)?\s+off|drain|suck|withdr[ae]w|pipet(?:te)?\s+off|tip\s+off)", re.I)


def entailed_by(body: Mapping[str, Any], sentence: str) -> bool:
    """Is this item part of a device operation the sentence states (start the device, take out of it)?"""
    action = str(body.get("action"))
    if action == "start_device":
        return _operates(str(body.get("device") or ""), sentence)
    if action in _UNLOADS:
        return _operates(_UNLOADS[action], sentence)
    if action in ("take_out_device", "put_into_device"):  # "incubate it in a heat block": in, run, out
        return _operates(str(body.get("device") or ""), sentence)
    return False


# ------------------------------------------------------------------------------- Y0 items
# A vessel whose cells were just resuspended holds them in its liquid: removing that liquid before they
# are separated again (a spin, a wait for them to settle, the suspension moved out, the vessel moved) would
# discard the cells. Such a removal (usually one whose own vessel was not read, so that it fell on the
# vessel in hand) is refused with the reason.
_SEPARATED_BY = frozenset({"put_into_centrifuge", "take_out_centrifuge", "discard_supernatant", "transfer", "pick_and_place",
                           "transfer_liquid", "cell_seed", "filter_cell_suspension"})


def _refuse_discarding_a_suspension(blocks: list[IRBlock], problems: list[tuple[tuple[Span, ...], str]]) -> list[IRBlock]:
    suspended: set[str] = set()
    out = []
    for block in blocks:
        if any(m.body.get("type") == "wait_time" for m in block.monitor_items or ()):
            suspended.clear()
        subs = []
        for sub in block.subtasks:
            items = list(sub.items or ())
            for it in items:
                action, vessel = it.body.get("action"), str(it.body.get("object") or it.body.get("source") or "")
                if action == "discard_medium" and vessel in suspended:
                    problems.append((it.source, f"discard_medium: {vessel!r} holds the cells just resuspended in it, "
                                                "and nothing separated them since; removing its liquid would discard "
                                                "them, so the removal is not emitted"))
                    items = []  # (one line is one operation: the rest of it is not run half)
                    break
                if action == "resuspension":
                    suspended.add(vessel)
                elif action in _SEPARATED_BY:
                    suspended.discard(vessel)
            subs.append(replace(sub, items=tuple(items)))
        out.append(replace(block, subtasks=tuple(subs)))
    return out


def itemise(y0: IntermediateParse, block_sources: list[tuple[tuple[Span, ...], list[tuple[Span, ...]], list[bool]]], text: str,
            conventions: str, problems: list[tuple[tuple[Span, ...], str]],
            unread: Mapping[Span, list[str]] | None = None) -> IntermediateParse:
    """Y0 with items on every subtask and monitor line (see the module docstring); `unread` is the parts
    of sentences no operation was read from (sentence -> texts)."""
    from protoact.pipeline.rules.mapper import ir_to_program_shared

    program, _warnings, stats = ir_to_program_shared(y0)
    owners: list[list[int]] = stats["owners"]
    if len(block_sources) != len(y0.blocks) or len(program["stages"]) != len(y0.blocks):
        return y0  # shapes differ: leave the text to be read
    blocks = []
    # the amounts each sentence's actions have taken so far: "stop it with 8 ml of medium and move a quarter
    # into a dish that holds 8 ml of medium" writes "8 ml" twice, once for each addition
    taken: dict[tuple[Span, ...], list[Span]] = {}
    for b, (block, stage) in enumerate(zip(y0.blocks, program["stages"], strict=True)):
        cond_src, sub_srcs, implied, assumed = block_sources[b]
        all_src = tuple(dict.fromkeys([*cond_src, *(s for src in sub_srcs for s in src)]))
        mon_items = []
        implicit_ok = "implicit_steps" in conv.SETS.get(conventions, ())
        removed_before = b > 0 and any(it.body.get("action") in _REMOVALS for sub in blocks[-1].subtasks for it in sub.items or ())
        # a name guessed for one line and stated by none of the block's lines is no resource the text asks for
        index_of = {sub.number: k for k, sub in enumerate(block.subtasks)}

        def guessed_at(number: int) -> frozenset[str]:
            k = index_of.get(number, len(assumed))
            return assumed[k] if k < len(assumed) else frozenset()
        guessed_in_block = frozenset().union(*assumed) - {
            str(v) for a, n in zip(stage["subtasks"], owners[b], strict=True) for v in a.values() if str(v) not in guessed_at(n)}
        for m in stage["monitor"]:
            src = all_src if m.get("type") == "resource_ready" or not cond_src else tuple(cond_src)
            if not implicit_ok and m.get("type") == "visual_state" and not observed_in(str(m.get("observe") or ""), _sentence_text(text, src)):
                continue  # the state that follows a step the text leaves implicit (e.g. "supernatant removed" after a bare spin)
            if not implicit_ok and m.get("type") == "visual_state" and _REMOVED_STATE.search(str(m.get("observe") or "")) and not removed_before:
                continue  # "flowthrough removed" when the removal itself was not emitted: the state would wait for nothing
            if not implicit_ok and m.get("type") == "visual_state" and not _state_names_stated(str(m.get("observe") or ""), text):
                continue  # a state described with things the text never names ("the cell suspension in the new tube")
            item = faithful_item(m, src, text, conventions, problems, assumed=guessed_in_block)
            if item is not None:
                mon_items.append(item)
        subs = []
        for k, sub in enumerate(block.subtasks):
            src = sub_srcs[k] if k < len(sub_srcs) else ()
            bodies = [a for a, n in zip(stage["subtasks"], owners[b], strict=True) if n == sub.number]
            # the sentence as the clause reader saw it: bench shorthand ("tip off sup", "+ 250 µl")
            # states its operation in the expanded words
            sentence = _expanded(_sentence_text(text, src))
            flagged = k < len(implied) and implied[k]
            refused_before = len(problems)
            guessed = assumed[k] if k < len(assumed) else frozenset()
            items = []
            for a in bodies:
                if not ((stated := stated_by(a, sentence) and not flagged) or implicit_ok):
                    continue
                # a dispense's amount is the one its aspirate drew (the same words of the sentence)
                drawn = items[-1].values.get("amount") if items and a.get("action") == "dispense" \
                    and items[-1].body.get("action") == "aspirate" else None
                it = faithful_item(a, src, text, conventions, problems,
                                   added_by=None if stated else ValueOrigin.by_convention("implicit_steps"), assumed=guessed,
                                   near=drawn.span[0] if drawn is not None and drawn.span is not None else None,
                                   avoid=tuple(w for w in taken.get(src, ()) if drawn is None or w != drawn.span))
                if it is not None:
                    items.append(it)
                    taken.setdefault(src, []).extend(o.span for k, o in it.values.items()
                                                     if o.span is not None and _kind_of(it.body, k)[0] in MEASURED)
            if len(problems) > refused_before:
                items = []  # one line is one operation: its dispense without the refused aspirate would run half of it
            elif {"aspirate", "dispense"} <= {a.get("action") for a in bodies} and \
                    len({it.body.get("action") for it in items} & {"aspirate", "dispense"}) == 1:
                # nor when the sentence states only one half of it: a dispense of nothing, or liquid left in the tip
                items = [it for it in items if it.body.get("action") not in ("aspirate", "dispense")]
            subs.append(replace(sub, items=tuple(items)))
        mon_text = block.monitor
        if [i.body for i in mon_items] != list(stage["monitor"]):
            mon_text = monitor_sentence([i.body for i in mon_items]) or block.monitor
        blocks.append(replace(block, monitor=mon_text, subtasks=tuple(subs), monitor_items=tuple(mon_items)))
    blocks = _refuse_discarding_a_suspension(blocks, problems)
    if "paper_parameters_only" not in conv.SETS.get(conventions, ()):
        blocks = attach_stated_values(blocks, [tuple(cond) for cond, *_rest in block_sources], text)
        return add_stated_holds(settle_text(replace(y0, blocks=tuple(blocks)), program, owners), text, unread)
    return settle_text(replace(y0, blocks=tuple(blocks)), program, owners)


# ------------------------------------------------------------------------------- Y0 says what the program says
# The planner writes its English before the items are checked; where an item was refused, left out
# or given an unnamed role, the line is rewritten from the items (or removed when none remains), so
# that a reader of Y0 (and a reviewer numbering their notes) sees the program's actions and values.
_REPEAT_LINE = re.compile(r"\b(Repeat Subtasks )(\d+)(\s*[–—-]\s*)(\d+)")


def monitor_sentence(bodies: list[Mapping[str, Any]]) -> str:
    from protoact.pipeline.rules import phrasing as ph

    parts: list[str] = []
    for body in bodies:
        kind = body.get("type")
        if kind == "wait_time":
            parts.append(ph.waited("cells", str(body.get("time")), body.get("device")))
        elif kind == "resource_ready":
            parts.append(ph.available([x.strip() for x in str(body.get("prepare", "")).split(",")]))
        elif kind == "visual_state":
            observe = str(body.get("observe", "")).strip().rstrip(".")
            parts.append(f"{observe[:1].upper()}{observe[1:]}." if observe else "")
        elif kind == "device_state":
            parts.append(f"The {body.get('device')} is {body.get('state')}.")
    return " ".join(p for p in parts if p)


def settle_text(y0: IntermediateParse, program: Mapping[str, Any], owners: list[list[int]]) -> IntermediateParse:
    """Y0 whose lines say what their items say (see above)."""
    from protoact.pipeline.rules.rendering import render  # the parser's canonical sentence for an action

    kept: dict[int, int] = {}  # old subtask number -> new
    blocks = []
    n = 0
    for b, block in enumerate(y0.blocks):
        stage = program["stages"][b]
        subs = []
        for sub in block.subtasks:
            text_bodies = [a for a, o in zip(stage["subtasks"], owners[b], strict=True) if o == sub.number]
            if sub.items is None or not (sub.items or text_bodies):
                text = sub.text  # (a line of context, e.g. fitting the strainer before the filtering line)
            elif not sub.items:
                continue  # nothing of this line reached the program
            else:
                bodies = [dict(i.body) for i in sub.items]
                text = sub.text
                if bodies != text_bodies and not any(x.get("action") == "repeat" for x in bodies):
                    try:
                        text = " ".join(sentence for sentence, _acts in render(bodies)) or sub.text
                    except (KeyError, ValueError):
                        text = sub.text  # no sentence form: keep the planner's line (ActSchema uses the items)
            n += 1
            kept[sub.number] = n
            subs.append(replace(sub, number=n, text=text))
        if subs or any(m.body.get("type") != "resource_ready" for m in block.monitor_items or ()):
            blocks.append(replace(block, subtasks=tuple(subs)))  # (a resource check with no step after it checks for nothing)
    if len(kept) == y0.subtask_count:
        return replace(y0, blocks=tuple(blocks))
    numbers = sorted(kept)

    def renumber(m: re.Match[str]) -> str:
        first, last = int(m.group(2)), int(m.group(4))
        inside = [kept[k] for k in numbers if first <= k <= last]
        return f"{m.group(1)}{inside[0]}{m.group(3)}{inside[-1]}" if inside else m.group(0)

    def empty_range(line: str) -> bool:
        m = _REPEAT_LINE.search(line)
        return m is not None and not any(int(m.group(2)) <= k <= int(m.group(4)) for k in numbers)

    out = []
    for block in blocks:
        subs = tuple(replace(s, text=_REPEAT_LINE.sub(renumber, s.text)) for s in block.subtasks if not empty_range(s.text))
        if subs or block.monitor_items:
            out.append(replace(block, subtasks=subs))
    return replace(y0, blocks=tuple(out)).renumbered()


# ------------------------------------------------------------------------------- stated settings
# The action-space value kind a quantity of the text fills when an item of its sentence has a free field for it.
_FILLS = {Kind.VOLUME: "volume", Kind.DURATION: "duration", Kind.TEMPERATURE: "temperature", Kind.SPEED: "speed",
          Kind.FORCE: "force"}


def _free_field(body: Mapping[str, Any], value_kind: str) -> str | None:
    """The field of the item's primitive that takes a value of `value_kind` and is not set yet (for a
    general-purpose device also its known extra keys), or None. A field whose `exactly_one_of` group
    already has a value is not free."""
    space = load_action_space()
    item_kind = "monitor" if "type" in body and "action" not in body else "action"
    spec = space.primitive(item_kind, _primitive(body))
    if spec is None:
        return None
    keys = [p.name for p in spec.parameters.values() if p.kind == value_kind]
    if spec.extra.allowed:
        keys += [k for k, v in spec.extra.known_kinds.items() if v == value_kind]
    for key in keys:
        if key in body or any(key in c.fields and any(f in body for f in c.fields) for c in spec.constraints):
            continue
        return key
    return None


def _valid(body: Mapping[str, Any]) -> bool:
    field_ = "monitor" if "type" in body and "action" not in body else "subtasks"
    other = "subtasks" if field_ == "monitor" else "monitor"
    return not validate_program({"stages": [{field_: [dict(body)], other: []}]})


def _spelled(q: Quantity, value_kind: str) -> str | None:
    """The quantity written as a value of `value_kind`, or None when the action space cannot spell it."""
    space = load_action_space()
    kind = space.value_kinds[value_kind]
    value = q.canonical() if q.value is not None else (q.symbolic if kind.symbolic else None)
    if value is None or kind.check(value, space) is not None:
        return None
    return value


# (and an instruction whose full stop is missing: "... on ice Centrifuge for 10 min", see protoact.nlp.verbs)
# (an operation done "before" or "after" another is a clause of its own: "incubate 18 h before centrifuging at ...")
_CLAUSE_BREAK = re.compile(r"[,;:]\s*(?:and\s+then\s+|and\s+|then\s+)?|\s+(?:and\s+then|and|then)\s+|"
                           r"\s+(?:before|prior\s+to|after)\s+(?=[a-z]{3,}(?:ing|ation)\b)|(?<=[a-z0-9)%])\s+(?=(?-i:(?:"
                           + alternation(run_on_verbs(), capitalised=True) + r"))\b)", re.I)


_SETTINGS_ITEMS = frozenset({"set_device", "set_centrifuge", "set_incubator"})


def _anchor(item: Item) -> int | None:
    """Where an item is stated when its values say it better than its verb: a wait's own duration (the
    clause it holds in), a device setting's first value stated in its own sentence (a setting word such
    as "rpm" or "°C" is no verb of the run's own clause); None for other items."""
    if item.body.get("type") == "wait_time":
        origin = item.values.get("time")
        return origin.span[0] if origin is not None and origin.origin is Origin.TEXT and origin.span else None
    if item.body.get("action") in _SETTINGS_ITEMS:
        starts = [v.span[0] for key, v in item.values.items() if v.origin is Origin.TEXT and v.span is not None
                  and _kind_of(item.body, key)[0] in MEASURED and any(a <= v.span[0] < b for a, b in item.source)
                  and not str(item.body.get(key, "")).startswith("appropriate ")]  # a placeholder's span is the sentence
        return min(starts) if starts else None
    return None


_PASSIVE_CLAUSE = re.compile(r"(?:the|its|their|this|these|those|each|all)\s+(?:[\w-]+\s+){0,3}?(?:was|were|is|are)\s+(?:then\s+)?[a-z]+(?:ed|en|wn|t)\b", re.I)


def _same_clause(body: Mapping[str, Any], where: Span, text: str, sentence: Span, anchor: int | None = None) -> bool:
    """Is the quantity at `where` in the clause of the item's own verb (no clause with a verb of its
    own between them)? An item whose verb the sentence does not spell is given the benefit. `anchor`:
    where the item is stated when that is known better than by its verb (a wait: its duration)."""
    pattern = _STATES_RE.get(str(body.get("action")))
    if pattern is None and body.get("type") == "wait_time" and body.get("device"):
        pattern = _OPERATES.get(str(body["device"]).lower())  # the wait of a run: the verb of that run ("spin")
    verbs = [anchor] if anchor is not None else [v.start() for v in pattern.finditer(text, sentence[0], sentence[1])] if pattern else []
    if not verbs:
        return True
    # the mention of the item's verb nearest to the quantity ("remove and discard 40 µL": "discard")
    at = min(verbs, key=lambda p: (p > where[0], abs(where[0] - p)))
    a, b = (at, where[0]) if at < where[0] else (where[1], at)
    # (breaks found in the whole sentence, so that one that looks around its match sees the text)
    breaks = [m for m in _CLAUSE_BREAK.finditer(text, sentence[0], sentence[1]) if a <= m.start() < b]
    if (joined := REMOVE_AND_DISCARD.match(text, at)) is not None:
        breaks = [m for m in breaks if m.start() >= joined.end()]  # "remove and discard 40 µL": one removal
    if at > where[0] and breaks and (anchor is None or body.get("type") == "wait_time"):
        # the verb comes after a clause break: the quantity is in a clause before it, which is another
        # operation's when it has a verb of its own ("precipitate ... for 10 min on ice, and spin
        # again"), and the run's when it has none ("at 4 °C, centrifuge for 5 min")
        starts = [m.end() for m in _CLAUSE_BREAK.finditer(text, sentence[0], where[0])]
        own = text[max(starts, default=sentence[0]):where[0]]
        return not any(p.search(own) for p in (_VERBISH, _ACTION_VERBS, _HOLD_VERBS))
    for m in breaks:
        rest = text[m.end():b]
        if _VERBISH.match(rest) or _ACTION_VERBS.match(rest) or _HOLD_VERBS.match(rest) or re.match(r"resusp", rest, re.I):
            return False
        if (first := re.match(r"(?:\w+ly\s+)?([a-z]+)\b", rest, re.I)) and is_known_verb(first.group(1).lower()):
            return False  # a clause opened by any verb of the lexicon ("..., mix, and apply 150 µL for 1 h")
        if _PASSIVE_CLAUSE.match(rest):
            return False  # "... was discarded and the pellet was taken up in 3 mL": a clause with a subject of its own
        if at < where[0] and re.search(r"\bthen\b", m.group(0), re.I):
            return False  # "heat shock at 42 °C for 45 s, then back on ice 2 min": "then" starts the next step
    return True


def _alternative_at(text: str, sentence: Span) -> int:
    """Where the sentence's second alternative of settings begins (its end when it offers none)."""
    cut = alternative_start(text[sentence[0]:sentence[1]])
    return sentence[1] if cut is None else sentence[0] + cut


def _claimed_spans(blocks: Iterable[Any]) -> list[Span]:
    """The spans of the text that a measured value of an item already reads. A name's span, or the
    whole sentence behind a placeholder ("appropriate volume"), reads no quantity and claims none."""
    return [v.span for b in blocks for it in (*(b.monitor_items or ()), *(i for sub in b.subtasks for i in sub.items or ()))
            for key, v in it.values.items() if v.span is not None and v.origin is Origin.TEXT
            and _kind_of(it.body, key)[0] in MEASURED and not str(it.body.get(key, "")).startswith("appropriate ")]


_REPLACED_WITH = re.compile(r"\b(?:replac|chang|refresh|renew|exchang)\w*\s+(?:\S+\s+){0,4}?(?:with|by|for)\s+(?:\S+\s+){0,3}?$", re.I)


_LEFT_BEHIND_BEFORE = re.compile(r"\b(?:leaving|leave|till|until|except(?:\s+for)?)\s+(?:about\s+|approximately\s+|approx\.?\s+|roughly\s+|~\s*)?$", re.I)
# "EB (pre-warmed 50 °C)", "buffer heated to 65 °C": the state a liquid was brought to before it is used, no
# setting of the sentence's run or wait ("the tubes were heated to 65 °C" is the passive of an operation)
_PRIOR_STATE = re.compile(r"(?P<be>\b(?:was|were|is|are|be|been|being)\s+(?:(?:then|\w+ly)\s+)*)?\b(?:pre-?)?(?:warmed|heated|chilled|cooled|equilibrated)"
                          r"\s*(?:to\s+|at\s+)?$", re.I)
# "After 5 min at room temperature, ...", "every 10 min", "within 15 min": when something happens, no run's length
_TIME_REFERENCE_BEFORE = re.compile(r"\b(?:after|before|within|every|each|per|since)\s+(?:about\s+|approximately\s+|~\s*)?$", re.I)
_LEFT_BEHIND_AFTER = re.compile(r"\s*(?:of\s+[\w-]+(?:\s+[\w-]+)?\s+)?(?:is\s+|are\s+)?(?:left|remain(?:s|ing)?|behind)\b", re.I)


def attach_stated_values(blocks: list[Any], cond_sources: list[tuple[Span, ...]], text: str) -> list[Any]:
    """A volume, duration, temperature, force or speed that the text states in an item's own sentence
    but that no value of the program carries ("incubate at room temperature for 10 min": the wait
    carries the 10 min; "centrifuge ... at 4 °C": the run carries the force and the time) becomes the
    value of a free field of an item of that sentence (its action first, then its condition), with
    the quantity's span as its origin. A value is never guessed: only what the sentence states, and
    only into a field of its kind."""
    claimed = _claimed_spans(blocks)
    # (block, "sub"/"mon", subtask index, item index, own sentence spans), actions before conditions
    slots: list[tuple[int, str, int, int, tuple[Span, ...]]] = []
    for b, block in enumerate(blocks):
        for k, sub in enumerate(block.subtasks):
            for i, it in enumerate(sub.items or ()):
                slots.append((b, "sub", k, i, it.source))
    for b, block in enumerate(blocks):
        cond = cond_sources[b] if b < len(cond_sources) else ()
        for i, it in enumerate(block.monitor_items or ()):
            if cond and it.body.get("type") != "resource_ready":
                slots.append((b, "mon", 0, i, tuple(cond)))
    sentences = list(dict.fromkeys(span for *_rest, own in slots for span in own))
    updates: dict[tuple[int, str, int, int], Item] = {}
    for sentence in sentences:
        alternative = _alternative_at(text, sentence)
        examples = [(sentence[0] + m.start(), sentence[0] + m.end()) for m in EXAMPLE_BRACKET.finditer(text[sentence[0]:sentence[1]])]
        for q, where in _quantities(text, sentence):
            if where[0] >= alternative:
                break  # the sentence's second choice of settings ("... or at 4 °C overnight"): not this program's
            value_kind = _FILLS.get(q.kind)
            if (value_kind is None or q.attributive or q.ambiguous or q.alternative
                    or any(a < where[1] and where[0] < b for a, b in claimed + examples)
                    or not states_itself(q) or q.bound in ("<", "<=") or _LEFT_BEHIND_BEFORE.search(text, max(0, where[0] - 40), where[0])
                    or _LEFT_BEHIND_AFTER.match(text, where[1])
                    or ((prior := _PRIOR_STATE.search(text, max(0, where[0] - 30), where[0])) and not prior.group("be"))
                    or (q.kind is Kind.DURATION and _TIME_REFERENCE_BEFORE.search(text, max(0, where[0] - 20), where[0]))):
                continue  # (an upper limit, "store for up to a week", says how long at most, not how long; "until about
                #           1-2 mL is left", "leaving 100 µl" is what stays, never an amount moved)
            value = _spelled(q, value_kind)
            if value is None:
                continue
            for b, where_kind, k, i, own in slots:
                if sentence not in own:
                    continue
                key_ = (b, where_kind, k, i)
                item = updates.get(key_) or (blocks[b].subtasks[k].items[i] if where_kind == "sub" else blocks[b].monitor_items[i])
                key = _free_field(item.body, value_kind)
                if key is not None and item.body.get("action") in _REMOVALS and _REPLACED_WITH.search(text, sentence[0], where[0]):
                    continue  # "remove the ethanol and replace with 500 µL of fresh ethanol": the new liquid's amount
                if key is not None and not _same_clause(item.body, where, text, sentence, _anchor(item)):
                    continue  # "aspirate the supernatant, resuspend in 1 mL": the 1 mL is the resuspension's
                if key is None or not _valid({**item.body, key: value}):
                    continue  # an item the validator would refuse ("centrifuge" with no force or speed) takes nothing
                updates[key_] = replace(item, body={**item.body, key: value}, values={**item.values, key: ValueOrigin.text(*where)})
                claimed.append(where)
                break
    if not updates:
        return blocks
    out = []
    for b, block in enumerate(blocks):
        mons = tuple(updates.get((b, "mon", 0, i), it) for i, it in enumerate(block.monitor_items or ()))
        subs = tuple(sub if sub.items is None else
                     replace(sub, items=tuple(updates.get((b, "sub", k, i), it) for i, it in enumerate(sub.items)))
                     for k, sub in enumerate(block.subtasks))
        out.append(replace(block, subtasks=subs, monitor_items=mons if block.monitor_items is not None else None))
    return out


# ------------------------------------------------------------------------------- stated holds
# "Rinse the slide in buffer for 5 min", "chill on ice for 10 min", "let it stand 2 h at room
# temperature": the sentence states how long the sample is held after its action, and no item of the
# sentence has a field for it (the add carries no time). The program then waits that long before the
# next step, as the paper's format says a wait: a `wait_time` condition on the next block. Only a
# duration that a verb of holding governs (not "vortex 10 s", "every 5 min", "1 h after ...") is taken.
_HOLD_VERBS = re.compile(
    r"\b(?:incubat\w*|chill\w*|cool\w*|leave|leaving|left|let|allow\w*|stand\w*|sit|sitting|place[ds]?|placing|put|keep\w*|"
    r"kept|hold\w*|soak\w*|immers\w*|submerg\w*|rins\w*|wash\w*|equilibrat\w*|dry|dried|drying|air-dry\w*|warm\w*|heat\w*|"
    r"boil\w*|rest\w*|settl\w*|stain\w*|block\w*|fix|fixed|fixing|permeabili[sz]\w*|digest\w*|react\w*|expos\w*|treat\w*|"
    r"store[ds]?|storing|freez\w*|thaw\w*|melt\w*|cultur\w*|grow\w*|grown|dehydrat\w*|denatur\w*|anneal\w*|elut\w*|"
    r"precipitat\w*|bak\w*|dip\w*|wait\w*|pause\w*|steep\w*|dissolv\w*|return\w*|ice(?!-))\b", re.I)
# words after which a duration is not a hold: a frequency, a delay before something, a deadline or a schedule
_NOT_HOLD_BEFORE = re.compile(r"\b(?:every|each|after|before|within|until|till|per|than|up\s+to|no\s+more\s+than|over|in|by|from|since|of|"
                              r"last|first|next|later|ago)\s*[~≈]?\s*(?:about|approximately|approx\.?|roughly|around)?\s*$", re.I)
# (and "and" before a verb that opens a clause, learned from WLP train: "air-dry for 5 min and dissolve
# it in water at 55 °C" holds at no 55 °C)
_CLAUSE_CUT = re.compile(r"[.;:!?]|\bthen\b|,\s*and\b|\band\s+then\b|\band\s+(?=(?:" + alternation(coordinated_verbs()) + r")\b)", re.I)
_ACTION_VERBS = re.compile(r"\b(?:centrifug\w*|spin\w*|spun|vortex\w*|mix\w*|shak\w*|sonicat\w*|pipett?\w*|invert\w*|flick\w*|"
                           r"rotat\w*|rock\w*|agitat\w*|stir\w*|homogeni[sz]\w*|run\w*|read\w*|measur\w*|imag\w*|scan\w*|count\w*|"
                           r"electrophores\w*|electroporat\w*|pcr|cycl\w*|aspirat\w*|dispens\w*|transfer\w*|add\w*|remov\w*|discard\w*|"
                           r"pour\w*|grind\w*|ground|lys[ei]\w*|beat\w*|disrupt\w*|shear\w*|cut\w*|minc\w*|filter\w*|load\w*|"
                           r"spread\w*|streak\w*|seed\w*|inoculat\w*|dilut\w*|resuspend\w*|aliquot\w*|weigh\w*|dissolv\w*|"
                           r"microfug\w*|examin\w*|observ\w*|record\w*|photograph\w*|purif\w*)\b", re.I)
# a clause that forbids or limits the hold ("do not leave ... longer than 25 min") states no wait
_NEGATED = re.compile(r"\b(?:do\s+not|don't|never|avoid\w*|not\s+(?:more|longer)|no\s+(?:more|longer)|must\s+not|should\s+not|without)\b", re.I)


def _hold_quantities(text: str, sentence: Span, claimed: list[Span], not_before: int | None = None) -> tuple[tuple[Quantity, Span], tuple[Quantity, Span] | None] | None:
    """The first unclaimed duration of the sentence that a verb of holding governs, and the unclaimed
    temperature of the same clause (or None), each with its span in the text."""
    found = _quantities(text, sentence)

    def free(where: Span) -> bool:
        return not any(a < where[1] and where[0] < b for a, b in claimed)
    for q, where in found:
        if not_before is not None and where[0] < not_before:
            continue
        if (q.kind is not Kind.DURATION or q.ambiguous or q.alternative or q.per or q.bound in ("<", "<=") or not free(where)
                or _spelled(q, "duration") is None or not states_itself(q)):
            continue
        before = text[sentence[0]:where[0]]
        if before.count("(") > before.count(")") or re.search(r"\bor\s*$", before):
            continue  # an aside in brackets, or the second of two alternatives ("20 min or overnight")
        cuts = list(_CLAUSE_CUT.finditer(before))
        clause_start = sentence[0] + (cuts[-1].end() if cuts else 0)
        head = text[clause_start:where[0]]
        if _NOT_HOLD_BEFORE.search(head) or not _HOLD_VERBS.search(head) or _NEGATED.search(head):
            continue
        verbs = list(_HOLD_VERBS.finditer(head))
        if _ACTION_VERBS.search(head[verbs[-1].end():]):
            continue  # another action between the holding verb and the duration ("place ..., vortex 10 s")
        rest = text[where[1]:sentence[1]]
        cut = _CLAUSE_CUT.search(rest)
        clause_end = where[1] + (cut.start() if cut else len(rest))
        temp = next(((t, w) for t, w in found if t.kind is Kind.TEMPERATURE and clause_start <= w[0] and w[1] <= clause_end
                     and free(w) and not t.attributive and not t.alternative and _spelled(t, "temperature") is not None
                     and states_itself(t)), None)
        return (q, where), temp
    return None


# (a full stop only before a space: "0.1% Tween" and the step label "1." cut nothing)
_ITEMS_CLAUSE_CUT = re.compile(r"[;:!?]|(?<!^\d)(?<!^\d\d)\.(?=\s)|\bthen\b|,\s*and\b|\band\s+then\b|,\s*(?:followed\s+by|before|after)\b"
                               r"|(?:\band|,)\s+(?=(?:" + alternation(coordinated_verbs()) + r")\b)"
                               r"|(?<=[a-z0-9)%])\s+(?=(?-i:(?:" + alternation(run_on_verbs(), capitalised=True) + r"))\b)", re.I)


def _held_before_read_clauses(text: str, sentence: Span, where: Span, unread: Mapping[Span, list[str]]) -> bool:
    """Whether the hold at `where` lies in a part of its sentence no operation was read from, with more
    of the sentence after that part ("let the beads settle for 5 min and then remove the supernatant"):
    the operations read come (at least partly) after the hold, so a wait after them is out of order."""
    body = text[sentence[0]:sentence[1]]
    for part in (t for k, v in unread.items() if k[0] < sentence[1] and sentence[0] < k[1] for t in v):
        at = body.find(part)
        if at < 0 or not sentence[0] + at <= where[0] < where[1] <= sentence[0] + at + len(part):
            continue
        return bool(re.search(r"\w", body[at + len(part):]))
    return False


def add_stated_holds(y0: IntermediateParse, text: str, unread: Mapping[Span, list[str]] | None = None) -> IntermediateParse:
    """Y0 with a `wait_time` condition after the last subtask of each sentence that states a hold the
    program does not carry (see above); the wait's values have the spans of the sentence's duration
    and temperature, and its source is the sentence. `unread` (sentence -> parts no operation was read
    from) tells a hold written before the operations read."""
    claimed = _claimed_spans(y0.blocks)
    last: dict[Span, tuple[int, int]] = {}  # sentence -> (block, subtask index) of its last subtask
    first_value: dict[Span, int] = {}  # sentence -> where the first value its items read from it is written
    for b, block in enumerate(y0.blocks):
        for k, sub in enumerate(block.subtasks):
            for it in sub.items or ():
                if it.body.get("action") == "repeat":
                    continue
                for span in it.source:
                    last[span] = (b, k)
                    starts = [v.span[0] for v in it.values.values() if v.origin is Origin.TEXT and v.span is not None
                              and span[0] <= v.span[0] and v.span[1] <= span[1] and v.span != span]
                    if starts:
                        first_value[span] = min(first_value.get(span, starts[0]), *starts)
    holds: dict[tuple[int, int], Item] = {}
    for sentence, where in sorted(last.items(), key=lambda x: x[0]):
        if where in holds:
            continue
        # a hold written before every value the sentence's items read ("fix for 15 min, followed by three
        # washes of 5 min") comes before their operations: a wait after them would be out of order
        at = first_value.get(sentence)
        if at is not None:  # the clause that value is written in starts after the last clause cut before it
            at = max((m.end() for m in _ITEMS_CLAUSE_CUT.finditer(text, sentence[0], at)), default=sentence[0])
        found = _hold_quantities(text, sentence, claimed, not_before=at)
        if found is not None and unread is not None and _held_before_read_clauses(text, sentence, found[0][1], unread):
            continue
        if found is None:
            continue
        (q, span), temp = found
        body: dict[str, Any] = {"type": "wait_time", "time": _spelled(q, "duration")}
        values = {"time": ValueOrigin.text(*span)}
        if temp is not None:
            body["temp"] = _spelled(temp[0], "temperature")
            values["temp"] = ValueOrigin.text(*temp[1])
        if not _valid(body):
            continue
        holds[where] = Item(body=body, source=(sentence,), values=values)
        claimed.extend(v.span for v in values.values() if v.span is not None)
    if not holds:
        return y0
    blocks: list[IRBlock] = []
    carry: Item | None = None  # a wait that falls after the last subtask of a block: the next block's condition
    for b, block in enumerate(y0.blocks):
        if carry is not None:
            mons = block.monitor_items or ()
            if not any(m.body.get("type") == "wait_time" for m in mons):
                mons = (carry, *mons)
                block = replace(block, monitor_items=mons, monitor=monitor_sentence([m.body for m in mons]) or block.monitor)
            carry = None
        start = 0
        head = block
        for k in range(len(block.subtasks)):
            item = holds.get((b, k))
            if item is None:
                continue
            if k == len(block.subtasks) - 1:
                carry = item
                break
            blocks.append(replace(head, subtasks=block.subtasks[start:k + 1]))
            start = k + 1
            head = IRBlock(monitor=monitor_sentence([item.body]), subtasks=(), monitor_items=(item,))
        blocks.append(replace(head, subtasks=block.subtasks[start:]))
    if carry is not None:
        blocks.append(IRBlock(monitor=monitor_sentence([carry.body]), subtasks=(), monitor_items=(carry,)))
    return replace(y0, blocks=tuple(blocks))


# ------------------------------------------------------------------------------- ActSchema
def assemble(y1: IntermediateParse, conventions: str) -> tuple[dict[str, Any], list[dict[str, Any]], list[str], list[dict[str, Any]]]:
    """(program, trace, warnings, dropped) for Y1.

    The program entries of a subtask are its items. Where Y1's text maps to the same primitives as
    the items (the usual case) the entries are written as the mapper writes that text in its Y1
    context (so the refined parse reads as before; the values keep the items' origins where they are
    equal, and the audit checks the rest); where they differ (an item was refused, or the text was
    edited by hand) the items win; a subtask with no items (hand-written) is mapped from its text.
    The final audit runs over the result."""
    from protoact.pipeline.rules.mapper import ir_to_program_shared

    warnings: list[str] = []
    items: list[dict[str, list[Item]]] = []
    if all(block.monitor_items is not None and all(sub.items is not None for sub in block.subtasks) for block in y1.blocks):
        # every line carries the items it was written from (the parser's lines, and the refiner's lines
        # that it built from items): the items are the program, and the English is not read again
        items = [{"monitor": list(block.monitor_items or ()), "subtasks": [i for sub in block.subtasks for i in sub.items or ()]}
                 for block in y1.blocks]
        return _finish(items, conventions, warnings)
    prog, _w, stats = ir_to_program_shared(y1)
    for b, block in enumerate(y1.blocks):
        stage = prog["stages"][b]
        mons = _merge(block.monitor_items, stage["monitor"])
        acts: list[Item] = []
        for sub in block.subtasks:
            text_bodies = [a for a, n in zip(stage["subtasks"], stats["owners"][b], strict=True) if n == sub.number]
            acts.extend(_merge(sub.items, text_bodies))
        items.append({"monitor": mons, "subtasks": acts})
    return _finish(items, conventions, warnings)


def _finish(items: list[dict[str, list[Item]]], conventions: str, warnings: list[str]
            ) -> tuple[dict[str, Any], list[dict[str, Any]], list[str], list[dict[str, Any]]]:
    audit(items, conventions, warnings)
    dropped = _drop_invalid(items, warnings)
    stages = [{"monitor": [dict(i.body) for i in st["monitor"]], "subtasks": [dict(i.body) for i in st["subtasks"]]} for st in items]
    trace = [trace_entry(f"/stages/{s}/{field_}/{i}", item)
             for s, st in enumerate(items) for field_ in ("monitor", "subtasks") for i, item in enumerate(st[field_])]
    return {"stages": stages}, trace, warnings, dropped


def _label(body: Mapping[str, Any]) -> str:
    return str(body.get("action") or ("monitor:" + str(body.get("type"))))


def _merge(recorded: tuple[Item, ...] | None, text_bodies: list[dict[str, Any]]) -> list[Item]:
    if recorded is None:
        return [Item(body=dict(a)) for a in text_bodies]
    if [_label(i.body) for i in recorded] != [_label(a) for a in text_bodies]:
        return list(recorded)
    out = []
    for item, body in zip(recorded, text_bodies, strict=True):
        body = _keep_unnamed(item, dict(body))
        values = {k: v for k, v in item.values.items() if k in body and _same_name(str(body[k]), str(item.body.get(k)))}
        # a setting the item carries from its sentence that Y1's phrasing does not spell (attach_stated_values)
        extra = {k: v for k, v in item.body.items() if k not in body and k in item.values and item.values[k].origin is Origin.TEXT}
        values.update({k: item.values[k] for k in extra})
        out.append(Item(body={**body, **extra}, source=item.source, values=values, added_by=item.added_by))
    return out


def _same_name(a: str, b: str) -> bool:
    """Equal, or the same thing written with or without a qualifier ("new centrifuge tube")."""
    if a == b:
        return True
    wa, wb = a.lower().split(), b.lower().split()
    return bool(wa) and bool(wb) and wa[-1] == wb[-1] and (set(wa) <= set(wb) or set(wb) <= set(wa)) and not any(c.isdigit() for c in a + b)


def _worded_values(item: Item) -> set[str]:
    return {v for v in map(str, item.body.values()) if any(p.fullmatch(v) for p in _WORDED.values())}


def _keep_unnamed(item: Item, body: dict[str, Any]) -> dict[str, Any]:
    """The Y1 text still reads the names the item replaced (conventions off: see `_unnamed`): the
    item's unnamed roles, its shortened resource list and its left-out optional names stand."""
    for key, value in item.body.items():
        if key not in body or str(body[key]) == str(value):
            continue
        if str(value).startswith("unnamed ") or str(value) in _worded_values(item) or (key == "prepare" and set(str(value).split(", ")) < set(str(body[key]).split(", "))):
            body[key] = value
    for key in [k for k in body if k not in item.body and k not in ("action", "type") and _kind_of(body, k)[0] == "text"]:
        del body[key]
    return body


def _program(items: list[dict[str, list[Item]]]) -> dict[str, Any]:
    return {"stages": [{"monitor": [dict(i.body) for i in st["monitor"]], "subtasks": [dict(i.body) for i in st["subtasks"]]}
                       for st in items]}


def _drop_invalid(items: list[dict[str, list[Item]]], warnings: list[str]) -> list[dict[str, Any]]:
    """Items the action space rejects are removed with a record (never silently), until valid."""
    dropped: list[dict[str, Any]] = []
    for _round in range(5):
        bad: dict[tuple[int, str, int], str] = {}
        for v in validate_program(_program(items)):
            parts = v.pointer.strip("/").split("/")
            if len(parts) >= 4 and parts[0] == "stages":
                bad.setdefault((int(parts[1]), parts[2], int(parts[3])), v.message)
        if not bad:
            break
        for (s, field_, i), reason in list(bad.items()):
            # an aspirate and the dispense after it are one pipetting step: neither runs alone
            subs = items[s]["subtasks"] if field_ == "subtasks" else []
            action = subs[i].body.get("action") if i < len(subs) else None
            partner = i + 1 if action == "aspirate" else i - 1 if action == "dispense" else None
            if partner is not None and 0 <= partner < len(subs) and subs[partner].source == subs[i].source \
                    and subs[partner].body.get("action") == ("dispense" if action == "aspirate" else "aspirate"):
                bad.setdefault((s, field_, partner), f"its {action} was not emitted ({reason})")
        for (s, field_, i), reason in bad.items():
            item = items[s][field_][i]
            warnings.append(f"item not emitted (invalid): {reason}")
            dropped.append({"source": [list(x) for x in item.source], "reason": f"not emitted: {reason}"})
        for s, st in enumerate(items):
            for field_ in ("monitor", "subtasks"):
                st[field_] = [it for i, it in enumerate(st[field_]) if (s, field_, i) not in bad]
    while len(items) > 1 and not items[-1]["monitor"] and not items[-1]["subtasks"]:
        items.pop()
    if not items:
        items.append({"monitor": [], "subtasks": []})
    return dropped


def audit(items: list[dict[str, list[Item]]], conventions: str, warnings: list[str]) -> None:
    """Every measured value has an origin. With `none`, a value without one is made symbolic or
    removed and warned (an item that then lacks a required value is dropped by `_drop_invalid`,
    recorded); with a convention set it is kept and warned."""
    for st in items:
        for field_ in ("monitor", "subtasks"):
            for i, item in enumerate(st[field_]):
                body = dict(item.body)
                values = dict(item.values)
                for key in item.unaccounted_values():
                    kind, _required = _kind_of(item.body, key)
                    if kind not in MEASURED:
                        continue
                    where = f"{_primitive(item.body)}.{key}={item.body[key]!r}"
                    c = conv.explaining(_primitive(item.body), key, str(item.body[key]), conventions, same_value)
                    if c is not None:
                        values[key] = ValueOrigin.by_convention(c.name)
                    elif conventions == "none":
                        if kind in _SYMBOLIC:
                            body[key] = _SYMBOLIC[kind]
                            if item.source:  # the sentence that asks for the unstated amount
                                values[key] = ValueOrigin.text(*item.source[0])
                        else:
                            del body[key]
                        warnings.append(f"value with no origin removed: {where}")
                    else:
                        warnings.append(f"value with no origin in the text, a note or a named convention: {where}")
                if body != dict(item.body) or values != dict(item.values):
                    st[field_][i] = Item(body=body, source=item.source, values=values, added_by=item.added_by)


# ------------------------------------------------------------------------------- sentences
_HEADING_END = re.compile(r":\s*$")
# ("tip" only as a label, "Tip: ...": "tip off the supernatant" is a step)
_NOTE = re.compile(r"^\W*(?:notes?|caution|warning|tips?(?=\s*[:\-–—])|important|critical|attention|pause point|troubleshooting|hint|"
                   r"safety|n\.?b\.?)\b", re.I)
_OPTIONAL = re.compile(r"\b(?:alternative(?:ly)?|optional(?:ly)?|if (?:desired|needed|necessary|required|preferred)|"
                       r"or instead|you (?:may|can|could)|can also be|may also be|may be (?:used|substituted))\b", re.I)
# "an inhibitor cocktail can be added before use", "samples may be stored at -20 °C": what may be done,
# not what the step does. Only in a sentence that opens with no instruction, outside its brackets
# ("Incubate 4 h (incubation can be extended)" is the incubation)
_MAY_BE_DONE = re.compile(r"^\W*(?:[A-Z][\w ]{0,30}:\s*)?(?:[^\s,;:]+\s+){0,8}?(?<!\bthat\s)(?<!\bwhich\s)(?:can|could|may|might)\s+"
                          r"(?:(?:also|now|then|still|\w+ly)\s+){0,2}be\s+(?:[a-z]+ed|kept|held|frozen|made|done|left|run|spun|taken)\b(?!\s*:)", re.I)  # ("can be done as follows: ..." leads steps)
_IN_BRACKETS = re.compile(r"\([^()]*\)")


def _may_be_done(sentence: str) -> bool:
    body = _IN_BRACKETS.sub(" ", sentence)
    if not _MAY_BE_DONE.search(body):
        return False
    first = re.match(r"^\W*(?:\d+[.)]\s*)?([A-Za-z]+)", body)
    return not (first and is_known_verb(first.group(1).lower()))
# "Do not vortex.", "Never let the pellet dry.", "Avoid repeated freezing": what the robot must not do
# is no step to run (planning its verb would do the forbidden thing)
_PROHIBITION = re.compile(r"^\W*(?:do\s+not|don'?t|never|avoid|must\s+not|should\s+not|cannot|can't)\b", re.I)
_TABLE_RULE = re.compile(r"^\s*\|?[\s:|+-]+\|?\s*$")
_RATIONALE = re.compile(r"^\W*(?:this|these|it|because|since|the (?:purpose|aim|goal)|in order)\b", re.I)
_VERBISH = re.compile(r"\b(?:add|remove|aspirate|discard|transfer|centrifuge|spin(?![-\s]?columns?\b)|wash|rinse|incubate|culture|seed|plate|"
                      r"resuspend|pipet|mix|place|put|take|count|dilute|filter|cut|mince|digest|store|freeze|thaw|"
                      r"measure|read|observe|check|collect|harvest|repeat|leave|keep|shake|swirl|vortex|invert|load|"
                      r"run|stain|fix|dry|heat|cool|weigh|dissolve|prepare|label|record|image|split|passage|neutrali[sz]e)\w*\b",
                      re.I)  # ("Spin-column miniprep" is a title's name, not a spin)


def non_procedural_reason(line: str) -> str | None:
    """Why a sentence is no instruction (title, heading, list, note, option, table layout), or None."""
    t = line.strip()
    if _TABLE_RULE.match(t) and "-" in t:
        return "table layout line"
    if t.startswith("#"):
        return "title or heading"
    if _NOTE.match(t):
        return "note or warning (no instruction)"
    if _PROHIBITION.match(t.lstrip("0123456789.) -*•")):
        return "prohibition (what not to do: no step to run)"
    if _OPTIONAL.search(t) or _may_be_done(t):
        return "optional or alternative branch (not part of the main procedure)"
    if _HEADING_END.search(t) and len(t.split()) <= 8:
        return "title or heading"
    if _RATIONALE.match(t) and not _VERBISH.match(t.lstrip("0123456789.) -*•")):
        return "rationale or description (no instruction)"
    return None


_LIST_HEADING = re.compile(r"^\W*(?:materials?|reagents?|equipment|ingredients|supplies|solutions?|buffers?|consumables|"
                           r"instruments?|you will need|required materials|materials and reagents|recipes?)\b[^.]{0,40}:?\s*$", re.I)


_LIST_LINE = re.compile(r"^\W*(?:materials?|reagents?|equipment|ingredients|supplies|consumables|instruments?|you will need|"
                        r"required materials|materials and reagents)\s*[:：]\s*\S", re.I)


def list_units(text: str) -> list[Span]:
    """The lines of a materials / reagents / equipment list: the lines after such a heading up to the
    next blank line (they name what is needed; they are no instructions)."""
    out: list[Span] = []
    pos = 0
    inside = False
    for line in text.splitlines(keepends=True):
        body = line.strip()
        if not body:
            inside = False
        elif _LIST_HEADING.match(body):
            inside = True
        elif _LIST_LINE.match(body):  # "Materials: buffer A, buffer B, wash buffer" on one line
            out.append((pos, pos + len(line.rstrip("\r\n"))))
        elif inside:
            out.append((pos, pos + len(line.rstrip("\r\n"))))
        pos += len(line)
    return out


# rule heading_line: a short line with no sentence punctuation, no quantity and no verb to open it ("B. Seeding",
# "Cell counting and seeding into 6-well plates", "2.3 RNA extraction") names a part of the protocol; its
# nouns ("seeding", "counting") are no instruction. A line that opens with a verb ("spin down", "pour off
# sup") is a bench note and is read.
_SECTION_LABEL = re.compile(r"^\s*(?:(?:part|section|step|stage)\s+)?(?:[A-Z]|[IVX]{1,4}|\d{1,2}(?:\.\d{1,2})*)[.):]\s+|^\s*#+\s*", re.I)


_NOMINAL = re.compile(r"[a-z]{3,}(?:ing|tion|sion|ment|ysis|ure|al)$")


def is_heading_line(line: str, first_line: bool = False) -> bool:
    """`first_line`: the text's first line (its title). Elsewhere a heading also needs a section label,
    title case, or a noun of an activity to open it ("Counting", "Fixation of ..."), so that a bench
    instruction whose verb the lexicon lacks ("Flash freeze in liquid nitrogen") is not taken for one."""
    stripped = line.strip()
    if re.match(r"[-*•–]\s", stripped):
        return False  # a bullet is an entry of a list of steps or materials, never its title
    t = _SECTION_LABEL.sub("", stripped, count=1)
    words = re.findall(r"[A-Za-z][\w'-]*", t)
    if not words or len(t.split()) > 8 or re.search(r"[.;:!?]\s*$|[;]", t) or find_quantities(t):
        return False
    first = words[0].lower()
    if (is_known_verb(first) and not first.endswith("ing")) or re.match(r"(?:then|and|next|finally|please)\b", first):
        return False
    long_words = [w for w in words if len(w) >= 4]
    title_case = bool(long_words) and sum(w[0].isupper() for w in long_words) * 3 >= len(long_words) * 2
    return first_line or t != stripped or title_case or bool(_NOMINAL.match(first))


def heading_lines(text: str) -> frozenset[Span]:
    """The spans of the lines that are headings (a text of one line is parsed as a step)."""
    from protoact.pipeline.rules.clauses import _line_spans

    lines = _line_spans(text)
    if len(lines) < 2:
        return frozenset()
    return frozenset(ln for k, ln in enumerate(lines) if is_heading_line(text[ln[0]:ln[1]], first_line=k == 0))


def is_aside(clause_source_text: str) -> bool:
    """A note, warning or optional branch: read as no instruction (its operations are not planned)."""
    t = clause_source_text.strip()
    t = re.sub(r"^\s*(?:step\s*)?(?:\(?\d{1,2}\)|\d{1,2}[.):]|[-*•–])\s*", "", t, flags=re.I)
    return bool(_NOTE.match(t) or _OPTIONAL.search(t) or _may_be_done(t) or _PROHIBITION.match(t))


def is_prohibition(clause_text: str) -> bool:
    """A clause that says what not to do ("..., do not vortex"): never planned."""
    return _PROHIBITION.match(clause_text) is not None


from protoact.pipeline.record import REFUSED  # noqa: E402  (reason prefix kept by link_sentences)


def sentence_units(text: str) -> list[Span]:
    from protoact.pipeline.rules.clauses import _line_spans, sentence_spans

    return [u for ln in _line_spans(text) for u in sentence_spans(text, ln)]


def sentence_records(text: str, clause_units: Mapping[Span, list[str]], op_units: Mapping[Span, list[str]],
                     initial_span: Span | None, itemised: IntermediateParse,
                     problems: list[tuple[tuple[Span, ...], str]],
                     unread_units: Mapping[Span, list[str]] | None = None,
                     headings: frozenset[Span] | None = None) -> list[dict[str, Any]]:
    """One record per sentence unit (see the module docstring); mapped ones get their program
    pointers at ActSchema (`link_sentences`)."""
    # a resource check names what a step needs; it is no step: a sentence whose only items are
    # resource checks was not mapped (its operation did not reach the program)
    item_spans = [s for b in itemised.blocks for it in (*(b.monitor_items or ()), *(i for sub in b.subtasks for i in sub.items or ()))
                  if it.body.get("type") != "resource_ready" for s in it.source]
    records = []
    lists = list_units(text)
    headings = heading_lines(text) if headings is None else headings
    touches_item = _overlap_test(item_spans)
    for unit in sentence_units(text):
        overlaps = touches_item(unit)
        body = text[unit[0]:unit[1]]
        problem = next((r for src, r in problems if _overlap(unit, list(src))), None)
        if problem:  # an item of this sentence was refused: the sentence is not understood (others may remain)
            records.append(SentenceRecord(unit, SentenceStatus.NOT_UNDERSTOOD, reason=REFUSED + problem))
            continue
        if overlaps:
            unread = [t for k, v in (unread_units or {}).items() if _overlap(unit, [k]) for t in v]
            records.append(SentenceRecord(unit, SentenceStatus.MAPPED, unread=list(dict.fromkeys(unread)),
                                          reason=f"partly mapped: {len(unread)} part(s) not read into a primitive" if unread else None))
            continue
        why = ("title or heading" if unit in headings else non_procedural_reason(body)) \
            or ("material or reagent list entry" if _overlap(unit, lists) else None)
        if why:
            records.append(SentenceRecord(unit, SentenceStatus.NOT_PROCEDURAL, reason=why))
            continue
        if initial_span and _overlap(unit, [initial_span]):
            records.append(SentenceRecord(unit, SentenceStatus.NOT_PROCEDURAL, reason="initial state or materials (no instruction)"))
            continue
        ops = next((v for k, v in op_units.items() if _overlap(unit, [k])), None)
        if ops:
            records.append(SentenceRecord(unit, SentenceStatus.NOT_UNDERSTOOD,
                                          reason=f"read as {', '.join(dict.fromkeys(ops))} but no program item came of it"))
            continue
        records.append(_unmapped(unit, body))
    return [r.to_dict() for r in records]


_MARK = re.compile(r"^\s*(?:step\s*)?(?:\(?\d{1,2}\)|\d{1,2}[.):]|\(?[a-z]\)|[-*•–])\s*", re.I)


_SEQUENCE_LEAD = re.compile(r"^(?:(?:then|next|now|finally|afterwards|subsequently|(?!\w*ply\b)\w+ly),?\s+)+(?=[a-z])", re.I)


# operation words no primitive covers at all ("prepare 0.5 M EDTA", "label the tubes", "weigh 50 mg",
# "stain with DAPI", "fix in PFA", "image the plate"): unsupported, not a reading that failed
_NO_PRIMITIVE = re.compile(r"(?:prepar|label|record|imag|weigh|stain|fix)\w*$", re.I)


# "DMSO is toxic to cells", "The pellet has a loose consistency": a statement about a thing, no instruction
_COPULAS = frozenset({"is", "are", "has", "have", "will", "can", "may", "might", "does", "do", "becomes", "become", "remains",
                      "contains", "gives", "yields"})


def _unmapped(unit: Span, body: str) -> SentenceRecord:
    """A sentence no operation was read from: a known operation word means it was not understood;
    an instruction-shaped sentence with another verb is an operation no primitive covers (named);
    anything else is no instruction."""
    t = _MARK.sub("", body).strip()
    if "|" in t or "\t" in t:
        known = _VERBISH.search(t)
        if not known and find_quantities(t):  # a row of amounts or settings is a step, even if none was read
            return SentenceRecord(unit, SentenceStatus.NOT_UNDERSTOOD, reason="table row stating quantities, but no "
                                  "operation was read from it")
        return SentenceRecord(unit, SentenceStatus.NOT_PROCEDURAL if not known else SentenceStatus.NOT_UNDERSTOOD,
                              reason="table row with no laboratory operation" if not known
                              else f"table row naming {known.group(0).lower()!r}, not read into a primitive")
    capitalised = t[:1].isupper()
    t = _SEQUENCE_LEAD.sub("", t) or t  # "Then pour ...", "Carefully decant ...": the operation is the word after
    words = t.split()
    known = _VERBISH.match(t)
    if known and _NO_PRIMITIVE.match(known.group(0)):
        return SentenceRecord(unit, SentenceStatus.UNSUPPORTED,
                              reason=f"no action primitive covers this operation ({known.group(0).lower()!r})")
    if known:
        return SentenceRecord(unit, SentenceStatus.NOT_UNDERSTOOD,
                              reason=f"the operation {known.group(0).lower()!r} was not read into a primitive (unclear object or form)")
    if len(words) >= 3 and capitalised and words[0].isalpha() and words[0].lower() not in _STOP \
            and words[1].lower() not in _COPULAS \
            and not find_quantities(words[0]) and (t.endswith((".", "!", ";")) or len(words) >= 6):
        return SentenceRecord(unit, SentenceStatus.UNSUPPORTED,
                              reason=f"no action primitive covers this operation ({words[0].lower()!r})")
    if (done := _DONE_PASSIVE.match(t)) and done.group("part").lower() not in _NOT_DONE_HERE:
        # a methods-style account of what was done ("a 1:4 split was made into new flasks"): an operation,
        # never a description to pass over
        return SentenceRecord(unit, SentenceStatus.UNSUPPORTED,
                              reason=f"an operation told in the passive ({done.group('part').lower()!r}) that no rule read "
                                     "into a primitive")
    return SentenceRecord(unit, SentenceStatus.NOT_PROCEDURAL, reason="no instruction (title, heading, list entry or description)")


# "<subject> was / were / is / are [adverb] <participle>": a report or a methods text tells what is done
_DONE_PASSIVE = re.compile(r"^(?:[^\s,;]*[^\s,;:]\s+){1,12}?(?:was|were|is|are)\s+(?:then\s+|\w+ly\s+)?(?P<part>[a-z]+(?:ed|en)|made|done|"
                           r"kept|set|put|cut|spun|left|run|held|split|brought|grown|frozen|thrown|read|spread|shaken|"
                           r"taken|drawn|withdrawn)\b(?!\s+(?:from|by)\s+[A-Z])", re.I)
# participles that describe where things came from or how they are, not what is done here
_NOT_DONE_HERE = frozenset({"purchased", "obtained", "supplied", "provided", "bought", "derived", "described", "reported",
                            "based", "designed", "used", "required", "needed", "observed", "seen", "found", "shown",
                            "noted", "detected", "given", "chosen", "selected", "expected", "known", "published",
                            "developed", "adapted", "modified", "approved", "isolated", "generated", "established",
                            "tested", "validated", "determined", "calculated", "estimated", "measured", "recorded",
                            "recommended", "suggested", "advised", "preferred", "intended", "included", "composed",
                            "located", "named", "called", "defined"})


def _overlap(unit: Span, spans: list[Span] | list[tuple[int, int]]) -> bool:
    return any(a < unit[1] and b > unit[0] for a, b in spans)


def _overlap_test(spans: list[Span]) -> Callable[[Span], bool]:
    """`lambda unit: _overlap(unit, spans)` for many units: the spans sorted by start with the running
    maximum of their ends, so that each unit is one bisection (some span starting before the unit ends
    must end after it starts)."""
    ordered = sorted((a, b) for a, b in spans)
    starts = [a for a, _b in ordered]
    reach: list[int] = []
    for _a, b in ordered:
        reach.append(b if not reach or b > reach[-1] else reach[-1])

    def test(unit: Span) -> bool:
        k = bisect_left(starts, unit[1])
        return k > 0 and reach[k - 1] > unit[0]

    return test


def value_problems(text: str, trace: list[dict[str, Any]], program: dict[str, Any]) -> list[str]:
    """Text origins whose span does not contain the value (must be empty); for tests and benchmarks."""
    out = []
    for entry in trace:
        parts = entry["path"].strip("/").split("/")
        body = program["stages"][int(parts[1])][parts[2]][int(parts[3])]
        for key, origin in entry["values"].items():
            if origin["origin"] != Origin.TEXT:
                continue
            a, b = origin["span"]
            kind, _ = _kind_of(body, key)
            piece = text[a:b]
            written = str(body[key])
            worded = written[:1].isalpha() and written.lower() in piece.lower()
            if kind in MEASURED and written not in _SYMBOLIC.values() and not worded \
                    and not any(same_quantity(q, written) for q in find_quantities(piece)):
                out.append(f"{entry['path']}.{key}={written!r} not in {piece!r}")
    return out
