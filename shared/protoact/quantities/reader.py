"""Finding quantities in protocol text: one reader for every number the parser uses.

`find_quantities(text)` returns every quantity with its character span (end exclusive) in the text
as given, its kind, value (or range, or symbolic value), canonical unit and qualifiers; nothing is
guessed: an ambiguous reading says so (`ambiguous`) instead of choosing silently.
`Quantity.canonical()` writes the value the way the action space spells it ("2mL", "800g",
"1000r/min", "37℃", "1×10^6 cell/mL"); `None` when the action space has no spelling for it
(a range of cell densities, a symbolic temperature).
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass, replace
from functools import lru_cache

from protoact.quantities.lexicon import (
    CONCENTRATION_DENOMINATORS,
    CONCENTRATION_NUMERATORS,
    CONTAINER_NOUNS,
    PER_ITEMS,
    SYMBOLIC,
    UNITS,
    Kind,
    UnitSpelling,
)
from protoact.quantities.numbers import MINUS, WORD_NUMBERS, Number, format_number, read_number

Span = tuple[int, int]


@dataclass(frozen=True)
class Quantity:
    kind: Kind
    value: float | None  # None for a symbolic value ("overnight", "room temperature")
    unit: str  # canonical unit symbol ("mL", "g", "r/min", "℃", "cell/mL", "times")
    span: Span
    text: str
    high: float | None = None  # upper end of a range ("5-10 min")
    approx: bool = False  # "~5 min", "about 5 min"
    bound: str | None = None  # "<", ">", "<=", ">=" ("at least 5 min")
    tolerance: float | None = None  # "37 ± 1 °C"
    per: str | None = None  # "100 µL/well" -> "well"; "each"
    symbolic: str | None = None
    exponent: int | None = None  # written as mantissa × 10^exponent
    attributive: bool = False  # the size of a container ("a 15 mL tube"), not an amount
    ambiguous: str | None = None  # why this reading may be wrong ("1.500 rpm": decimal or thousands?)
    additional: bool = False  # a count of repetitions after the first ("2 more times", "once more")
    # one of two amounts offered as alternatives ("20 or 40 µL", "5 min or 10 min"): the text settles neither
    alternative: bool = False

    @property
    def is_range(self) -> bool:
        return self.high is not None

    def canonical(self) -> str | None:
        """The action-space spelling, or None when it has none (ranges of other kinds than durations,
        volumes, temperatures, forces and speeds; symbols)."""
        if self.value is None:
            return None
        if self.high is not None and self.kind in (Kind.DENSITY, Kind.CELL_COUNT, Kind.COUNT):
            return None  # no action-space spelling for a range of these (one end is not the value)
        if self.kind is Kind.DENSITY:
            return f"{_scientific(self.value, self.exponent)} {self.unit}"
        if self.kind is Kind.CELL_COUNT:
            return f"{_scientific(self.value, self.exponent)} cells"
        if self.kind is Kind.COUNT:
            return format_number(self.value)
        number = format_number(self.value)
        if self.high is not None:
            if self.kind not in _RANGE_KINDS:
                return None
            number = f"{number}-{format_number(self.high)}"
        if self.unit in ("month", "year"):
            return None  # no action-space spelling; a day count would state a precision the text lacks
        if self.unit in _CANONICAL_AS:  # the action space has no weeks or Fahrenheit
            if self.high is not None:
                return None
            unit = _CANONICAL_AS[self.unit]
            return f"{format_number(round(self.to(unit), 1))}{unit}"
        if self.kind is Kind.MESH:
            return f"{number}-mesh"
        if self.kind is Kind.RATIO:
            return f"1:{format_number(self.value)}"
        if self.kind is Kind.PH:
            return f"pH {number}"
        if self.kind is Kind.TIMEPOINT:
            return f"day {number}"
        if self.kind is Kind.RELATIVE_VOLUME:
            return None
        return f"{number}{self.unit}"

    def to(self, unit: str) -> float:
        """The value in another unit of the same dimension (pint does the conversion)."""
        from protoact.quantities.convert import convert

        if self.value is None:
            raise ValueError(f"{self.text!r} has no numeric value")
        return convert(self.value, self.unit, unit)


_CANONICAL_AS = {"wk": "d", "°F": "℃"}
# kinds whose ranges the action space spells ("5-10min", "1-2mL", "55-60℃", "300-400g", "1200-1500r/min")
_RANGE_KINDS = frozenset({Kind.DURATION, Kind.VOLUME, Kind.TEMPERATURE, Kind.FORCE, Kind.SPEED})


def _scientific(value: float, exponent: int | None) -> str:
    if exponent is None:
        if value < 1000:
            return format_number(value)
        exponent = len(str(int(value))) - 1
    mantissa = value / 10 ** exponent
    return f"{format_number(round(mantissa, 6))}×10^{exponent}"


# ------------------------------------------------------------------------------ the unit matcher

# a unit ends at a non-letter; "100 µlof buffer" (a lost space before "of") still ends the unit
_UNIT_END = r"(?:(?![A-Za-zµμ²³])|(?=of\b)|(?<=[a-z]{3})(?=[A-Z][a-z]))"


_ANY_SPACE = "[ \u00a0\u2009\u202f]"
_OTHER_SPACES = re.compile("[\u00a0\u2009\u202f]")


@lru_cache(maxsize=1)
def _unit_table() -> tuple[re.Pattern[str], dict[str, UnitSpelling]]:
    by_spelling: dict[str, UnitSpelling] = {}
    for unit in UNITS:
        for sp in unit.spellings:
            by_spelling.setdefault(sp, unit)
    alternatives = sorted(by_spelling, key=len, reverse=True)
    # a space in a spelling is any space a text may hold there ("3000\u00a0×\u00a0g" copied from a web page)
    pattern = re.compile("(?:" + "|".join(re.escape(a).replace(r"\ ", _ANY_SPACE) for a in alternatives) + ")" + _UNIT_END)
    return pattern, by_spelling


_BETWEEN = re.compile(r"\bbetween\s+$", re.I)
_BETWEEN_AND = re.compile(r"\s*(?:and|&)\s+")
# between a number and its unit: a space, a hyphen ("5-min"), an open-ended "+" ("3-6+ hours") or a
# word that counts on from before ("1 additional minute", "2 more mL")
_GAP = re.compile(r"\*?\+?[ \t\u00a0\u2009\u202f]?-?[ \t\u00a0\u2009\u202f]?(?:(?:more|additional|extra|further)\s+)?")
_UNIT_RANGE_SEP = re.compile(r"\s*(?:-|‐|‑|–|—|~|∼|to)\s*")
_TOLERANCE = re.compile(r"\s*(?:±|\+/-|\+-)\s*")
_APPROX_BEFORE = re.compile(r"(?:~|≈|∼|\b(?:approx\.?|approximately|about|around|ca\.|circa|roughly|nearly|"
                            r"almost|some))\s*$", re.I)
_BOUND_BEFORE = re.compile(r"(?:(?P<sym><=|>=|≤|≥|<|>)|\b(?P<word>up to|at least|at most|no more than|not more than|"
                           r"no longer than|not longer than|not exceeding|no shorter than|"
                           r"less than|more than|no less than|not less than|under|over|a maximum of|a minimum of|"
                           r"maximum|minimum|max\.?|below|above))\s*$", re.I)
_BOUND_WORDS = {"up to": "<=", "at most": "<=", "no more than": "<=", "not more than": "<=", "less than": "<",
                "no longer than": "<=", "not longer than": "<=", "not exceeding": "<=", "no shorter than": ">=",
                "under": "<", "below": "<", "a maximum of": "<=", "maximum": "<=", "max": "<=", "max.": "<=",
                "at least": ">=", "no less than": ">=", "not less than": ">=", "more than": ">", "over": ">",
                "above": ">", "a minimum of": ">=", "minimum": ">="}
_PER = re.compile(r"\s*(?:/|per\s+|each\s+|a\s+|an\s+)(?P<item>" + "|".join(re.escape(p) for p in
                                                                     sorted(PER_ITEMS, key=len, reverse=True))
                  + r")\b")
_EACH = re.compile(r"\s+each\b")
_CELLS = re.compile(r"\s?(?:viable\s+|live\s+|total\s+)?cells?\b(?P<per>\s*(?:/|per\s+|in\s+(?:a|each|1)\s+|·|\s)"
                    r"\s*(?P<item>mL|ml|well|cm²|cm2|dish|flask|μL|µL|cm\^2)(?:\s?-1|⁻¹)?\b)?")
_CONC_DENOM = re.compile(r"\s*(?:/|per\s+|\s)(?P<den>" + "|".join(re.escape(d) for d in
                                                                  sorted(CONCENTRATION_DENOMINATORS, key=len,
                                                                         reverse=True)) + r")(?:\s?-1|⁻¹)?" + _UNIT_END)
_NUMERATOR = re.compile("(?P<num>" + "|".join(re.escape(n) for n in sorted(CONCENTRATION_NUMERATORS, key=len,
                                                                           reverse=True)) + ")(?=\\s*(?:/|per\\s))")
_FOLD = re.compile(r"\s?[xX×](?=\s+(?:[A-Z][A-Za-z0-9]|buffer|solution|stock|strength|concentrat)|[A-Z]{2})")
_COUNT_AFTER = re.compile(r"\s*(?P<more>(?:more|additional|extra|further)\s+(?=times\b|washes\b|rinses\b|rounds\b|cycles\b))?(?:[xX×](?![A-Za-z0-9])|times\b|washes\b|rinses\b|rounds\b|cycles\b|passes\b|"
                          r"repetitions\b|changes\b)")
_CENTRIFUGE_CONTEXT = re.compile(r"centrifug|\bspin|\bspun\b|pellet|\brcf\b|rotor|microfuge|\bsediment", re.I)
_ANGLE_CONTEXT = re.compile(r"\b(?:angle|tilt|tilted|rotate|rotated|rotation|turn|turned|flip|flipped|degree angle|inclined)\b", re.I)
_PRIME_CONTEXT = re.compile(r"\s?(?:end|ends|UTR|overhang|primer|cap|flank|phosph|hydroxyl|terminus|-)", re.I)


def find_quantities(text: str) -> list[Quantity]:
    """Every quantity in `text`, in order, non-overlapping."""
    return list(_quantities_of(text))


@lru_cache(maxsize=8192)
def _quantities_of(text: str) -> tuple[Quantity, ...]:
    # The parser asks about the same clause for each kind of value in turn; Quantity is immutable.
    return tuple(_read_quantities(text))


def _read_quantities(text: str) -> list[Quantity]:
    # a soft hyphen ("40\xad°C", left by a word processor) is invisible: read it as a space, so offsets hold
    text = text.replace("\xad", " ")
    found: list[Quantity] = []
    for q in _scan_numbers(text):
        found.append(q)
    found.extend(_scan_words(text))
    found.extend(_scan_symbolic(text))
    found.extend(_scan_prefixed(text))
    found.sort(key=lambda q: (q.span[0], -(q.span[1] - q.span[0])))
    kept: list[Quantity] = []
    for q in found:
        if kept and q.span[0] < kept[-1].span[1]:
            continue
        kept.append(q)
    for k in range(len(kept) - 1):
        a, b = kept[k], kept[k + 1]
        if a.kind is b.kind and a.symbolic is None and b.symbolic is None and _OR_BETWEEN.fullmatch(text, a.span[1], b.span[0]):
            kept[k], kept[k + 1] = replace(a, alternative=True), replace(b, alternative=True)
    return kept


_OR_BETWEEN = re.compile(r"\s*,?\s*or\s+", re.I)


def find(text: str, kinds: Iterable[Kind]) -> list[Quantity]:
    wanted = set(kinds)
    return [q for q in find_quantities(text) if q.kind in wanted]


def first(text: str, kind: Kind, *, amounts_only: bool = True) -> Quantity | None:
    """The first quantity of `kind` (container sizes skipped unless `amounts_only` is False)."""
    for q in find_quantities(text):
        if q.kind is kind and not (amounts_only and q.attributive):
            return q
    return None


_COMMA_AFTER_WORD = re.compile(r"(?<=[A-Za-z%℃)]),(?=\d)")
_NUMBER_START = re.compile(r"(?<![A-Za-z0-9_.,/^])(?:\d|\.\d|[½¼¾⅓⅔])")
# A number glued to the word before it, as table cells flattened into one line leave it
# ("Extension72°C30 seconds"): read only when a unit follows and the word is a word (4+ letters
# ending in a lower-case one), not a name with digits ("A549", "HEK293", "T75").
_GLUED_START = re.compile(r"(?:[A-Za-z]{3}[a-z]|[°℃%]|°C|[a-z]C)(?=\d)")


# every start of a number (and every ratio, day and pH) needs a digit or a fraction sign: a text with none
# has none, and its whole-text scans are skipped (a sentence with no number is a third of those read)
_DIGIT_OR_FRACTION = re.compile(r"[\d½¼¾⅓⅔]")
_DIGIT = re.compile(r"\d")


def _scan_numbers(text: str) -> Iterable[Quantity]:
    if _DIGIT_OR_FRACTION.search(text) is None:
        return
    pos = 0
    glued = {m.end() for m in _GLUED_START.finditer(text)}
    after_comma = {m.end() for m in _COMMA_AFTER_WORD.finditer(text)}  # "10,000 rpm,20 min"
    starts = sorted({m.start() for m in _NUMBER_START.finditer(text)} | glued | after_comma)
    for start in starts:
        if start < pos:
            continue
        if start in glued and (start == 0 or not text[start - 1].isdigit()):
            q = _read_at(text, start)
            if q is not None and q.kind not in (Kind.COUNT,):
                pos = q.span[1]
                yield q
            continue
        if start > 0 and text[start - 1] in "-" and start > 1 and (text[start - 2].isalpha() or text[start - 2] == "-"):
            continue  # "T-75", "HEK-293": part of a name
        if text[start] == "0" and text[start + 1:start + 2].isdigit() and _after_a_number(text, start):
            continue  # "14, 000 g": the tail of a number cut at a separator, never a value of its own
        q = _read_at(text, start)
        if q is not None:
            pos = q.span[1]
            yield q


def _after_a_number(text: str, pos: int) -> bool:
    before = text[max(0, pos - 3):pos].rstrip(" \u00a0")
    return bool(before) and (before[-1].isdigit() or (before[-1] in ",." and len(before) > 1 and before[-2].isdigit()))


_THOUSANDS_SUFFIX = re.compile(r"\s?[kK](?=\s?(?:rpm|RPM|r/min|x\s?g|×\s?g|xg|g\b|RCF|rcf))")


def _read_at(text: str, start: int) -> Quantity | None:
    number = read_number(text, start)
    if number is None:
        return None
    negative = start > 0 and text[start - 1] in MINUS and (start == 1 or not text[start - 2].isalnum())
    k = _THOUSANDS_SUFFIX.match(text, number.end)
    if k:  # "14K RCF", "10k rpm"
        number = Number(number.value * 1000, number.start, k.end())
    end = number.end
    high: Number | None = None
    shared_end: int | None = None  # the end of a unit written once after a list ("15 or 50 mL")
    tolerance: float | None = None
    tol = _TOLERANCE.match(text, end)
    if tol:
        t = read_number(text, tol.end())
        if t is not None:
            tolerance, end = t.value, t.end
    unit_at, unit = _match_unit(text, end)
    between = _BETWEEN.search(text, max(0, start - 10), start) and _BETWEEN_AND.match(text, unit_at[1] if unit else end)
    if between:  # "between 5 and 10 µL": a range, not a list sharing one unit
        second = read_number(text, between.end())
        if second is not None:
            unit_at2, unit2 = _match_unit(text, second.end)
            if unit2 is not None and (unit is None or unit[0].kind is unit2[0].kind):
                high, unit_at, unit = second, unit_at2, unit2
    if unit is None:
        shared = _shared_unit(text, end)
        if shared is not None:
            (unit, shared_end), unit_at = shared, (end, end)
    if unit is None:
        sep = _UNIT_RANGE_SEP.match(text, end)
        if sep:
            second = read_number(text, sep.end())
            if second is not None and not _NAME_BEFORE.search(text, max(0, start - 12), start):
                unit_at2, unit2 = _match_unit(text, second.end)
                if unit2 is not None and second.exponent is not None and number.exponent is None:
                    # "1-2 × 10^5 cells": the exponent is shared; "1640 to 2×10^5" is no range
                    if second.mantissa is not None and number.value <= second.mantissa:
                        number = Number(number.value * 10.0 ** second.exponent, number.start, number.end,
                                        exponent=second.exponent, mantissa=number.value)
                    else:
                        unit2 = None
                if unit2 is not None:
                    high, unit_at, unit = second, unit_at2, unit2
    elif high is None:
        # "5 min - 10 min", "1 mL to 2 mL": the unit written on both ends
        sep = _UNIT_RANGE_SEP.match(text, unit_at[1])
        second = read_number(text, sep.end()) if sep else None
        if second is not None:
            unit_at2, unit2 = _match_unit(text, second.end)
            if unit2 is not None and unit2[0].kind is unit[0].kind:
                high, unit_at = second, unit_at2
    if unit is None:
        return _unitless(text, start, number, negative)
    spelling, written = unit
    kind, canonical = spelling.kind, spelling.canonical
    span_end = unit_at[1]
    ambiguous = None
    per = None
    exponent = number.exponent
    attributive = False

    if kind is Kind.MASS or written in ("U", "IU", "units"):
        den = _CONC_DENOM.match(text, span_end)
        if den and (text[span_end:den.start("den")].strip() in ("/", "per")):
            kind = Kind.CONCENTRATION
            canonical = f"{canonical}/{'mL' if den.group('den').lower() == 'ml' else den.group('den')}"
            span_end = den.end()
    if kind is Kind.VOLUME:
        den = _CONC_DENOM.match(text, span_end)
        if den and text[span_end:den.start("den")].strip() in ("/", "per"):
            # "100 mL/L serum", "5 µl per ml": a volume fraction, not an amount to move
            kind = Kind.CONCENTRATION
            canonical = f"{canonical}/{CANONICAL_DENOMINATORS.get(den.group('den'), den.group('den'))}"
            span_end = den.end()
        elif per_time := _PER_TIME.match(text, span_end):  # "2 mL/min": a flow rate, no amount
            kind, canonical = Kind.FLOW_RATE, f"{canonical}/{per_time.group('unit')}"
            span_end = per_time.end()
    if kind is Kind.MASS and written == "g":
        kind, ambiguous = _mass_or_force(text, start, span_end, number.value)
    if kind is Kind.TEMPERATURE:
        angle = _ANGLE_CONTEXT.search(_sentence_of(text, start))
        # "rotate at 4 degrees overnight": a rotator held at a temperature ("tilt at 45°" stays an angle)
        held = angle and angle.group(0).lower().startswith(("rotat", "turn")) and _AT_BEFORE.search(text[max(0, start - 4):start])
        if written in ("°", "º", "˚", "degrees", "degree", "deg") and angle and not held:
            return None
        if written == "C" and unit_at[0] > number.end + 1:
            return None  # "37 C" with more than one space is no unit
    if negative and kind is Kind.TEMPERATURE:
        start -= 1
    value = -number.value if negative and kind is Kind.TEMPERATURE else number.value
    if number.thousands_ambiguous and " " in text[start:number.end].replace("\u00a0", " "):
        ambiguous = f"read {text[start:number.end]!r} as one number (a space as thousands separator)"
    elif number.thousands_ambiguous and kind in (Kind.SPEED, Kind.FORCE):
        value = number.value * 1000  # "1.500 rpm": a rotor speed is never fractional to the thousandth
        ambiguous = f"read {text[start:number.end]!r} as a thousands group"
    elif number.thousands_ambiguous:
        ambiguous = f"{text[start:number.end]!r} may use a thousands dot"
    p = _PER.match(text, span_end)
    if p and kind in (Kind.VOLUME, Kind.MASS, Kind.CELL_COUNT):
        per, span_end = p.group("item"), p.end()
    elif _EACH.match(text, span_end) and kind in (Kind.VOLUME, Kind.MASS):
        per = "each"
    if kind in (Kind.VOLUME, Kind.LENGTH, Kind.AREA) and (_followed_by_container(text, span_end)
                                                         or (shared_end is not None and _followed_by_container(text, shared_end))
                                                         or (_ARTICLE_BEFORE.search(text, max(0, start - 12), start)
                                                             and _NAMED_CONTAINER_AFTER.match(text, span_end))):
        attributive = True  # "a 15 mL tube"; "15 or 50 mL tubes": the sizes of containers
    approx, bound = _qualifiers(text, start)
    return Quantity(kind=kind, value=value, unit=canonical, span=(start, span_end), text=text[start:span_end],
                    high=None if high is None else high.value, approx=approx, bound=bound, tolerance=tolerance,
                    per=per, exponent=exponent, attributive=attributive, ambiguous=ambiguous)


_AT_BEFORE = re.compile(r"(?:\bat|@)\s*$", re.I)
_TIMED_BEFORE = re.compile(r"centrifug|spin|incubat|\bfor\b|wait", re.I)
_OF_AFTER = re.compile(r"\s+of\b")
# the number of a product name ("RPMI 1640", "DMEM F12"): never the low end of a range
_NAME_BEFORE = re.compile(r"\b[A-Z][A-Z0-9]+[ \u00a0-]$")
CANONICAL_DENOMINATORS = {"ml": "mL", "µL": "μL", "µl": "μL", "μl": "μL", "uL": "μL", "ul": "μL", "l": "L"}
_PER_TIME = re.compile(r"\s*/\s*(?P<unit>min|h|s)(?:r|ec)?\b")
_LIST_SEP = re.compile(r"\s*(?:,\s*(?:or\s+|and\s+)?|or\s+|and\s+)")


def _shared_unit(text: str, pos: int) -> tuple[tuple[UnitSpelling, str], int] | None:
    """The unit written once after a list of numbers ("-20 or -80 °C", "on days 14 and 21"), and
    where that unit ends."""
    sep = _LIST_SEP.match(text, pos)
    while sep:
        nxt = sep.end()
        if nxt < len(text) and text[nxt] in MINUS:
            nxt += 1
        number = read_number(text, nxt)
        if number is None:
            return None
        unit_at, unit = _match_unit(text, number.end)
        if unit is not None:
            return (unit, unit_at[1]) if unit[0].kind in (Kind.TEMPERATURE, Kind.DURATION, Kind.VOLUME, Kind.SPEED,
                                                          Kind.FORCE, Kind.PERCENT) else None
        sep = _LIST_SEP.match(text, number.end)
    return None


def _match_unit(text: str, pos: int) -> tuple[Span, tuple[UnitSpelling, str] | None]:
    pattern, table = _unit_table()
    gap = _GAP.match(text, pos)
    at = gap.end() if gap else pos
    m = pattern.match(text, at)
    if m is None:
        num = _NUMERATOR.match(text, at)
        if num and num.group("num") in ("U", "IU", "units"):
            den = _CONC_DENOM.match(text, num.end())
            if den:
                unit = UnitSpelling(f"{num.group('num')}/{'mL' if den.group('den').lower() == 'ml' else den.group('den')}",
                                    Kind.CONCENTRATION, None, ())
                return (at, den.end()), (unit, unit.canonical)
        cells = _CELLS.match(text, pos)
        if cells:
            item = cells.group("item")
            if item:
                per = {"ml": "mL", "cm2": "cm²", "cm^2": "cm²", "µL": "μL"}.get(item.lower() if item.lower() == "ml"
                                                                              else item, item)
                unit = UnitSpelling(f"cell/{per}", Kind.DENSITY, None, ())
            else:
                unit = UnitSpelling("cells", Kind.CELL_COUNT, None, ())
            return (pos, cells.end()), (unit, unit.canonical)
        return (pos, pos), None
    written = _OTHER_SPACES.sub(" ", m.group(0))
    spelling = table[written]
    if m.end() < len(text) and text[m.end()].isdigit() and not (len(written) >= 3 or written[0] in "°℃"):
        return (pos, pos), None  # "mL2" is no unit; "minutes20" and "°C30" are a flattened table
    if spelling.kind is Kind.MESH and text[pos:at].strip() not in ("", "-"):
        return (pos, pos), None
    return (at, m.end()), (spelling, written)


def _unitless(text: str, start: int, number: Number, negative: bool) -> Quantity | None:
    end = number.end
    # minutes written with a prime: "spin 5'" (but not "the 5' end" of a strand)
    timed = _TIMED_BEFORE.search(text[max(0, start - 40):start])
    if (end < len(text) and text[end] in "'′" and not _PRIME_CONTEXT.match(text, end + 1)
            and (number.value not in (3.0, 5.0) or timed) and number.value > 0):
        return Quantity(Kind.DURATION, number.value, "min", (start, end + 1), text[start:end + 1])
    fold = _FOLD.match(text, end)
    if fold:
        return Quantity(Kind.CONCENTRATION, number.value, "X", (start, fold.end()), text[start:fold.end()])
    count = _COUNT_AFTER.match(text, end)
    if count and number.value == int(number.value) and number.value < 100:
        # "3 x 10 mL": three times ten millilitres (the count here; the volume is read next)
        return Quantity(Kind.COUNT, number.value, "times", (start, count.end()), text[start:count.end()],
                        additional=bool(count.group("more")))
    return None


def _mass_or_force(text: str, start: int, end: int, value: float) -> tuple[Kind, str | None]:
    """A bare "g" after a number: grams of something, or a centrifugal force?"""
    after = text[end:end + 5]
    if _OF_AFTER.match(after):
        return Kind.MASS, None
    if _CENTRIFUGE_CONTEXT.search(_sentence_of(text, start)):
        return Kind.FORCE, None
    if value >= 100:
        return Kind.FORCE, "a bare 'g' of 100 or more read as a centrifugal force"
    return Kind.MASS, "a bare 'g' with no centrifugation nearby read as grams"


def _sentence_of(text: str, pos: int) -> str:
    lo = max(*(text.rfind(sep, 0, pos) for sep in ("\n", ". ", "; ")), pos - 200, 0)
    hi_candidates = [i for i in (text.find(sep, pos) for sep in ("\n", ". ", "; ")) if i != -1]
    hi = min([*hi_candidates, pos + 200, len(text)])
    return text[lo:hi]


_CONTAINER_AFTER = re.compile(
    r"[\s-]*(?:(?:conical|centrifuge|culture|screw[- ]cap|polypropylene|polystyrene|sterile|new|fresh|"
    r"round[- ]bottom|flat[- ]bottom|glass|plastic|tissue[- ]culture|TC|cell[- ]culture)\s+)*"
    r"(?:" + "|".join(re.escape(n) for n in sorted(CONTAINER_NOUNS, key=len, reverse=True)) + r")\b")


# "a 2 ml collection tube", "an 0.5 ml LoBind tube": after an article, one or two words of the
# container's own name may stand between its size and its noun
_ARTICLE_BEFORE = re.compile(r"\b(?:a|an|the|each|one|two|new|fresh|clean|sterile|separate|another)\s+$", re.I)
_NAMED_CONTAINER_AFTER = re.compile(
    r"[\s-]*(?:(?!(?:from|of|in|into|to|onto|on|at|for|with|per|each|every|the|a|an|and|or|than)\b)[A-Za-z][\w-]*\s+){1,2}(?:" + "|".join(re.escape(n) for n in sorted(CONTAINER_NOUNS, key=len, reverse=True)) + r")\b")


def _followed_by_container(text: str, pos: int) -> bool:
    return _CONTAINER_AFTER.match(text, pos) is not None


_WORD_UNIT = re.compile(r"\b(?P<unit>seconds?|minutes?|mins?|hours?|hrs?|days?|weeks?|nights?|milliliters?|"
                        r"millilitres?|microliters?|microlitres?|times|washes|rinses|rounds|cycles|changes)\b", re.I)
_NUMBER_WORD_BEFORE = re.compile(r"\b(?P<word>" + "|".join(sorted((re.escape(w) for w in WORD_NUMBERS), key=len,
                                                                  reverse=True)) + r")\s+(?P<more>(?:more|additional|extra|further)\s+)?$", re.I)
_WORD_UNITS = {"second": ("s", Kind.DURATION), "minute": ("min", Kind.DURATION), "min": ("min", Kind.DURATION),
               "hour": ("h", Kind.DURATION), "hr": ("h", Kind.DURATION), "day": ("d", Kind.DURATION),
               "week": ("wk", Kind.DURATION), "night": ("d", Kind.DURATION), "milliliter": ("mL", Kind.VOLUME),
               "millilitre": ("mL", Kind.VOLUME), "microliter": ("μL", Kind.VOLUME), "microlitre": ("μL", Kind.VOLUME)}
_WORD_AFTER = re.compile(r"\s+(?!(?:and|or|to|then|before|after|at|in|on|for|until|while)\b)[A-Za-z0-9]")
_ONCE = re.compile(r"\b(?P<word>once|twice|thrice)\b(?P<more>\s+(?:more|again)\b)?", re.I)
_X_COUNT = re.compile(r"(?<![A-Za-z0-9])[xX×]\s?(?P<n>[1-9][0-9]?)(?![0-9]|[.,]\d|\s?(?:10|[µμ]|mL|ml|g\b|rpm))")


@dataclass(frozen=True)
class _WordMatch:
    word: str
    unit: str
    where: Span
    matched: str

    def group(self, name: str | int) -> str:
        return {"word": self.word, "unit": self.unit, 0: self.matched}[name]

    def span(self) -> Span:
        return self.where


def _qualifiers(text: str, start: int) -> tuple[bool, str | None]:
    """Is the quantity that starts at `start` approximate ("about"), and is it a bound ("up to")?"""
    before = text[max(0, start - 40):start]
    bound_m = _BOUND_BEFORE.search(before)
    bound = None
    if bound_m:
        bound = bound_m.group("sym") or _BOUND_WORDS.get(bound_m.group("word").lower())
        bound = {"≤": "<=", "≥": ">="}.get(bound or "", bound)
    return bool(_APPROX_BEFORE.search(before)), bound


def _scan_words(text: str) -> Iterable[Quantity]:
    for u in _WORD_UNIT.finditer(text):
        w = _NUMBER_WORD_BEFORE.search(text, max(0, u.start() - 28), u.start())
        if w is None:
            continue
        m = _WordMatch(w.group("word"), u.group("unit"), (w.start(), u.end()), text[w.start():u.end()])
        word = m.group("word").lower()
        if word in ("a", "an") and m.group("unit").lower().endswith("s"):
            continue  # "a minutes" is no quantity; "for an hour" is
        if word in ("a", "an") and m.group("unit").lower() == "second" and _WORD_AFTER.match(text, u.end()):
            continue  # "a second tube": an ordinal; "wait a second." is a duration
        unit_word = m.group("unit").lower().rstrip("s") if m.group("unit").lower() not in ("times",) else "times"
        value = float(WORD_NUMBERS[word])
        if unit_word in ("time", "times", "washe", "wash", "rinse", "round", "cycle", "change"):
            yield Quantity(Kind.COUNT, value, "times", m.span(), m.group(0), additional=bool(w.group("more")))
            continue
        unit, kind = _WORD_UNITS.get(unit_word, (None, None))
        if unit is not None and kind is not None:
            approx, bound = _qualifiers(text, w.start())  # "for up to one week", "about two hours"
            yield Quantity(kind, value, unit, m.span(), m.group(0), approx=approx, bound=bound)
    for m in _ONCE.finditer(text):
        yield Quantity(Kind.COUNT, float({"once": 1, "twice": 2, "thrice": 3}[m.group("word").lower()]), "times",
                       m.span(), m.group(0), additional=bool(m.group("more")))
    for m in _X_COUNT.finditer(text):
        yield Quantity(Kind.COUNT, float(m.group("n")), "times", m.span(), m.group(0))


def _symbolic_pattern(case_sensitive: bool) -> re.Pattern[str]:
    spellings = [sp for _, _, sps in SYMBOLIC for sp in sps
                 if (sp.isupper() or "/" in sp or "." in sp) == case_sensitive]
    # (a no-break or thin space between the words is a space: "room\u00a0temperature")
    alternatives = "|".join(re.escape(sp).replace("\\ ", "[ \u00a0\u2009\u202f]") for sp in sorted(spellings, key=len, reverse=True))
    # "RT-PCR" names a method, not room temperature: a hyphen and a letter after the spelling end no symbol
    return re.compile(r"(?<![A-Za-z])(?:" + alternatives + r")(?![A-Za-z])(?!-[A-Za-z])", 0 if case_sensitive else re.I)


_SYMBOLIC_PATTERNS = (_symbolic_pattern(True), _symbolic_pattern(False))
# the spaces a text may write between words or before a unit, each one character as a plain space is
SPACE_LIKE = str.maketrans({"\u00a0": " ", "\u2009": " ", "\u202f": " ", "\u2007": " "})
_SYMBOL_OF = {sp.lower(): (kind, name) for kind, name, sps in SYMBOLIC for sp in sps}


def _scan_symbolic(text: str) -> Iterable[Quantity]:
    for pattern in _SYMBOLIC_PATTERNS:
        for m in pattern.finditer(text):
            kind, name = _SYMBOL_OF[m.group(0).translate(SPACE_LIKE).lower()]
            yield Quantity(kind, None, name, m.span(), m.group(0), symbolic=name)


_DAY = re.compile(r"\b[Dd]ay\s?(?P<n>\d{1,3})\b(?!\s?(?:old|-old))")
_RATIO = re.compile(r"(?<![\d:.])(?P<a>\d+(?:\.\d+)?)\s?:\s?(?P<b>\d+(?:[.,]\d+)?)(?![\d:])")
_PH = re.compile(r"\bpH\s?(?:=|of|at)?\s?(?P<v>\d{1,2}(?:\.\d{1,2})?)(?![\d])")


def _scan_prefixed(text: str) -> Iterable[Quantity]:
    if _DIGIT.search(text) is None:
        return
    for m in _RATIO.finditer(text):
        a, b = float(m.group("a")), float(m.group("b").replace(",", ""))
        if a <= 0 or b < a:
            continue
        yield Quantity(Kind.RATIO, b / a, ":", m.span(), m.group(0))
    for m in _DAY.finditer(text):
        yield Quantity(Kind.TIMEPOINT, float(m.group("n")), "day", m.span(), m.group(0))
    for m in _PH.finditer(text):
        yield Quantity(Kind.PH, float(m.group("v")), "pH", m.span(), m.group(0))
