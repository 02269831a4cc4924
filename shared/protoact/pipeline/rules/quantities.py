"""Parameter extraction: physical quantities found in free text, normalised to the action space's
unit spellings (no space between number and unit: ``2mL``, ``800g``, ``120r/min``, ``37℃``).

Each extractor is a small named function returning the first match (or all matches) in a text;
none of them knows anything about a particular protocol.
"""

from __future__ import annotations

import re

_NUM = r"(?<![\w.])(\d+(?:\.\d+)?)"

_VOLUME = re.compile(_NUM + r"\s*(mL|ml|mls|μL|µL|ul|uL|μl|µl|L|nL)(?![\w/])")
_SYMBOLIC_VOLUME = re.compile(r"\b(V|X|Y)\s*(mL|μL|µL)\b")
_FORCE = re.compile(_NUM + r"\s*(?:×|x|X|\*)?\s*g\b(?!/)")
_SPEED = re.compile(_NUM + r"\s*(rpm|r/min|RPM|rev/min)")
_DURATION = re.compile(
    _NUM + r"(?:\s*[-–~]\s*(\d+(?:\.\d+)?))?[\s-]*(seconds?|secs?|s|minutes?|mins?|min|hours?|hrs?|h|days?|d)\b")
_TEMPERATURE = re.compile(r"(?<![\w.])(-?\d+(?:\.\d+)?)\s*(?:°\s*C|℃|º\s*C|degrees? C(?:elsius)?)")
_CO2 = re.compile(r"(\d+(?:\.\d+)?)\s*%\s*CO[2₂]|CO[2₂]\s*(?:concentration\s*)?(?:of|at|to|:)?\s*(\d+(?:\.\d+)?)\s*%")
_DENSITY = re.compile(
    r"(\d+(?:\.\d+)?)\s*(?:[×xX*]\s*10\s*\^?\s*([0-9⁰¹²³⁴⁵⁶⁷⁸⁹]+))?\s*(?:cells?|viable cells?)\s*/\s*(mL|ml|well|cm²|cm2)")
_WAVELENGTH = re.compile(_NUM + r"\s*nm\b")
_MESH = re.compile(r"(\d+)[\s-]*mesh\b|(\d+(?:\.\d+)?)\s*(?:μm|µm|um)\b")
_SIZE = re.compile(_NUM + r"\s*(mm³|mm3|mm\^3|cubic millimet(?:er|re)s?|mm)(?![\w/])")
_PERCENT = re.compile(_NUM + r"\s*%")

_SUPERSCRIPT = str.maketrans("⁰¹²³⁴⁵⁶⁷⁸⁹", "0123456789")

_UNIT_VOLUME = {"ml": "mL", "mls": "mL", "μl": "μL", "µl": "μL", "ul": "μL", "l": "L", "nl": "nL"}
_UNIT_TIME = {"s": "s", "sec": "s", "secs": "s", "second": "s", "seconds": "s", "min": "min", "mins": "min",
              "minute": "min", "minutes": "min", "h": "h", "hr": "h", "hrs": "h", "hour": "h", "hours": "h",
              "d": "d", "day": "d", "days": "d"}


def _num(text: str) -> str:
    return text[:-2] if text.endswith(".0") else text


def find_volume(text: str) -> str | None:
    """First liquid volume (``2mL``, ``100μL``); a symbolic ``V mL`` counts too."""
    m = _VOLUME.search(text)
    sym = _SYMBOLIC_VOLUME.search(text)
    if sym and (m is None or sym.start() < m.start()):
        return f"{sym.group(1)} {sym.group(2)}"
    if m is None:
        return None
    return _num(m.group(1)) + _UNIT_VOLUME.get(m.group(2).lower(), m.group(2))


def find_volumes(text: str) -> list[str]:
    return [_num(m.group(1)) + _UNIT_VOLUME.get(m.group(2).lower(), m.group(2)) for m in _VOLUME.finditer(text)]


def find_force(text: str) -> str | None:
    """Relative centrifugal force (``800 × g`` -> ``800g``)."""
    m = _FORCE.search(text)
    return f"{_num(m.group(1))}g" if m else None


def find_speed(text: str) -> str | None:
    """Rotational speed (``1000 rpm`` -> ``1000r/min``)."""
    m = _SPEED.search(text)
    return f"{_num(m.group(1))}r/min" if m else None


def find_duration(text: str) -> str | None:
    """First duration (``10 min`` -> ``10min``, ``2-3 days`` -> ``2-3d``)."""
    for m in _DURATION.finditer(text):
        unit = _UNIT_TIME.get(m.group(3).lower())
        if unit is None:
            continue
        # a bare "s"/"d"/"h" right after a number is ambiguous in prose ("3 d" yes, "5 s" yes); but
        # skip e.g. "37 d" that is followed by "egrees" -- handled by the \b in the pattern.
        value = _num(m.group(1)) + (f"-{_num(m.group(2))}" if m.group(2) else "")
        return value + unit
    return None


def find_durations(text: str) -> list[str]:
    out = []
    for m in _DURATION.finditer(text):
        unit = _UNIT_TIME.get(m.group(3).lower())
        if unit:
            out.append(_num(m.group(1)) + (f"-{_num(m.group(2))}" if m.group(2) else "") + unit)
    return out


def find_temperature(text: str) -> str | None:
    """Temperature in ℃ (``37°C`` -> ``37℃``); "room temperature" is not a number and gives None."""
    m = _TEMPERATURE.search(text)
    return f"{_num(m.group(1))}℃" if m else None


def find_co2(text: str) -> str | None:
    """CO2 concentration (``5% CO₂`` -> ``5%``)."""
    m = _CO2.search(text)
    if not m:
        return None
    return f"{_num(m.group(1) or m.group(2))}%"


def find_density(text: str) -> str | None:
    """Cell density (``1×10^6 cells/mL`` -> ``1×10^6 cell/mL``)."""
    m = _DENSITY.search(text)
    if not m:
        return None
    base, exp, per = m.group(1), m.group(2), m.group(3)
    value = f"{_num(base)}×10^{exp.translate(_SUPERSCRIPT)}" if exp else _num(base)
    return f"{value} cell/{'mL' if per.lower() == 'ml' else per}"


def find_wavelength(text: str) -> str | None:
    m = _WAVELENGTH.search(text)
    return f"{_num(m.group(1))}nm" if m else None


def find_mesh(text: str) -> str | None:
    """Mesh size of a strainer or screen (``200-mesh``, ``40 μm``)."""
    m = _MESH.search(text)
    if not m:
        return None
    return f"{m.group(1)}-mesh" if m.group(1) else f"{_num(m.group(2))}μm"


def find_size(text: str) -> str | None:
    """Fragment size (``1 mm³`` -> ``1mm³``)."""
    m = _SIZE.search(text)
    if not m:
        return None
    unit = "mm" if m.group(2) == "mm" else "mm³"
    return f"{_num(m.group(1))}{unit}"


def find_percent(text: str) -> str | None:
    m = _PERCENT.search(text)
    return f"{_num(m.group(1))}%" if m else None


def repeat_total(text: str) -> int | None:
    """Total number of times something is done ("twice", "three times", "3 times", "x3")."""
    low = text.lower()
    m = re.search(r"\b(once|twice|thrice)\b", low)
    words = {"once": 1, "twice": 2, "thrice": 3}
    if m:
        return words[m.group(1)]
    numbers = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "1": 1, "2": 2, "3": 3, "4": 4,
               "5": 5, "6": 6}
    m = re.search(r"\b(one|two|three|four|five|six|[1-6])\s+(?:times|washes|rinses|cycles|rounds)\b", low)
    if m:
        return numbers[m.group(1)]
    m = re.search(r"\bx\s?([2-6])\b|\b([2-6])\s?x\b", low)
    if m:
        return int(m.group(1) or m.group(2))
    return None
