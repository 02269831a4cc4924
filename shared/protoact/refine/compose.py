"""The one door between RefineChecker and the rules parser's code.

RefineChecker needs four things the parser knows how to do: read a parse as actions (to check a
note's condition), write an action as a subtask sentence that reads back as that action, find noun
phrases (containers, devices, liquids, strainers) and read quantities. All of it goes through this
module, so that when the parser core changes (typed operations, items on every subtask, the shared
quantity reader) only this file follows.

- `view(draft)`: every action of the parse, with the step it belongs to. When every subtask carries
  its items (the parser recorded them) those are used as they are; otherwise the text is read with
  the rules mapper, in context, exactly as ActSchema will read it.
- `render(actions)`: subtask sentences for new actions, in the parser's canonical phrasing.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

from protoact import quantities as _quantities
from protoact.pipeline.rules import lexicon as _lx
from protoact.pipeline.rules import mapper as _mapper
from protoact.pipeline.rules import phrasing as _ph
from protoact.quantities import Kind
from protoact.refine.draft import Draft

Action = dict[str, Any]

WORKSPACE = _mapper.WORKSPACE
MICROSCOPE_AREA = _mapper.MICROSCOPE_AREA
WASTE = "waste container"


# ---------------------------------------------------------------------------- reading a parse

@dataclass(frozen=True)
class Act:
    """One action of the parse: its body, the step it comes from, and where it sits."""

    index: int
    step: int  # step id
    block: int
    body: dict[str, Any]
    then: dict[str, Any] | None = None  # for an aspirate: the dispense of the same subtask that empties it

    @property
    def name(self) -> str:
        return str(self.body.get("action", ""))

    def get(self, key: str) -> str:
        value = self.body.get(key)
        return "" if value is None else str(value)


@dataclass
class View:
    acts: list[Act] = field(default_factory=list)
    monitors: list[list[dict[str, Any]]] = field(default_factory=list)  # per block
    step_block: dict[int, int] = field(default_factory=dict)  # step id -> block index
    step_order: list[int] = field(default_factory=list)  # step ids in reading order
    unread: list[int] = field(default_factory=list)  # step ids no rule could read

    def of_step(self, step_id: int) -> list[Act]:
        return [a for a in self.acts if a.step == step_id]

    def steps_of(self, acts: list[Act]) -> list[int]:
        seen: list[int] = []
        for a in acts:
            if a.step not in seen:
                seen.append(a.step)
        return seen

    def block_acts(self, block: int) -> list[Act]:
        return [a for a in self.acts if a.block == block]

    def first_index_of_block(self, block: int) -> int:
        """Index of the first action at or after the start of `block` (len(acts) at the end)."""
        return next((a.index for a in self.acts if a.block >= block), len(self.acts))


def view(draft: Draft) -> View:
    steps = draft.steps()
    if steps and all(s.items is not None for s in steps) and all(b.monitor_items is not None for b in draft.blocks):
        out = _view_from_items(draft)
    else:
        out = _view_from_text(draft)
    acts = out.acts
    for k, a in enumerate(acts):
        if a.name == "aspirate" and k + 1 < len(acts) and acts[k + 1].name == "dispense" and acts[k + 1].step == a.step:
            acts[k] = Act(a.index, a.step, a.block, a.body, then=acts[k + 1].body)
    return out


def _view_from_items(draft: Draft) -> View:
    out = View()
    for b, block in enumerate(draft.blocks):
        out.monitors.append([dict(i.body) for i in block.monitor_items or ()])
        for step in block.steps:
            out.step_block[step.id] = b
            out.step_order.append(step.id)
            for item in step.items or ():
                out.acts.append(Act(len(out.acts), step.id, b, dict(item.body)))
    return out


def _view_from_text(draft: Draft) -> View:
    """The mapper's reading of the parse text, step by step (the loop of `mapper.ir_to_program`)."""
    ir = draft.to_ir()
    ids = [s.id for s in draft.steps()]
    out = View()
    state = _mapper.MapperState()
    k = 0
    for b, block in enumerate(ir.blocks):
        out.monitors.append(_mapper.map_monitor(block.monitor, state.running_device))
        state.running_device = None
        for sub in block.subtasks:
            step_id = ids[k]
            k += 1
            out.step_block[step_id] = b
            out.step_order.append(step_id)
            emitted, rule = _mapper.map_subtask(_mapper.Sub(sub.number, sub.text, sub.text.lower(), block.monitor), state)
            if rule is None:
                out.unread.append(step_id)
            if emitted:
                state.first_action_of.setdefault(sub.number, emitted[0]["action"])
                state.seen_actions.extend(a["action"] for a in emitted)
            elif state.seen_actions and rule in ("filter", "cell_counting") and state.pending_filter == {}:
                state.first_action_of.setdefault(sub.number, state.seen_actions[-1])
            for a in emitted:
                out.acts.append(Act(len(out.acts), step_id, b, a))
    return out


def monitor_of(text: str, running_device: str | None = None) -> list[dict[str, Any]]:
    return _mapper.map_monitor(text, running_device)


# ---------------------------------------------------------------------------- writing actions

def render(actions: list[Action]) -> list[tuple[str, list[Action]]]:
    """Subtask sentences for a run of new actions: [(sentence, the actions it stands for)]. An
    aspirate followed by its dispense is one subtask, as the parser writes it."""
    out: list[tuple[str, list[Action]]] = []
    i = 0
    while i < len(actions):
        a = actions[i]
        nxt = actions[i + 1] if i + 1 < len(actions) else None
        name = a["action"]
        if name == "aspirate" and nxt is not None and nxt["action"] == "dispense" and not _is_inner_surface(nxt):
            out.append((_ph.add_liquid(a["amount"], a["object"], nxt["place"]), [a, nxt]))
            i += 2
            continue
        if name == "aspirate" and nxt is not None and nxt["action"] == "dispense" and _is_inner_surface(nxt):
            tool = nxt["place"].removeprefix("the inner surface of ").strip()
            out.append((_ph.aspirate_only(a["amount"], a["object"]), [a]))
            out.append((_ph.rinse_filter(tool), [nxt]))
            i += 2
            continue
        out.extend(_render_one(a))
        i += 1
    return out


def _is_inner_surface(a: Action) -> bool:
    return str(a.get("place", "")).startswith("the inner surface of")


def _render_one(a: Action) -> list[tuple[str, list[Action]]]:
    name = a["action"]
    one = [a]
    if name == "aspirate":
        return [(_ph.aspirate_only(a["amount"], a["object"]), one)]
    if name == "dispense":
        if _is_inner_surface(a):
            return [(_ph.rinse_filter(a["place"].removeprefix("the inner surface of ").strip()), one)]
        return [(f"Dispense the liquid in the pipette into {_the(a['place'])}.", one)]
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
        settings = [_human(k, v) for k, v in a.items() if k not in ("action", "device")]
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


def repeat_sentence(first: int, last: int, total: int) -> str:
    return _ph.repeat(first, last, total)


def _human(key: str, value: str) -> str:
    if key == "time":
        return _ph.human_time(value)
    if key == "temp":
        return _ph.human_temp(value)
    if key == "force":
        return _ph.human_force(value)
    return value


def human_value(key: str, value: str) -> str:
    """A program value as the parser writes it in a sentence ("4mL" -> "4 mL")."""
    if key in ("amount", "volume"):
        return _ph.human_volume(value)
    return _human(key, value)


def _the(name: str) -> str:
    return name if re.match(r"^(?:the|a|an|each|every)\b", name, re.I) else f"the {name}"


# ---------------------------------------------------------------------------- monitor sentences

def wait_sentence(device: str, time: str, subject: str = "cells") -> str:
    return _ph.waited(subject, time, device)


def removed_sentence(liquid: str, container: str) -> str:
    return _ph.removed(liquid, container)


# ---------------------------------------------------------------------------- noun phrases

def containers(text: str) -> list[tuple[int, str]]:
    return _lx.containers(text)


def first_container(text: str) -> str | None:
    return _lx.first_container(text)


def container_after(text: str, words: tuple[str, ...]) -> str | None:
    return _lx.container_after(text, words)


def devices(text: str) -> list[tuple[int, str]]:
    return _lx.devices(text)


def filter_tool(text: str) -> str | None:
    return _lx.filter_tool(text)


def liquid_after(text: str, start: int) -> str | None:
    return _lx.liquid_after(text, start)


def clean_name(phrase: str) -> str:
    return _lx.clean_name(phrase)


# Reagent names reviewers use that the parser's word list lacks.
_MORE_LIQUIDS = re.compile(r"\b(?:d-?pbs|dulbecco|fcs|opti-?mem|tryple|versene|imdm|mccoy|leibovitz|l-15|hepes|saline|"
                           r"lysis|staining|wash buffer|permeabili[sz]ation|antibody|antibodies|beads|dye|stain)\b", re.I)


def is_liquid_word(text: str) -> bool:
    return _lx.is_liquid_word(text) or bool(_MORE_LIQUIDS.search(text))


TISSUE_WORDS = _lx.TISSUE_WORDS
FILTER_HEADS = _lx.FILTER_HEADS
GENERAL_DEVICES = _lx.DEVICE_HEADS


# ---------------------------------------------------------------------------- quantities
# Every quantity a note states is read with the project's one quantity reader (`protoact.quantities`),
# in the action space's spelling (2mL, 300g, 5min, 37℃).

def _first(text: str, kind: Kind) -> str | None:
    q = _quantities.first(text, kind)
    return q.canonical() if q is not None else None


def _all(text: str, kind: Kind) -> list[str]:
    return [c for q in _quantities.find(text, [kind]) if not q.attributive and (c := q.canonical())]


def duration_spans(text: str) -> list[tuple[int, int]]:
    """Where the text states durations (to rewrite one in place)."""
    return [tuple(q.span) for q in _quantities.find(text, [Kind.DURATION])]


def volume(text: str) -> str | None:
    return _first(text, Kind.VOLUME)


def volumes(text: str) -> list[str]:
    return _all(text, Kind.VOLUME)


def force(text: str) -> str | None:
    return _first(text, Kind.FORCE)


def speed(text: str) -> str | None:
    return _first(text, Kind.SPEED)


def duration(text: str) -> str | None:
    return _first(text, Kind.DURATION)


def durations(text: str) -> list[str]:
    return _all(text, Kind.DURATION)


def temperature(text: str) -> str | None:
    return _first(text, Kind.TEMPERATURE)


def co2(text: str) -> str | None:
    """A percentage that is the CO2 of an atmosphere ("5% CO2", "CO₂ 5%")."""
    for q in _quantities.find(text, [Kind.PERCENT]):
        a, b = q.span
        if re.match(r"\s*CO\s?[2₂]", text[b:], re.I) or re.search(r"CO\s?[2₂]\s*(?:concentration\s*)?(?:of|at|to|:)?\s*$", text[:a], re.I):
            return q.canonical()
    return None


def density(text: str) -> str | None:
    return _first(text, Kind.DENSITY)


def wavelength(text: str) -> str | None:
    return _first(text, Kind.WAVELENGTH)


def masses(text: str) -> list[tuple[float, str, tuple[int, int]]]:
    """Masses (value, unit, span) as written ("0.1 g", "250 mg")."""
    return [(q.value, q.unit, q.span) for q in _quantities.find(text, [Kind.MASS])]


def volume_ratio(text: str) -> tuple[float, str, float, str, tuple[int, int]] | None:
    """A volume per mass ("5 mL/g", "1 mL per 0.1 g"): (volume, unit, mass, mass unit, span)."""
    found = _quantities.find_quantities(text)
    for k, q in enumerate(found):
        if q.kind is not Kind.VOLUME:
            continue
        if q.per in ("g", "mg"):
            return q.value, q.unit, 1.0, q.per, q.span
        nxt = found[k + 1] if k + 1 < len(found) else None
        if nxt is not None and nxt.kind is Kind.MASS and re.fullmatch(r"\s*(?:/|per|for each|for every|for)\s*", text[q.span[1]:nxt.span[0]], re.I):
            return q.value, q.unit, nxt.value, nxt.unit, (q.span[0], nxt.span[1])
    return None


# the program parameter a quantity of each kind would be written in
PARAMETER_OF = {Kind.VOLUME: "amount", Kind.DURATION: "time", Kind.TEMPERATURE: "temp", Kind.FORCE: "force",
                Kind.SPEED: "speed", Kind.WAVELENGTH: "wavelength", Kind.DENSITY: "density", Kind.PERCENT: "CO2"}


def stated(text: str) -> list[tuple[str, str, str]]:
    """The amounts a text states that a program parameter could hold: (parameter, value, as written).
    Container sizes ("a 15 mL tube") and percentages in names ("10% FBS") are not amounts."""
    out = []
    for q in _quantities.find_quantities(text):
        key = PARAMETER_OF.get(q.kind)
        if key is None or q.attributive or (q.kind is Kind.PERCENT and co2(text[q.span[0]:q.span[1] + 6]) is None):
            continue
        value = q.canonical()
        if value:
            out.append((key, value, q.text))
    return out


def repeat_total(text: str) -> int | None:
    q = _quantities.first(text, Kind.COUNT)
    if q is None:
        return None
    try:
        return int(q.value)
    except (TypeError, ValueError):
        return None
