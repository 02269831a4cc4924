"""How units are spelled in protocols, and what each spelling means.

This is a table of spellings, not of conversions: each spelling names a canonical unit symbol (the
one the action space writes), the quantity kind, and the unit's pint name. Conversions and
dimension checks are pint's (`convert.py`); a test checks every row against pint's dimensionality.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum


class Kind(StrEnum):
    VOLUME = "volume"
    MASS = "mass"
    FORCE = "force"  # relative centrifugal force, multiples of g
    SPEED = "speed"  # rotor speed
    FLOW_RATE = "flow_rate"  # volume per time (a pump setting: "5 mL/min")
    DURATION = "duration"
    TEMPERATURE = "temperature"
    PERCENT = "percentage"
    CONCENTRATION = "concentration"  # molar, mass per volume, activity per volume, fold (1x, 10X)
    DENSITY = "density"  # cells per volume, well or area
    CELL_COUNT = "cell_count"
    WAVELENGTH = "wavelength"
    LENGTH = "length"  # mesh openings, distances
    AREA = "area"  # culture surface (75 cm²)
    SIZE = "size"  # piece volume (1 mm³)
    SUBSTANCE = "substance"  # amount of substance (100 pmol)
    ACTIVITY = "activity"  # enzyme units (10 U)
    RELATIVE_VOLUME = "relative_volume"  # "3 volumes of ethanol", "1/10 volume"
    TIMEPOINT = "timepoint"  # "on day 3"
    MESH = "mesh"
    COUNT = "count"  # how many times (twice, 3x, three times)
    RATIO = "ratio"  # 1:10, 5-fold
    PH = "ph"


@dataclass(frozen=True)
class UnitSpelling:
    canonical: str
    kind: Kind
    pint: str | None  # pint unit expression; None where pint has no meaning for it (mesh, fold)
    spellings: tuple[str, ...]
    case_sensitive: bool = True


def _plural(*words: str) -> tuple[str, ...]:
    return tuple(w2 for w in words for w2 in (w, w + "s"))


UNITS: tuple[UnitSpelling, ...] = (
    UnitSpelling("mL", Kind.VOLUME, "milliliter", ("mL", "ml", "mls", "mLs", "ML", "Ml", *_plural("milliliter", "millilitre", "Milliliter", "Millilitre"))),
    UnitSpelling("μL", Kind.VOLUME, "microliter", ("μL", "µL", "μl", "µl", "uL", "ul", "UL", "μ l", "µ l", "μ L", "µ L", *_plural("microliter", "microlitre", "Microliter", "Microlitre"))),
    UnitSpelling("nL", Kind.VOLUME, "nanoliter", ("nL", "nl", *_plural("nanoliter", "nanolitre"))),
    UnitSpelling("L", Kind.VOLUME, "liter", ("L", "l", *_plural("liter", "litre", "Liter", "Litre"))),
    UnitSpelling("kg", Kind.MASS, "kilogram", ("kg", *_plural("kilogram"))),
    UnitSpelling("mg", Kind.MASS, "milligram", ("mg", *_plural("milligram"))),
    UnitSpelling("μg", Kind.MASS, "microgram", ("μg", "µg", "ug", *_plural("microgram"))),
    UnitSpelling("ng", Kind.MASS, "nanogram", ("ng", *_plural("nanogram"))),
    UnitSpelling("g", Kind.MASS, "gram", ("g", "gm", "gms", "gr", *_plural("gram", "gramme"))),
    UnitSpelling("g", Kind.FORCE, "g_force", ("x g", "× g", "X g", "* g", "xg", "×g", "Xg", "*g", "x G", "xG", "×G",
                                              "g-force", "g force", "rcf", "RCF", "x rcf", "× rcf", "x RCF", "xRCF",
                                              "×RCF", "x gravity", "× gravity")),
    UnitSpelling("r/min", Kind.SPEED, "revolutions_per_minute", ("rpm", "RPM", "Rpm", "r/min", "rev/min", "r.p.m.",
                                                                 "revolutions per minute", "rotations per minute")),
    UnitSpelling("s", Kind.DURATION, "second", ("s", "sec", "secs", *_plural("second"))),
    UnitSpelling("min", Kind.DURATION, "minute", ("min", "mins", *_plural("minute", "Minute"))),
    UnitSpelling("h", Kind.DURATION, "hour", ("h", "hr", "hrs", *_plural("hour", "Hour"))),
    UnitSpelling("d", Kind.DURATION, "day", ("d", *_plural("day", "Day"))),
    UnitSpelling("wk", Kind.DURATION, "week", ("wk", "wks", *_plural("week", "Week"))),
    UnitSpelling("month", Kind.DURATION, "month", _plural("month", "Month")),
    UnitSpelling("year", Kind.DURATION, "year", ("yr", "yrs", *_plural("year", "Year"))),
    UnitSpelling("℃", Kind.TEMPERATURE, "degree_Celsius", ("°C", "° C", "℃", "ºC", "º C", "˚C", "˚ C", "˚c", "oC", "⁰C", "° c", "°c",
                                                         "degrees C", "degree C", "degrees Celsius", "degree Celsius",
                                                         "degrees celsius", "deg C", "deg. C", "degC", "degrees centigrade",
                                                         "C", "°", "º", "˚", "degrees", "degree", "deg")),
    UnitSpelling("°F", Kind.TEMPERATURE, "degree_Fahrenheit", ("°F", "° F", "ºF", "degrees F", "degrees Fahrenheit",
                                                             "degree F")),
    UnitSpelling("%", Kind.PERCENT, "percent", ("%", "percent", "per cent", "％")),
    UnitSpelling("M", Kind.CONCENTRATION, "molar", ("M", "mol/L", "mol/l", "molar")),
    UnitSpelling("mM", Kind.CONCENTRATION, "millimolar", ("mM", "mmol/L", "mmol/l", "millimolar")),
    UnitSpelling("μM", Kind.CONCENTRATION, "micromolar", ("μM", "µM", "uM", "µmol/L", "μmol/L", "micromolar")),
    UnitSpelling("nM", Kind.CONCENTRATION, "nanomolar", ("nM", "nmol/L", "nanomolar")),
    UnitSpelling("pM", Kind.CONCENTRATION, "picomolar", ("pM", "picomolar")),
    UnitSpelling("N", Kind.CONCENTRATION, "normal", ("N",)),
    UnitSpelling("nm", Kind.WAVELENGTH, "nanometer", ("nm", *_plural("nanometer", "nanometre"))),
    UnitSpelling("μm", Kind.LENGTH, "micrometer", ("μm", "µm", "um", "micron", "microns", *_plural("micrometer", "micrometre"))),
    UnitSpelling("mm", Kind.LENGTH, "millimeter", ("mm", *_plural("millimeter", "millimetre"))),
    UnitSpelling("cm", Kind.LENGTH, "centimeter", ("cm", *_plural("centimeter", "centimetre"))),
    UnitSpelling("cm²", Kind.AREA, "centimeter**2", ("cm²", "cm2", "cm^2", "sq cm", "square centimeters")),
    UnitSpelling("mm²", Kind.AREA, "millimeter**2", ("mm²", "mm^2")),
    UnitSpelling("mm³", Kind.SIZE, "millimeter**3", ("mm³", "mm3", "mm^3", "cubic mm", *_plural("cubic millimeter", "cubic millimetre"))),
    UnitSpelling("mesh", Kind.MESH, None, ("mesh", "-mesh")),
    UnitSpelling("mol", Kind.SUBSTANCE, "mole", ("mol", "mole", "moles")),
    UnitSpelling("mmol", Kind.SUBSTANCE, "millimole", ("mmol", "mmole", "mmoles")),
    UnitSpelling("μmol", Kind.SUBSTANCE, "micromole", ("μmol", "µmol", "umol", "µmoles", "umoles")),
    UnitSpelling("nmol", Kind.SUBSTANCE, "nanomole", ("nmol", "nmole", "nmoles")),
    UnitSpelling("pmol", Kind.SUBSTANCE, "picomole", ("pmol", "pmole", "pmoles")),
    UnitSpelling("U", Kind.ACTIVITY, "unit", ("U", "IU", "units", "Units", "unit")),
    UnitSpelling("vol", Kind.RELATIVE_VOLUME, None, ("volumes", "volume", "vol", "vols", "vol.", "Vol", "Vols")),
    UnitSpelling("fold", Kind.RATIO, None, ("fold", "-fold", "×fold", "x fold")),
)

# A unit of mass or activity over a unit of volume is a concentration ("10 mg/mL", "100 U/mL").
CONCENTRATION_NUMERATORS = {"mg": "milligram", "µg": "microgram", "μg": "microgram", "ug": "microgram",
                            "ng": "nanogram", "g": "gram", "U": "unit", "IU": "unit", "units": "unit",
                            "mmol": "millimole", "µmol": "micromole", "mol": "mole", "pg": "picogram"}
CONCENTRATION_DENOMINATORS = {"mL": "milliliter", "ml": "milliliter", "µL": "microliter", "μL": "microliter",
                              "µl": "microliter", "μl": "microliter", "uL": "microliter", "ul": "microliter",
                              "L": "liter", "l": "liter", "dL": "deciliter"}

# What a cell density or a per-item amount is counted against ("cells/mL", "100 µL/well").
PER_ITEMS = ("well", "dish", "flask", "plate", "tube", "sample", "vial", "slide", "cm²", "cm2", "mL", "ml", "μL",
             "µL", "embryo", "mouse", "animal", "reaction", "lane", "column", "coverslip", "g", "gram")

# Words that, right after a quantity, make it the size of a container rather than an amount
# ("a 15 mL tube", "a 10 cm dish"): the reader marks such quantities as attributive.
CONTAINER_NOUNS = ("tube", "tubes", "flask", "flasks", "dish", "dishes", "plate", "plates", "bottle", "bottles",
                   "vial", "vials", "cryovial", "cryovials", "cryotube", "cryotubes", "falcon", "Falcon", "conical",
                   "centrifuge tube", "microcentrifuge", "microfuge", "eppendorf", "Eppendorf", "syringe", "syringes",
                   "beaker", "cylinder", "reservoir", "petri", "Petri", "culture dish", "culture flask", "well plate",
                   "strainer", "filter", "column", "tip", "tips", "pipette", "pipet", "serological", "container",
                   "jar", "bag", "cuvette", "chamber", "insert", "inserts", "bioreactor", "spinner")

# Symbolic values: written without a number, but the protocol does state them.
SYMBOLIC = (
    (Kind.DURATION, "overnight", ("overnight", "over night", "o/n", "O/N", "O.N.")),
    (Kind.TEMPERATURE, "room temperature", ("room temperature", "room temp", "room temp.", "RT", "r.t.", "R.T.",
                                            "ambient temperature")),
    (Kind.TEMPERATURE, "on ice", ("on ice", "on wet ice")),
    (Kind.SPEED, "maximum speed", ("maximum speed", "max speed", "max. speed", "maximal speed", "full speed", "top speed",
                                   "highest speed")),
)
