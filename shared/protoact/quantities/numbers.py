"""Reading the number part of a quantity as people write it in protocols.

Handles thousands separators ("14,000", "1 000" with a thin space), decimal commas ("0,5", "5,0"),
leading decimal points (".5"), scientific forms ("1.2e5", "1 × 10^5", "2x10e6", "10⁵", "5 × 10(5)"),
unicode minus signs and vulgar fractions ("½"). Nothing here knows units: `reader.py` decides
what follows a number.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

_SUPERSCRIPTS = str.maketrans("⁰¹²³⁴⁵⁶⁷⁸⁹⁻", "0123456789-")
_FRACTIONS = {"½": 0.5, "¼": 0.25, "¾": 0.75, "⅓": 1 / 3, "⅔": 2 / 3}
MINUS = "-−–‐‑"  # hyphen-minus, minus sign, en dash, hyphen, non-breaking hyphen (all typed for a minus)

# One plain number at a position. Order matters: the thousands forms must be tried before the plain
# integer, and a decimal comma only takes one or two digits (three digits after a comma are a
# thousands group: "1,500").
_PLAIN = re.compile(
    r"""(?P<int>\d{1,3}(?:,\d{3})+(?:\.\d+)?(?![\d,]))  # 14,000  1,000,000  184,678.5
      | (?P<thin>\d{1,3}(?:[\u2009\u202f]\d{3})+(?!\d)) # 14 000 with a thin or narrow no-break space
      | (?P<space>\d{1,3}(?:[ \u00a0]\d{3})+(?![\d,.]))  # 12 000, 12 500 (a space as thousands separator)
      | (?P<frac>\d{1,2}/\d{1,3}(?=\s?[A-Za-zµμ]))       # 1/10 volume
      | (?P<dcomma>\d+,\d{1,2}(?![\d,]))               # 0,5  5,0  2,25 (decimal comma)
      | (?P<dec>\d*\.\d+|\d+(?:\.(?=\d))?\d*)          # 0.5  .5  12
    """, re.X)
_NOT_AN_EXPONENT = r"(?!\d)(?!\s?(?:[xX×]|mL|ml|µ|μ|u[lL]|mg|g\b|min|h\b|s\b|%|°|℃|rpm|cm|mm|nm))"
_SCIENTIFIC = re.compile(
    r"""\s?(?:[×xX*·]\s?10\s?(?:\^|\*\*|[eE])\s?(?P<exp>[-−+]?\d{1,2})(?!\d)   # × 10^5, x10e6
       | [×xX*·]\s?10(?P<exp_lost>[-−]?\d{1,2})""" + _NOT_AN_EXPONENT + r"""  # × 105 (a superscript lost in copying)
       | [×xX*·]\s?10\s?\((?P<exp_paren>[-−]?\d{1,2})\)                   # × 10(5)
       | [×xX*·]\s?10(?P<exp_sup>[⁻]?[⁰¹²³⁴⁵⁶⁷⁸⁹]+)                      # × 10⁵
       | [eE](?P<exp_e>[-+−]?\d{1,2})(?![\w])                             # 1.2e5
      )""", re.X)
_BARE_POWER = re.compile(r"10(?:\^\s?(?P<exp>[-−]?\d{1,2})(?!\d)|(?P<exp_sup>[⁻]?[⁰¹²³⁴⁵⁶⁷⁸⁹]+))")


@dataclass(frozen=True)
class Number:
    value: float
    start: int
    end: int
    exponent: int | None = None  # written as mantissa × 10^exponent
    mantissa: float | None = None
    thousands_ambiguous: bool = False  # "1.500": a decimal point or a thousands dot?


_SPACE_SEP = re.compile(r"[ \u00a0]")
_THIN_SPACE = re.compile(r"[\u2009\u202f]")
_THOUSANDS_DOT = re.compile(r"\d{1,3}\.\d{3}")


def _to_float(m: re.Match[str]) -> tuple[float, bool]:
    if m.group("int"):
        return float(m.group("int").replace(",", "")), False
    if m.group("space"):
        groups = _SPACE_SEP.split(m.group("space"))
        # "12 000" cannot be two numbers; "12 500" could be ("2 100 µL aliquots"): say so
        return float("".join(groups)), not all(g.startswith("0") for g in groups[1:])
    if m.group("thin"):
        return float(_THIN_SPACE.sub("", m.group("thin"))), False
    if m.group("frac"):
        top, bottom = m.group("frac").split("/")
        return (float(top) / float(bottom) if float(bottom) else float(top)), False
    if m.group("dcomma"):
        return float(m.group("dcomma").replace(",", ".")), False
    text = m.group("dec")
    return float(text), bool(_THOUSANDS_DOT.fullmatch(text))


def read_number(text: str, pos: int) -> Number | None:
    """The number that starts exactly at `pos` (a digit, a decimal point, a fraction sign, or
    "10^n"), or None."""
    if pos >= len(text):
        return None
    ch = text[pos]
    if ch in _FRACTIONS:
        return Number(_FRACTIONS[ch], pos, pos + 1)
    bare = _BARE_POWER.match(text, pos)
    if bare and (bare.group("exp") or bare.group("exp_sup")):
        exp = int((bare.group("exp") or bare.group("exp_sup")).translate(_SUPERSCRIPTS).replace("−", "-"))
        return Number(10.0 ** exp, pos, bare.end(), exponent=exp, mantissa=1.0)
    m = _PLAIN.match(text, pos)
    if not m or m.end() == pos:
        return None
    value, ambiguous = _to_float(m)
    end = m.end()
    if end < len(text) and text[end] in _FRACTIONS:  # "1½"
        value += _FRACTIONS[text[end]]
        end += 1
    sci = _SCIENTIFIC.match(text, end)
    if sci:
        raw = sci.group("exp") or sci.group("exp_lost") or sci.group("exp_paren") or sci.group("exp_e") or sci.group("exp_sup")
        exp = int(raw.translate(_SUPERSCRIPTS).replace("−", "-").replace("+", ""))
        return Number(value * 10.0 ** exp, pos, sci.end(), exponent=exp, mantissa=value)
    return Number(value, pos, end, thousands_ambiguous=ambiguous)


def format_number(value: float) -> str:
    """Shortest plain decimal spelling: 14000, 0.5, 1.25 (never a leading zero run or separator)."""
    if value == int(value) and abs(value) < 1e15:
        return str(int(value))
    text = f"{value:.6f}".rstrip("0").rstrip(".")
    return text if text not in ("", "-0") else "0"


WORD_NUMBERS = {
    "zero": 0, "one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "seven": 7, "eight": 8,
    "nine": 9, "ten": 10, "eleven": 11, "twelve": 12, "thirteen": 13, "fourteen": 14, "fifteen": 15,
    "sixteen": 16, "seventeen": 17, "eighteen": 18, "nineteen": 19, "twenty": 20, "thirty": 30,
    "forty": 40, "fifty": 50, "sixty": 60, "seventy": 70, "eighty": 80, "ninety": 90, "a hundred": 100,
    "one hundred": 100, "half an": 0.5, "half a": 0.5, "an": 1, "a": 1,
}
