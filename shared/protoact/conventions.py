"""Annotation conventions: every value (or item) a parser may write that the protocol text does not
state, in ONE table.

A convention has a name, says when it applies and what it adds. A parse applies the conventions of
the set the user chose (`--conventions biop2e|none`); every value a convention supplies is marked
`{"origin": "convention", "convention": <name>}` in the parse record's trace. With `none` nothing
from this table is applied: a value the text does not give is left out, or written symbolically
where the action space admits a symbolic amount ("appropriate volume"), and never made up.

The `biop2e` set is the annotation style of the BioP2E data set (the paper's benchmark): its gold
programs state a 2 mL volume where the protocol states none, a 300 g / 5 min centrifugation, 37 ℃
and 5% CO2 incubator settings, and so on. `bench` on BioP2E uses it.
"""

from __future__ import annotations

from dataclasses import dataclass

from protoact.errors import InputError


@dataclass(frozen=True)
class Convention:
    name: str
    applies: str  # when it applies (prose)
    adds: str  # what it adds (prose)
    kind: str  # the action-space value kind of the value it supplies ("" for a whole item)
    value: str  # the value it supplies ("" for a whole item)
    targets: tuple[str, ...]  # "<primitive>.<parameter>" it may supply ("*.<parameter>": any primitive)


CONVENTIONS: tuple[Convention, ...] = (
    Convention("default_volume", "a liquid is added, aspirated, seeded or transferred and the text states no volume",
               "a volume of 2 mL", "volume", "2mL", ("*.volume", "*.amount")),
    Convention("default_centrifuge_force", "a centrifugation states neither a force nor a speed",
               "a force of 300 g", "force", "300g", ("set_centrifuge.force",)),
    Convention("default_centrifuge_time", "a centrifugation states no duration",
               "a run time of 5 min (and the wait for it)", "duration", "5min", ("set_centrifuge.time", "wait_time.time")),
    Convention("incubator_temperature", "cells are cultured or incubated and the text states no temperature",
               "37 ℃ on the incubator", "temperature", "37℃", ("set_incubator.temp",)),
    Convention("incubation_device", "an incubation or culture step names no device and the text never names an incubator",
               "the incubator (put into / set / start / take out, and the wait, on the incubator)", "text", "incubator",
               ("*.device",)),
    Convention("incubator_co2", "cells are cultured or incubated in an incubator and the text states no CO2 level",
               "5% CO2 on the incubator", "percentage", "5%", ("set_incubator.CO2",)),
    Convention("default_wavelength", "an absorbance or viability reading states no wavelength",
               "a wavelength of 450 nm (CCK-8 / WST)", "wavelength", "450nm", ("*.wavelength",)),
    Convention("default_piece_size", "tissue is cut or minced and the text states no piece size",
               "pieces of 1 mm³", "size", "1mm³", ("cut_in_piece.volume", "*.size")),
    Convention("default_storage_volume", "cells are frozen into vials and the text states no volume per vial",
               "1 mL per vial", "volume", "1mL", ("cell_storage.volume",)),
    Convention("per_well_volume_96", "cells are seeded per well of a 96-well plate with no volume stated",
               "100 μL per well", "volume", "100μL", ("*.volume", "*.amount")),
    Convention("default_repeat", "a wash or rinse is said to be repeated with no count",
               "one extra pass (two in total)", "count", "1", ("repeat.count",)),
    Convention("default_checkpoint", "a block of subtasks has no stated condition before it",
               "the checkpoint 'previous subtasks completed' (a visual_state monitor)", "text", "previous subtasks completed",
               ("visual_state.observe",)),
    Convention("implicit_steps", "an operation needs steps the text leaves implicit (put into / set / start a device, "
               "take out, move to a centrifuge tube, check under the microscope, count before diluting)",
               "the implicit program items, each with the source of the sentence that needs it", "", "", ()),
    Convention("paper_parameters_only", "the text states a setting that only an optional field beyond the paper's "
               "parameters would carry (a wait's or a centrifuge run's temperature, a transfer's or a resuspension's "
               "volume, a shake's time or speed): BioP2E gold programs never write these",
               "nothing: such settings are left out of the program (with no convention they are written, each with "
               "its text span)", "", "", ()),
    # Names the planner gives to what the text leaves unnamed. They are written into Y0 as BioP2E's
    # annotations write them; with no conventions the faithful pass writes a name the text never gives
    # as an unnamed container / liquid / tool instead (faithful.py), so no parameter is listed here.
    Convention("default_vessel", "the container holding the material is not named (before the text names one)",
               "the container name 'culture dish'", "text", "culture dish", ()),
    Convention("default_medium", "a liquid is added, removed or used to dilute, the text names none, and no medium "
               "or earlier liquid is known", "the liquid name 'culture medium'", "text", "culture medium", ()),
    Convention("default_wash_liquid", "a wash or a filter rinse names no liquid and no liquid was used before",
               "the liquid name 'PBS'", "text", "PBS", ()),
    Convention("default_filter_tool", "a filtration names no strainer, mesh or filter", "the tool name 'cell strainer'",
               "text", "cell strainer", ()),
    Convention("default_storage_vials", "cells are aliquoted for freezing and the text names no vial",
               "the container name 'cryovials'", "text", "cryovials", ()),
    Convention("default_seed_plate", "cells are seeded and the text names no plate or dish",
               "the container name 'culture plate'", "text", "culture plate", ()),
    Convention("default_solid", "tissue is cut, discarded or moved and the text names no piece of it",
               "the name 'tissue' ('tissue pieces' for pieces moved)", "text", "tissue", ()),
    Convention("default_well_reagent", "a liquid is added to wells, the text names none and the cells were not diluted "
               "for it", "the liquid name 'reagent'", "text", "reagent", ()),
    Convention("default_gradient_solute", "a serial (gradient) dilution is made", "the solute name 'test substance'",
               "text", "test substance", ()),
)

SETS: dict[str, tuple[str, ...]] = {
    "biop2e": tuple(c.name for c in CONVENTIONS),
    "none": (),
}

_BY_NAME = {c.name: c for c in CONVENTIONS}


def check_set(name: str) -> str:
    if name not in SETS:
        raise InputError(f"unknown conventions {name!r}; choose one of: {', '.join(SETS)}")
    return name


def value(name: str) -> str:
    """The value a convention supplies (what the planner writes when it applies)."""
    return _BY_NAME[name].value


def get(name: str) -> Convention:
    return _BY_NAME[name]


def explaining(primitive: str, parameter: str, written: str, chosen: str | None, same: callable | None = None) -> Convention | None:  # type: ignore[valid-type]
    """The convention of the chosen set (None: of any set) that supplies `written` for this parameter, or
    None. `same(kind, a, b)` compares two values (default: equal after removing spaces)."""
    for c in CONVENTIONS:
        if (chosen is not None and c.name not in SETS.get(chosen, ())) or not c.kind:
            continue
        if f"{primitive}.{parameter}" not in c.targets and f"*.{parameter}" not in c.targets:
            continue
        if (same(c.kind, c.value, written) if same else c.value == written.replace(" ", "")):
            return c
    return None


def describe() -> str:
    """The table as text (for `--help` and the docs)."""
    return "\n".join(f"{c.name}: when {c.applies}; adds {c.adds}" for c in CONVENTIONS)


def apply(backend: object, name: str) -> object:
    """Set the conventions of a backend that has any (the rules backend, the rules part of hybrid)."""
    check_set(name)
    for target in (backend, getattr(backend, "rules", None)):
        if target is not None and hasattr(target, "conventions"):
            target.conventions = name  # type: ignore[attr-defined]
    return backend
