"""The one door between RefineChecker and the rules parser's code.

RefineChecker needs four things the parser knows how to do: read a parse as actions (to check a
note's condition), write an action as a subtask sentence that reads back as that action, find noun
phrases (containers, devices, liquids, strainers) and read quantities. All of it goes through this
module, so that when the parser core changes (typed operations, items on every subtask, the shared
quantity reader) only this file follows.

- `view(draft)`: every action of the parse, with the step it belongs to. When every subtask carries
  its items (the parser recorded them) those are used as they are; otherwise the text is read with
  the rules mapper, in context, exactly as ActSchema will read it.
- `render(actions)`: subtask sentences for new actions, in the parser's canonical phrasing (the
  rules package's renderer, `protoact.pipeline.rules.rendering`, which the parser itself uses).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

from protoact import quantities as _quantities
from protoact.pipeline.rules import lexicon as _lx
from protoact.pipeline.rules import mapper as _mapper
from protoact.pipeline.rules import phrasing as _ph
from protoact.pipeline.rules import rendering as _render
from protoact.quantities import Kind
from protoact.refine.draft import Draft

Action = dict[str, Any]

WORKSPACE = _mapper.WORKSPACE
MICROSCOPE_AREA = _mapper.MICROSCOPE_AREA
WASTE = _render.WASTE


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

render = _render.render


def repeat_sentence(first: int, last: int, total: int) -> str:
    return _ph.repeat(first, last, total)


def human_value(key: str, value: str) -> str:
    """A program value as the parser writes it in a sentence ("4mL" -> "4 mL")."""
    if key in ("amount", "volume"):
        return _ph.human_volume(value)
    return _render.human(key, value)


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
