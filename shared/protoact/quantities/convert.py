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


@lru_cache(maxsize=256)
def pint_name(unit: str) -> str:
    """The pint expression for a canonical unit symbol ("mL" -> "milliliter")."""
    for spelling in UNITS:
        if spelling.canonical == unit and spelling.pint:
            return spelling.pint
    raise ValueError(f"no pint unit for {unit!r}")


def convert(value: float, unit: str, to_unit: str) -> float:
    if value == 0 or value != value:  # 0.0 and -0.0 (equal keys) and NaN: not worth a cache entry
        return _convert(value, unit, to_unit)
    return _converted(value, unit, to_unit)


@lru_cache(maxsize=4096)
def _converted(value: float, unit: str, to_unit: str) -> float:
    # the parser compares the same few values in the same few units again and again; pint is slow
    return _convert(value, unit, to_unit)


def _convert(value: float, unit: str, to_unit: str) -> float:
    reg = registry()
    quantity = reg.Quantity(value, pint_name(unit))
    return float(quantity.to(pint_name(to_unit)).magnitude)


def dimensionality(pint_unit: str) -> str:
    return str(registry().Unit(pint_unit).dimensionality)
