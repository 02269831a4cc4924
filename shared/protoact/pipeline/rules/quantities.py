"""Parameter extraction for the rules parser: the quantities of a text, read by the project's one
quantity reader (`protoact.quantities`), written in the action space's unit spellings (no space
between number and unit: ``2mL``, ``800g``, ``120r/min``, ``37℃``).

Each function returns the first value of its kind (or all of them) in a text. Numbers are whatever
the reader makes of them: decimal commas ("0,5 ml" -> ``0.5mL``), thousands separators
("14,000xg" -> ``14000g``), scientific forms ("2e5 cells/mL"), unit spellings ("x g", "rcf", "°C",
"degrees", "hrs", "'", "µl", "ul"). A range keeps both ends (``1-2mL``, ``5-10min``): the action
space admits ranges of durations, volumes, temperatures, forces and speeds; for other kinds the
validator reports it instead of the parser picking one end. None of these functions knows anything
about a particular protocol.
"""

from __future__ import annotations

import re

from protoact.quantities import Kind, Quantity, find_quantities, format_number

# A volume written with a letter for its number ("V mL"): the reader reads numbers only.
_SYMBOLIC_VOLUME = re.compile(r"\b(V|X|Y)\s*(mL|μL|µL)\b")
_CO2_AFTER = re.compile(r"\s*CO[2₂]")
_CO2_BEFORE = re.compile(r"CO[2₂]\s*(?:concentration\s*)?(?:of|at|to|:)?\s*$")


def _spell(q: Quantity) -> str | None:
    """The value as the action space writes it; a range of any kind as ``low-high`` + unit."""
    if q.value is None:
        return q.symbolic if q.kind is Kind.DURATION else None
    if q.high is not None and q.kind is not Kind.DURATION:
        return f"{format_number(q.value)}-{format_number(q.high)}{q.unit}"
    return q.canonical()


def _all(text: str, kind: Kind, *, amounts_only: bool = True) -> list[Quantity]:
    # (amounts offered as alternatives, "20 or 40 µL", are no amount of the step: the text settles neither)
    return [q for q in find_quantities(text) if q.kind is kind and not (amounts_only and (q.attributive or q.alternative))]


def _first(text: str, kind: Kind, *, amounts_only: bool = True) -> str | None:
    for q in _all(text, kind, amounts_only=amounts_only):
        value = _spell(q)
        if value is not None:
            return value
    return None


def bench_temperature(text: str) -> str | None:
    """The symbolic temperature of the bench the text states ("room temperature" in any of its
    spellings: "room temp", "RT", "r.t.", "ambient temperature"; "on ice"), or None."""
    return next((q.symbolic for q in find_quantities(text) if q.kind is Kind.TEMPERATURE and q.symbolic
                 and not q.attributive), None)


_OR = re.compile(r"\bor\b", re.I)
_SETTING_KINDS = frozenset({Kind.DURATION, Kind.TEMPERATURE, Kind.FORCE, Kind.SPEED, Kind.VOLUME})


def states_itself(q: Quantity) -> bool:
    """Does the quantity's own span state it ("15 or 50 mL": the "15" borrows its unit, and a span
    on "15" alone would not say 15 mL)?"""
    return q.symbolic is not None or any(x.kind is q.kind for x in find_quantities(q.text))


def _stated_kinds(text: str) -> set[Kind]:
    return {q.kind for q in find_quantities(text) if q.kind in _SETTING_KINDS and not q.attributive and states_itself(q)}


def alternative_start(text: str) -> int | None:
    """Where a second alternative of the settings begins ("incubate at 16 °C overnight or at room
    temperature for 2 h", "for 20 min or overnight"): the "or" before which and after which a
    setting of the same kind is stated. Values on both sides are never combined into one operation;
    the first alternative is the one read. None when the text offers no such choice ("15 or 50 mL":
    the first number borrows its unit and states nothing alone)."""
    if not _OR.search(text):  # (also "(or on ice for 30 min)")
        return None
    for m in _OR.finditer(text):
        if _stated_kinds(text[:m.start()]) & _stated_kinds(text[m.end():]):
            return m.start()
    return None


# "(e.g. 90 µL of beads to 50 µL of reaction)", "(for example, 2 mL per well)": an example of the
# instruction's amounts for one case, not the amounts it states
EXAMPLE_BRACKET = re.compile(r"\(\s*(?:e\.\s?g\.?|eg\.|for\s+example|for\s+instance|such\s+as)[,:]?\s[^()]*\)", re.I)


def without_examples(text: str) -> str:
    """The text with its example brackets blanked (same length, so spans hold)."""
    return EXAMPLE_BRACKET.sub(lambda m: " " * len(m.group()), text) if "(" in text else text


def first_alternative(text: str) -> str:
    """The text up to its second alternative of settings (see `alternative_start`), or all of it."""
    cut = alternative_start(text)
    return text if cut is None else text[:cut]


def find_volume(text: str) -> str | None:
    """First liquid volume (``2mL``, ``100μL``); a symbolic ``V mL`` counts too. The size of a
    container ("a 15 mL tube") is no volume to move."""
    sym = _SYMBOLIC_VOLUME.search(text)
    for q in _all(text, Kind.VOLUME):
        value = _spell(q)
        if value is None:
            continue
        if sym and sym.start() < q.span[0]:
            break
        return value
    return f"{sym.group(1)} {sym.group(2)}" if sym else None


def volume_quantities(text: str) -> list[tuple[Quantity, str]]:
    """The amounts of liquid of the text (container sizes and per-item amounts left out), each with
    its action-space spelling, in order."""
    return [(x, v) for x in _all(text, Kind.VOLUME) if not x.per and (v := _spell(x)) is not None and states_itself(x)]


def find_volumes(text: str) -> list[str]:
    """Every volume written in the text, container sizes included, in order."""
    return [v for q in _all(text, Kind.VOLUME, amounts_only=False) if (v := _spell(q)) is not None]


def find_force(text: str) -> str | None:
    """Relative centrifugal force (``800 × g``, ``14,000xg``, ``500 rcf`` -> ``800g`` ...)."""
    return _first(text, Kind.FORCE)


def find_speed(text: str) -> str | None:
    """Rotational speed (``1000 rpm`` -> ``1000r/min``)."""
    return _first(text, Kind.SPEED)


def find_duration(text: str) -> str | None:
    """First duration (``10 min`` -> ``10min``, ``2-3 days`` -> ``2-3d``, ``o/n`` -> ``overnight``); a
    number is preferred to a word ("o/n (16 h)" -> ``16h``)."""
    # an upper limit ("for up to 2 h", "no longer than 5 min") says how long at most, not how long
    found = [q for q in _all(text, Kind.DURATION) if _spell(q) is not None and q.bound not in ("<", "<=")]
    numeric = [q for q in found if q.value is not None]
    return _spell((numeric or found)[0]) if found else None


def find_durations(text: str) -> list[str]:
    return [v for q in _all(text, Kind.DURATION) if (v := _spell(q)) is not None]


def find_temperature(text: str) -> str | None:
    """Temperature in ℃ (``37°C`` -> ``37℃``); "room temperature" is not a number and gives None."""
    return _first(text, Kind.TEMPERATURE)


def find_co2(text: str) -> str | None:
    """CO2 concentration (``5% CO₂``, ``CO2 at 5%`` -> ``5%``)."""
    for q in _all(text, Kind.PERCENT):
        if _CO2_AFTER.match(text, q.span[1]) or _CO2_BEFORE.search(text, max(0, q.span[0] - 30), q.span[0]):
            return _spell(q)
    return None


def find_density(text: str) -> str | None:
    """Cell density (``1×10^6 cells/mL``, ``1e6 cells/ml`` -> ``1×10^6 cell/mL``)."""
    return _first(text, Kind.DENSITY)


def find_wavelength(text: str) -> str | None:
    return _first(text, Kind.WAVELENGTH)


def find_mesh(text: str) -> str | None:
    """Mesh size of a strainer or screen (``200-mesh``, ``40 μm``)."""
    for q in find_quantities(text):
        if q.value is None or q.high is not None:
            continue
        if q.kind is Kind.MESH:
            return q.canonical()
        if q.kind is Kind.LENGTH and q.unit == "μm":
            return q.canonical()
    return None


def find_size(text: str) -> str | None:
    """Fragment size (``1 mm³`` -> ``1mm³``, ``2 mm`` -> ``2mm``)."""
    for q in find_quantities(text):
        if q.value is None or q.attributive:
            continue
        if q.kind is Kind.SIZE or (q.kind is Kind.LENGTH and q.unit == "mm"):
            return _spell(q)
    return None


def find_percent(text: str) -> str | None:
    return _first(text, Kind.PERCENT)


def is_quantity(phrase: str) -> bool:
    """True when a phrase is nothing but one quantity ("100 µl", "1-2 mL"): no name of a liquid
    or an object (for callers that take the words after a verb as the thing it acts on)."""
    text = phrase.strip(" ,.;:")
    found = find_quantities(text)
    return len(found) == 1 and found[0].span == (0, len(text)) and found[0].value is not None


_OF = re.compile(r"\s+of\s+")


def after_volume_of(text: str) -> int | None:
    """Where the liquid named after the first "<volume> of " starts ("2 mL of PBS", "0,5 ml of
    medium", "1-2 µl of dye" -> the offset of the liquid), or None."""
    for q in _all(text, Kind.VOLUME):
        m = _OF.match(text, q.span[1])
        if m:
            return m.end()
    return None


TOTAL_OF = re.compile(r"\b(?:a\s+)?total\s+of\s+$", re.I)


def repeat_total(text: str) -> int | None:
    """Total number of times something is done ("twice", "three times", "3 times", "x3"; "2 more times"
    is three in all). A total the text states as one ("repeat twice for a total of three washes") wins
    over a count that leaves open whether it includes the first time."""
    counts = [q for q in find_quantities(text)
              if q.kind is Kind.COUNT and q.value is not None and q.value == int(q.value) and q.value >= 1]
    stated = next((q for q in counts if TOTAL_OF.search(text[max(0, q.span[0] - 14):q.span[0]])), None)
    if stated is not None:
        return int(stated.value)
    if counts:
        return int(counts[0].value) + (1 if counts[0].additional else 0)
    return None
