"""What makes a parameter value malformed, whatever the action space's patterns admit: a number
with a leading zero run ("000g", read off "14,000xg"), a leading separator (",5mL"), and a name
(an object, a reagent) that is nothing but a quantity ("1-2 mL")."""

from __future__ import annotations

import re
from functools import lru_cache

from protoact.quantities.reader import find_quantities

_LEADING_ZEROS = re.compile(r"^-?0\d")
_LEADING_SEPARATOR = re.compile(r"^[,.]\d")


@lru_cache(maxsize=4096)  # pure; the validator asks about the same values many times per program
def malformed_reason(kind: str, value: str) -> str | None:
    """Why `value` (of the action-space value kind `kind`) is malformed, or None."""
    text = value.strip()
    if kind == "text":
        found = find_quantities(text)
        if len(found) == 1 and found[0].span == (0, len(text)) and found[0].value is not None:
            return f"{value!r} is a quantity, not a name"
        return None
    if _LEADING_ZEROS.match(text):
        return f"{value!r} starts with a zero run (a number cut at a thousands separator?)"
    if _LEADING_SEPARATOR.match(text):
        return f"{value!r} starts with a separator"
    return None
