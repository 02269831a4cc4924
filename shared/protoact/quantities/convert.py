"""Unit conversion through pint, with the project's own small unit definitions (loading pint's
full default registry takes most of a second; these few units load in milliseconds).
pint is imported only when a conversion is asked for."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Any

from protoact.quantities.lexicon import UNITS

DEFINITIONS = Path(__file__).with_name("units.txt")


@lru_cache(maxsize=1)
def registry() -> Any:
    import pint

    return pint.UnitRegistry(str(DEFINITIONS), autoconvert_offset_to_baseunit=True)


def pint_name(unit: str) -> str:
    """The pint expression for a canonical unit symbol ("mL" -> "milliliter")."""
    for spelling in UNITS:
        if spelling.canonical == unit and spelling.pint:
            return spelling.pint
    raise ValueError(f"no pint unit for {unit!r}")


def convert(value: float, unit: str, to_unit: str) -> float:
    reg = registry()
    quantity = reg.Quantity(value, pint_name(unit))
    return float(quantity.to(pint_name(to_unit)).magnitude)


def dimensionality(pint_unit: str) -> str:
    return str(registry().Unit(pint_unit).dimensionality)
