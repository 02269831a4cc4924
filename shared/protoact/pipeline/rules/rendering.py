"""Sentences for complete actions: the parser's canonical subtask sentence for each action body.

`render(actions)` writes a run of program actions (dicts of the action space) as the subtask
sentences the rules parser writes for them, with the templates of `phrasing.py`, so that the mapper
reads each sentence back as the same action. The rules backend uses it to rewrite a Y0 line from its
items (`faithful.settle_text`); RefineChecker uses it for the subtasks a note adds
(`protoact.refine.compose`).
"""

from __future__ import annotations

from typing import Any

from protoact.pipeline.rules import lexicon as _lx
from protoact.pipeline.rules import phrasing as _ph
from protoact.pipeline.rules.mapper import MICROSCOPE_AREA, WORKSPACE

Action = dict[str, Any]

WASTE = "waste container"  # the place the mapper names as the target of a discarded solid (mapper.py)


def render(actions: list[Action]) -> list[tuple[str, list[Action]]]:
    """Subtask sentences for a run of new actions: [(sentence, the actions it stands for)]. An
    aspirate followed by its dispense is one subtask, as the parser writes it."""
    out: list[tuple[str, list[Action]]] = []
    i = 0
    while i < len(actions):
        a = actions[i]
        nxt = actions[i + 1] if i + 1 < len(actions) else None
        name = a["action"]
        if name == "aspirate" and nxt is not None and nxt["action"] == "dispense" and not is_inner_surface(nxt):
            out.append((_ph.add_liquid(a["amount"], a["object"], nxt["place"]), [a, nxt]))
            i += 2
            continue
        if name == "aspirate" and nxt is not None and nxt["action"] == "dispense" and is_inner_surface(nxt):
            tool = nxt["place"].removeprefix("the inner surface of ").strip()
            out.append((_ph.aspirate_only(a["amount"], a["object"]), [a]))
            out.append((_ph.rinse_filter(tool), [nxt]))
            i += 2
            continue
        out.extend(_render_one(a))
        i += 1
    return out


def is_inner_surface(a: Action) -> bool:
    return str(a.get("place", "")).startswith("the inner surface of")


def _render_one(a: Action) -> list[tuple[str, list[Action]]]:
    name = a["action"]
    one = [a]
    if name == "aspirate":
        return [(_ph.aspirate_only(a["amount"], a["object"]), one)]
    if name == "dispense":
        if is_inner_surface(a):
            return [(_ph.rinse_filter(a["place"].removeprefix("the inner surface of ").strip()), one)]
        return [(f"Dispense the liquid in the pipette into {_ph._the(a['place'])}.", one)]
    if name == "discard_supernatant":
        return [(_ph.discard_supernatant(a["object"]), one)]
    if name == "discard_medium":
        liquid = a.get("_liquid") or "culture medium"
        return [(_ph.discard_liquid(liquid, a["object"]), one)]
    if name == "resuspension":
        return [(_ph.resuspend(a["object"]), one)]
    if name == "shake":
        return [(_ph.shake(a["object"]), one)]
    if name == "put_into_centrifuge":
        return [(_ph.put_into(a["object"], "centrifuge"), one)]
    if name == "take_out_centrifuge":
        return [(_ph.take_out(a["object"], "centrifuge"), one)]
    if name == "set_centrifuge":
        return [(_ph.set_centrifuge(a.get("force"), a.get("speed"), a["time"]), one)]
    if name == "put_into_incubator":
        return [(_ph.put_into(a["object"], "incubator"), one)]
    if name == "take_out_incubator":
        return [(_ph.take_out(a["object"], "incubator"), one)]
    if name == "set_incubator":
        return [(_ph.set_incubator(a["temp"], a["CO2"]), one)]
    if name == "start_device":
        return [(_ph.start(a["device"]), one)]
    if name == "put_into_device":
        return [(_ph.put_into(a["object"], a["device"]), one)]
    if name == "take_out_device":
        return [(_ph.take_out(a["object"], a["device"]), one)]
    if name == "set_device":
        settings = [human(k, v) for k, v in a.items() if k not in ("action", "device")]
        return [(_ph.set_device(a["device"], settings), one)]
    if name == "microscopic_observe":
        return [(_ph.observe(a["object"]), one)]
    if name == "transfer":
        return [(_render_transfer(a), one)]
    if name == "transfer_liquid":
        what = a.get("_what") or "cell suspension"
        return [(_ph.transfer_suspension(what, a["source"], a["target"]), one)]
    if name == "filter_cell_suspension":
        return [(_ph.install_filter(a["filter_tool"], a["target"]), []),
                (_ph.aspirate_suspension(a["source"]), []),
                (_ph.filter_dropwise(a["filter_tool"]), one)]
    if name == "count_cells_trypan_blue":
        texts = _ph.counting(a["source"])
        return [(t, one if k == 0 else []) for k, t in enumerate(texts)]
    if name == "cell_dilution":
        density = a.get("density")
        return [(_ph.dilute(a["diluent"], a["target"], None if density == "target density" else density), one)]
    if name == "cell_seed":
        return [(_ph.seed(a["volume"], a["source"], a["plate"], per_well="well" in a["plate"].lower()), one)]
    if name == "add_reagent_to_plate":
        return [(_ph.add_to_wells(a["volume"], a["reagent"], a["plate"]), one)]
    if name == "measure_cell_viability":
        return [(_ph.measure(a["wavelength"], a["object"]), one)]
    if name == "cut_in_piece":
        return [(_ph.cut(a["target"], a["volume"]), one)]
    raise ValueError(f"no sentence form for the action {name!r}")


def _render_transfer(a: Action) -> str:
    obj, source, target = a["object"], a["source"], a["target"]
    if target == MICROSCOPE_AREA:
        if source == "incubator":
            return _ph.take_out_to_microscope(obj)
        return _ph.to_microscope(obj)
    if target == WORKSPACE:
        if source == MICROSCOPE_AREA:
            return _ph.back_to_workspace(obj)
        return _ph.to_workspace(obj, None if source == WORKSPACE else source)
    if target == WASTE or _lx.first_container(obj) is None:
        return _ph.transfer_solid(obj, None if source == WORKSPACE else source, target)
    return _ph.move_between(obj, source, target)


def human(key: str, value: str) -> str:
    """A program value of `key` as the parser writes it in a sentence ("5min" -> "5 min")."""
    if key == "time":
        return _ph.human_time(value)
    if key == "temp":
        return _ph.human_temp(value)
    if key == "force":
        return _ph.human_force(value)
    return value
