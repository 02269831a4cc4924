"""ActSchema for the rules backend: map intermediate-representation TEXT (Y1) to an action program.

It reads only the text of the monitor conditions and subtasks, so it works on Y1 written by this
backend (canonical phrasing, see `phrasing.py`), on gold-style annotations and on Y1 a reviewer has
edited. Each subtask sentence goes through an ordered list of small named rules (`SUBTASK_RULES`);
the first rule that recognises it emits zero or more actions. A few conventions need context
across subtasks (trypan-blue counting and mesh filtration collapse into one coarse action; a
`repeat` names the first action of the subtask it jumps back to), which `MapperState` carries.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

from protoact import conventions as _conv
from protoact.ir import IntermediateParse
from protoact.nlp import fastre as re  # re, with its module-level calls cached and guarded (same answers)
from protoact.nlp.guarded import guarded
from protoact.pipeline.rules import lexicon as lx
from protoact.pipeline.rules import quantities as q

DEFAULT_VOLUME = _conv.value("default_volume")
DEFAULT_TEMP = _conv.value("incubator_temperature")
DEFAULT_CO2 = _conv.value("incubator_co2")
WORKSPACE = "workspace"
MICROSCOPE_AREA = "microscopic observation area"

Action = dict[str, Any]


@dataclass
class MapperState:
    """What the mapper remembers while it walks the subtasks of one program."""

    vessel: str | None = None  # the container most recently acted on
    tube: str | None = None  # the most recent centrifuge tube / suspension holder
    plate: str | None = None
    last_aspirated: tuple[str, str] | None = None  # (liquid, amount) held in the pipette
    locations: dict[str, str] = field(default_factory=dict)  # container -> where it is
    running_device: str | None = None  # device started at the end of the previous subtasks
    first_action_of: dict[int, str] = field(default_factory=dict)  # subtask number -> first action name
    seen_actions: list[str] = field(default_factory=list)
    pending_filter: dict[str, str] = field(default_factory=dict)
    counting: bool = False
    last_filter: str | None = None
    warnings: list[str] = field(default_factory=list)

    def touch(self, container: str | None) -> None:
        if container:
            self.vessel = container
            low = container.lower()
            if ("tube" in low and "centrifuge" in low) or "tube" in low:
                self.tube = container
            if "plate" in low:
                self.plate = container


@dataclass(frozen=True)
class Sub:
    """One subtask as the rules see it."""

    number: int
    text: str
    low: str
    monitor: str  # the block's monitor text (for densities stated there)


Rule = Callable[[Sub, MapperState], list[Action] | None]

# ---------------------------------------------------------------------------- helpers

_WASTE = re.compile(r"\bwaste\b|\bdiscard", re.I)


def _strip_pipette_preamble(text: str) -> str:
    text = re.sub(r"^\s*(?:replace|change) the (?:pipette )?tip[.,;]?\s*", "", text, flags=re.I)
    return text


def _from_container(text: str) -> str | None:
    return lx.container_after(text, ("from", "out of", "in"))


def _into_container(text: str) -> str | None:
    return lx.container_after(text, ("into", "to", "onto", "in", "inside"))


def _liquid_of(sub: Sub) -> str | None:
    """The liquid being aspirated/added: "aspirate 2 mL of PBS" -> PBS; "aspirate the medium" -> medium."""
    text = sub.text
    m = re.search(r"(?:\d+(?:\.\d+)?\s*(?:mL|ml|μL|µL|uL|L)|\b[VXY]\s*mL|an appropriate volume|appropriate amount|"
                  r"equal volume|volume)\s+of\s+", text)
    if m:
        return lx.liquid_after(text, m.end())
    m = re.search(r"\b(?:aspirate|add|draw|take up|pipette)\s+(?:up\s+)?(?:the\s+|all\s+(?:the\s+)?|some\s+)?", text, re.I)
    if m:
        return lx.liquid_after(text, m.end())
    return None


def _amount(sub: Sub) -> str:
    return q.find_volume(sub.text) or DEFAULT_VOLUME


_rx = lru_cache(maxsize=None)(lambda pattern, flags=0: guarded(re.compile(pattern, flags)))  # cheaper per call than re.search's own cache lookup


def _has(sub: Sub, *patterns: str) -> bool:
    return any(_rx(p).search(sub.low) for p in patterns)


def _suspension_source(sub: Sub, state: MapperState) -> str:
    src = _from_container(sub.text) or state.tube or state.vessel or "centrifuge tube"
    return src


# ---------------------------------------------------------------------------- subtask rules
# Each rule: (Sub, MapperState) -> list of actions if it recognises the subtask, else None.


def rule_repeat(sub: Sub, state: MapperState) -> list[Action] | None:
    """ "Repeat Subtasks 8-10 for a total of 3 times" -> repeat(back=<first action of 8>, count=2)."""
    m = re.search(r"\brepeat(?:ing)?\s+(?:the\s+)?(?:subtasks?|steps?)\s+(\d+)\s*(?:[-–—~]|to|through)\s*(\d+)", sub.low)
    if not m:
        m1 = re.search(r"\brepeat(?:ing)?\s+(?:the\s+)?(?:subtasks?|steps?)\s+(\d+)\b", sub.low)
        if not m1:
            return None
        first = int(m1.group(1))
    else:
        first = int(m.group(1))
    back = state.first_action_of.get(first)
    if back is None:
        back = state.seen_actions[-1] if state.seen_actions else None
    if back is None:
        state.warnings.append(f"subtask {sub.number}: repeat names subtasks before any action; dropped")
        return []
    extra = re.search(r"(\d+|one|two|three|four|five)\s+(?:more|additional|further)\s+times?", sub.low)
    words = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5}
    if extra:
        count = int(words.get(extra.group(1), extra.group(1)))
    else:
        total = q.repeat_total(sub.low.split("subtask", 1)[-1]) or _total_number(sub.low)
        count = max(1, (total or 2) - 1)
    return [{"action": "repeat", "back": back, "count": str(count)}]


def _total_number(low: str) -> int | None:
    m = re.search(r"total of (\d+|one|two|three|four|five|six)\b", low)
    if not m:
        m = re.search(r"\b(\d+|two|three|four|five|six)\s+(?:times|washes|rinses|cycles)\b", low)
    if not m:
        return None
    words = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6}
    return int(words.get(m.group(1), m.group(1)))


def rule_cell_counting(sub: Sub, state: MapperState) -> list[Action] | None:
    """The trypan-blue counting sequence (sample, stain, load chamber, count) -> one count action."""
    is_count = _has(sub, r"trypan", r"hemocytometer|haemocytometer|counting chamber|cell counter",
                    r"\bcount(?:ing)? (?:the )?(?:viable|live|cells|number)")
    is_sample = (re.search(r"\b10\s*(?:μl|µl|ul)\b", sub.low) and _has(sub, r"cell suspension|cells")
                 and _has(sub, r"empty|test tube|ep tube|tube"))
    if not (is_count or (is_sample and not state.counting)):
        return None
    if state.counting:
        return []
    state.counting = True
    source = state.tube or state.vessel or "centrifuge tube"
    if is_sample and not is_count:
        src = _from_container(sub.text)
        if src and "empty" not in src.lower() and "test" not in src.lower():
            source = src
    return [{"action": "count_cells_trypan_blue", "source": source}]


def rule_filter(sub: Sub, state: MapperState) -> list[Action] | None:
    """Mesh filtration: install the strainer on a tube, aspirate the suspension, dispense it onto the
    strainer -> one filter_cell_suspension; a one-sentence "filter X through Y into Z" too."""
    tool = lx.filter_tool(sub.text)
    low = sub.low
    if tool and re.search(r"\b(?:install|mount|place|put|set up|assemble|fit)\b", low) and not _has(sub, r"suspension|rinse|wash"):
        target = lx.first_container(sub.text) or state.tube or "centrifuge tube"
        state.pending_filter = {"filter_tool": tool, "target": target}
        state.last_filter = tool
        return []
    if state.pending_filter and re.search(r"\baspirate\b", low) and not re.search(r"\bdispense|\badd\b", low) \
            and _has(sub, r"suspension|digest|mixture|liquid|filtrate"):
        state.pending_filter["source"] = _from_container(sub.text) or state.vessel or "culture dish"
        return []
    if tool and _has(sub, r"dropwise|filtrat|\bfilter(?:ed)?\b|through") and _has(sub, r"suspension|digest|mixture|liquid|filtrate|cells") \
            and not _has(sub, r"rinse|wash|inner surface"):
        pf = state.pending_filter
        source = pf.get("source") or _from_container(sub.text) or state.vessel or "culture dish"
        target = pf.get("target") or lx.container_after(sub.text, ("into", "in")) or state.tube or "centrifuge tube"
        state.pending_filter = {}
        state.last_filter = tool
        state.touch(target)
        state.tube = target
        return [{"action": "filter_cell_suspension", "source": source, "filter_tool": pf.get("filter_tool", tool),
                 "target": target}]
    return None


def rule_rinse_filter(sub: Sub, state: MapperState) -> list[Action] | None:
    """Rinsing the inner surface of a strainer -> (aspirate) + dispense(place=the inner surface of F)."""
    tool = lx.filter_tool(sub.text)
    if not (tool or state.last_filter) or not _has(sub, r"inner surface|rinse|wash") or not _has(sub, r"strainer|screen|mesh|filter|sieve"):
        return None
    tool = tool or state.last_filter
    out: list[Action] = []
    amount = q.find_volume(sub.text)
    if re.search(r"\baspirate\b", sub.low):
        liquid = _liquid_of(sub) or "wash solution"
        amount = amount or DEFAULT_VOLUME
        out.append({"action": "aspirate", "object": liquid, "amount": amount})
        state.last_aspirated = (liquid, amount)
    amount = amount or (state.last_aspirated[1] if state.last_aspirated else DEFAULT_VOLUME)
    out.append({"action": "dispense", "place": f"the inner surface of {tool}", "amount": amount})
    return out


def rule_centrifuge(sub: Sub, state: MapperState) -> list[Action] | None:
    low = sub.low
    if not re.search(r"^(?:then\s+)?centrifuge\b|\bcentrifuge\b(?!\s+(?:tubes?|bottles?|vials?|flasks?|cups?|buckets?|containers?|conicals?|rotors?)\b)", low):
        return None
    if re.search(r"\b(?:set|program|adjust)\b", low) and (q.find_force(sub.text) or q.find_speed(sub.text) or q.find_duration(sub.text)):
        action: Action = {"action": "set_centrifuge"}
        force, speed = q.find_force(sub.text), q.find_speed(sub.text)
        if force:
            action["force"] = force
        elif speed:
            action["speed"] = speed
        else:
            action["force"] = _conv.value("default_centrifuge_force")
            state.warnings.append(f"subtask {sub.number}: no centrifugal force or speed; assumed 300g")
        action["time"] = q.find_duration(sub.text) or _conv.value("default_centrifuge_time")
        return [action]
    if re.search(r"\b(?:start|run|switch on|turn on|close the lid and start)\b", low) and not re.search(r"\b(?:place|put|load|insert)\b", low):
        state.running_device = "centrifuge"
        return [{"action": "start_device", "device": "centrifuge"}]
    if re.search(r"\b(?:remove|take|lift|retrieve|unload)\b", low) and re.search(r"\bfrom\b|\bout\b", low):
        tube = lx.first_container(sub.text) or state.tube or "centrifuge tube"
        state.touch(tube)
        state.locations[tube] = WORKSPACE
        return [{"action": "take_out_centrifuge", "object": tube}]
    if re.search(r"\b(?:place|put|load|insert|seat|transfer)\b", low):
        tube = lx.first_container(sub.text) or state.tube or "centrifuge tube"
        state.touch(tube)
        state.tube = tube
        state.locations[tube] = "centrifuge"
        return [{"action": "put_into_centrifuge", "object": tube}]
    return None


def rule_incubator(sub: Sub, state: MapperState) -> list[Action] | None:
    low = sub.low
    if "incubator" not in low:
        return None
    if re.search(r"\b(?:set|program|adjust)\b", low) and not re.search(r"\b(?:place|put)\b", low):
        return [{"action": "set_incubator", "CO2": q.find_co2(sub.text) or DEFAULT_CO2,
                 "temp": q.find_temperature(sub.text) or DEFAULT_TEMP}]
    if re.search(r"\b(?:start|switch on|turn on|begin)\b", low) and not re.search(r"\b(?:place|put|remove)\b", low):
        state.running_device = "incubator"
        return [{"action": "start_device", "device": "incubator"}]
    if re.search(r"^(?:\w+\s+){0,2}?(?:move|carry|bring)\b", low) and re.search(r"from the incubator", low):
        obj = lx.first_container(sub.text) or state.vessel or "culture dish"
        state.touch(obj)
        state.locations[obj] = WORKSPACE
        return [{"action": "transfer", "object": obj, "source": "incubator", "target": WORKSPACE}]
    if re.search(r"\b(?:remove|take|retrieve|lift)\b", low) and re.search(r"\bfrom\b|\bout\b", low):
        obj = lx.first_container(sub.text) or state.vessel or "culture flask"
        state.touch(obj)
        state.locations[obj] = MICROSCOPE_AREA if "microscop" in low else WORKSPACE
        return [{"action": "take_out_incubator", "object": obj}]
    if re.search(r"\b(?:place|put|return|transfer|move|insert)\b", low):
        obj = lx.first_container(sub.text) or state.vessel or "culture flask"
        state.touch(obj)
        state.locations[obj] = "incubator"
        return [{"action": "put_into_incubator", "object": obj}]
    return None


_DEVICE_SETTING = {"temp": q.find_temperature, "time": q.find_duration, "speed": q.find_speed,
                   "force": q.find_force, "CO2": q.find_co2, "wavelength": q.find_wavelength}


_BETWEEN = re.compile(r"^(?:take|remove|retrieve)\s+(?:all\s+)?(?:the\s+)?(.+?)\s+from\s+(?:the\s+|an?\s+)?(.+?)\s+and\s+(?:immediately\s+)?"
                      r"(?:transfer|move|place|put)\s+(?:it|them)\s+(?:to|into|in)\s+(?:the\s+|an?\s+)?(.+?)\.?$", re.I)


def rule_container_between_places(sub: Sub, state: MapperState) -> list[Action] | None:
    """ "Take the cryovial from the storage tank and transfer it to the thawing device": one move of a
    container from one place to another (not the workspace, which the device rules handle)."""
    m = _BETWEEN.match(sub.text.strip())
    if not m or re.search(r"work ?(?:space|area|bench)|observation area|microscope|waste", m.group(3), re.I):
        return None
    if re.search(r"suspension|supernatant|medium|solution|pellet", m.group(1), re.I):
        return None
    obj, source, target = lx.clean_name(m.group(1)), lx.clean_name(m.group(2)), lx.clean_name(m.group(3))
    state.locations[obj] = target
    state.touch(obj)
    return [{"action": "transfer", "object": obj, "source": source, "target": target}]


def rule_general_device(sub: Sub, state: MapperState) -> list[Action] | None:
    """Shakers, water baths and other devices: put into / set / start / take out."""
    device = None
    for _, name in lx.devices(sub.text):
        if name not in ("centrifuge", "incubator"):
            device = name
            break
    if device is None:
        return None
    low = sub.low
    if re.search(r"\b(?:set|program|adjust)\b", low) and not re.search(r"\b(?:place|put)\b", low):
        action: Action = {"action": "set_device", "device": device}
        for key, fn in _DEVICE_SETTING.items():
            value = fn(sub.text)
            if value:
                action[key] = value
        return [action]
    if re.search(r"\b(?:start|switch on|turn on|run)\b", low) and not re.search(r"\b(?:place|put|remove)\b", low):
        state.running_device = device
        return [{"action": "start_device", "device": device}]
    if re.search(r"\b(?:remove|take|retrieve|lift)\b", low) and re.search(r"\bfrom\b|\bout\b", low):
        obj = lx.first_container(sub.text) or state.vessel or "flask"
        state.touch(obj)
        return [{"action": "take_out_device", "device": device, "object": obj}]
    if re.search(r"\b(?:place|put|insert|transfer|move|immerse|load)\b", low):
        obj = lx.first_container(sub.text) or state.vessel or "flask"
        state.touch(obj)
        return [{"action": "put_into_device", "device": device, "object": obj}]
    return None


def rule_measure(sub: Sub, state: MapperState) -> list[Action] | None:
    if not _has(sub, r"absorbance|optical density|\bod\b|microplate reader|plate reader|viability"):
        return None
    if not _has(sub, r"measure|read|detect|determin|calculat"):
        return None
    obj = lx.first_container(sub.text) or state.plate or state.vessel or "96-well plate"
    return [{"action": "measure_cell_viability", "object": obj, "wavelength": q.find_wavelength(sub.text) or _conv.value("default_wavelength")}]


def rule_microscope(sub: Sub, state: MapperState) -> list[Action] | None:
    low = sub.low
    if not re.search(r"microscop(?!e\s+slides?\b)", low):
        return None
    obj = lx.first_container(sub.text) or state.vessel or "culture dish"
    out: list[Action] = []
    moves = re.search(r"\b(?:move|place|transfer|bring|put)\b", low) and re.search(r"observation area|microscope stage|under (?:a|the) microscope", low)
    if moves and not re.search(r"\bobserve|examine|check|inspect|determine\b", low) and "hemocytometer" not in low:
        source = state.locations.get(obj, WORKSPACE)
        state.locations[obj] = MICROSCOPE_AREA
        state.touch(obj)
        return [{"action": "transfer", "object": obj, "source": source, "target": MICROSCOPE_AREA}]
    if moves:
        source = state.locations.get(obj, WORKSPACE)
        if source != MICROSCOPE_AREA:
            out.append({"action": "transfer", "object": obj, "source": source, "target": MICROSCOPE_AREA})
        state.locations[obj] = MICROSCOPE_AREA
    state.touch(obj)
    out.append({"action": "microscopic_observe", "object": obj})
    return out


_SET_DOWN = re.compile(r"^Pick up (?:the )?(?P<obj>.+?) and set (?:it|them) down (?:on|onto|in|into|inside|to) (?:the )?(?P<place>.+?)\.$")


def rule_pick_and_place(sub: Sub, state: MapperState) -> list[Action] | None:
    """A solid set down somewhere ("place the tube on ice") -> pick_and_place(object, place)."""
    m = _SET_DOWN.match(sub.text.strip())
    if not m:
        return None
    obj, place = m.group("obj"), m.group("place")
    state.locations[obj] = place
    state.touch(obj)
    return [{"action": "pick_and_place", "object": obj, "place": place}]


def rule_move_vessel(sub: Sub, state: MapperState) -> list[Action] | None:
    """Moving a container (not a liquid) between places: transfer(object, source, target)."""
    low = sub.low
    if not re.search(r"^(?:\w+\s+){0,3}?(?:move|place|bring|return|carry|take|put|transfer)\b", low):
        return None
    if _has(sub, r"suspension|liquid|medium|solution|supernatant|filtrate|mixture") and not _has(sub, r"containing"):
        return None
    if re.search(r"work ?(?:area|space|bench)|bench|workspace|clean bench|biosafety cabinet|hood", low):
        obj = lx.first_container(sub.text) or state.vessel or "culture dish"
        off = re.search(r"\boff\s+(?:the\s+)?(.+?)\s+and\s+move\b", sub.text, re.I)  # "take the tube off the magnet and move it ..."
        source = lx.clean_name(off.group(1)) if off else state.locations.get(obj)
        if source is None:
            source = "incubator" if re.search(r"\bcells?\b", low) and re.search(r"cultur|incubat", sub.monitor.lower()) else WORKSPACE
        if source == WORKSPACE and not re.search(r"\bfrom\b", low):
            source = state.locations.get(obj, source)
        state.locations[obj] = WORKSPACE
        state.touch(obj)
        return [{"action": "transfer", "object": obj, "source": source, "target": WORKSPACE}]
    return None


def rule_transfer_solid(sub: Sub, state: MapperState) -> list[Action] | None:
    """Tissue pieces or other solids moved with forceps (or a discarded organ) -> transfer."""
    low = sub.low
    if not re.search(r"\b(?:transfer|move|place|put|discard)\b", low):
        return None
    if not lx.TISSUE_RE.search(low) or _has(sub, r"pipette to|suspension|supernatant"):
        return None
    if "pellet" in low:
        return None
    m = re.search(r"\b(?:transfer|move|place|put|discard)\s+(?:the\s+)?(.+?)(?:\s+(?:from|into|to|onto|in)\b|[,.]|$)", sub.text, re.I)
    obj = lx.clean_name(m.group(1)) if m else "tissue pieces"
    source = lx.container_after(sub.text, ("from",)) or WORKSPACE
    if re.search(r"\bwaste\b", low):
        target = "waste container"
    else:
        target = lx.container_after(sub.text, ("into", "to", "onto", "in")) or WORKSPACE
    state.touch(target if target != "waste container" else source)
    return [{"action": "transfer", "object": obj, "source": source, "target": target}]


def rule_cut(sub: Sub, state: MapperState) -> list[Action] | None:
    if not re.search(r"\b(?:cut|mince|chop|dice)\b", sub.low):
        return None
    m = re.search(r"\b(?:cut|mince|chop|dice)\s+(?:the\s+)?(.+?)(?:\s+(?:into|to|with|using)\b|[,.]|$)", sub.text, re.I)
    target = lx.clean_name(m.group(1)) if m else "tissue"
    return [{"action": "cut_in_piece", "target": target, "volume": q.find_size(sub.text) or _conv.value("default_piece_size")}]


def rule_gradient_dilution(sub: Sub, state: MapperState) -> list[Action] | None:
    if not _has(sub, r"serial(?:ly)? dilut|gradient dilut|concentration gradient|series of concentrations"):
        return None
    if _has(sub, r"each well|to the wells"):
        return None
    m = re.search(r"(?:dilute|dilution of)\s+(?:the\s+)?(.+?)\s+(?:with|in|using)\s+(.+?)(?:[,.]|$)", sub.text, re.I)
    solute = lx.clean_name(m.group(1)) if m else "test substance"
    diluent = lx.clean_name(m.group(2)) if m else "culture medium"
    return [{"action": "gradient_dilution", "solute": solute, "diluent": diluent}]


def rule_add_to_plate(sub: Sub, state: MapperState) -> list[Action] | None:
    """Adding a reagent to every well of a multiwell plate."""
    if not _has(sub, r"each well|every well|all wells|per well|to the wells|into the wells"):
        return None
    if _has(sub, r"cell suspension|cells?\b.*\bseed|\bseed") :
        return None
    plate = lx.first_container(sub.text) or state.plate or "96-well plate"
    reagent = _liquid_of(sub) or "reagent"
    reagent = re.sub(r"\s+(?:at|of) the corresponding concentration$", "", reagent)
    state.touch(plate)
    return [{"action": "add_reagent_to_plate", "reagent": reagent, "plate": plate, "volume": _amount(sub)}]


def rule_discard(sub: Sub, state: MapperState) -> list[Action] | None:
    """Aspirating something to waste: supernatant -> discard_supernatant, anything else -> discard_medium."""
    low = sub.low
    to_waste = bool(re.search(r"\bwaste\b", low)) or re.search(r"\b(?:discard|remove|aspirate off|decant|pour off)\b", low) is not None
    if not to_waste:
        return None
    if re.search(r"\b(?:transfer|into the new|into another|into a new)\b", low) and not re.search(r"\bwaste\b", low):
        return None
    if re.search(r"\b(?:add|fill)\b", low) and not re.search(r"\bwaste\b", low):
        return None
    container = _from_container(sub.text) or lx.first_container(sub.text) or state.vessel or "culture dish"
    if container and "waste" in container.lower():
        container = state.vessel or "culture dish"
    if "supernatant" in low:
        state.touch(container)
        return [{"action": "discard_supernatant", "object": container}]
    if re.search(r"medium|media|solution|pbs|liquid|buffer|trypsin|wash|saline|hbss|gbss|hanks|enzyme|digest|reagent", low) or re.search(r"\bwaste\b", low):
        state.touch(container)
        return [{"action": "discard_medium", "object": container}]
    return None


def rule_dilution(sub: Sub, state: MapperState) -> list[Action] | None:
    """Adding a calculated volume (V mL) of medium to a suspension, or "dilute ... to <density>"."""
    low = sub.low
    symbolic = re.search(r"\b[vx]\s*ml\b", low) is not None
    # rule diluted_as_adjective: "transfer the diluted blood", "the diluted suspension" names a liquid
    # and "each sample dilution", "the 10-2 dilution" name ready-made liquids: only the verb dilutes
    # and "20 µL of dilute TE" names a dilute liquid (an adjective after "of" or an amount)
    dilute_word = any(not re.search(r"(?:\bof|\d\s*(?:[µμu]l|ml|l))\s+$", low[:m.start()])
                      for m in re.finditer(r"\bdilut(?:e|es|ing)\b|\bdiluted\s+(?:to|with|in|using)\b", low))
    if not (symbolic or dilute_word) or _has(sub, r"serial|gradient|\bseed(?:ed)?\s+(?:it|them|the|\d|an?|all|v)\b|each well"):
        return None
    if symbolic and re.search(r"cell suspension|suspension of", low) and not dilute_word:
        return None  # aspirating V mL of the suspension itself (a transfer / seed)
    target = _into_container(sub.text) or state.tube or state.vessel or "centrifuge tube"
    diluent = _liquid_of(sub) or "culture medium"
    if re.search(r"^(?:the\s+)?(?:cell suspension|cells)$", diluent, re.I):
        m = re.search(r"\b(?:with|in|using)\s+(.+?)(?:\s+to\b|[,.]|$)", sub.text, re.I)
        diluent = lx.clean_name(m.group(1)) if m else "culture medium"
    action: Action = {"action": "cell_dilution", "target": target, "diluent": diluent}
    density = q.find_density(sub.text) or q.find_density(sub.monitor)
    # rule dilution_symbolic_density: a dilution whose target density the protocol leaves unstated
    # still is a cell_dilution (the density is then the symbolic "target density")
    action["density"] = density or "target density"
    state.touch(target)
    return [action]


def rule_seed(sub: Sub, state: MapperState) -> list[Action] | None:
    low = sub.low
    if not (re.search(r"\bseed(?:ed|s)?\s+(?:it|them|the|\d+(?:\.\d+)?|an?|all|v|into|onto|in)\b|\bseeding (?:the|of|into)\b", low) or (re.search(r"\b(?:each|every) well\b", low) and re.search(r"suspension|cells", low))):
        return None
    plate = None
    for _, name in lx.containers(sub.text):
        if re.search(r"plate|flask|dish|well", name, re.I) and "centrifuge" not in name.lower():
            plate = name
    plate = plate or state.plate or "culture plate"
    source = _from_container(sub.text)
    if source is None or source == plate:
        source = state.tube or state.vessel or "centrifuge tube"
    volume = q.find_volume(sub.text) or DEFAULT_VOLUME
    state.touch(plate)
    return [{"action": "cell_seed", "source": source, "plate": plate, "volume": volume}]


def rule_storage(sub: Sub, state: MapperState) -> list[Action] | None:
    if not _has(sub, r"aliquot|cryovial|cryopreservation (?:tube|vial)|freezing (?:tube|vial)|cryotube|storage (?:tube|vial)"):
        return None
    if not _has(sub, r"suspension|cells|aliquot|dispense|transfer|distribut|split"):
        return None
    # rule reagent_into_vial_is_an_addition: "aspirate 10 µL of fixative and dispense it into the
    # cryovial" adds that reagent to what the vial holds; only cells (or an aliquot) are stored
    drawn = re.match(r"use a pipette to aspirate .+? of (?:the )?(.+?)(?: from .+?)? and dispense it into", sub.low)
    if drawn and not re.search(r"suspension|cells?\b|cultur|aliquot|sample", drawn.group(1)):
        return None
    # rule vial_as_source_is_no_storage: emptying a thawed cryovial into a tube is a transfer
    into = _into_container(sub.text)
    if into and not re.search(r"cryo|freez|storage|vial", into, re.I):
        return None
    container = None
    for _, name in lx.containers(sub.text):
        if re.search(r"cryo|freez|storage|vial", name, re.I):
            container = name
    container = container or "cryovials"
    source = state.tube or state.vessel or "centrifuge tube"
    src = _from_container(sub.text)
    if src and src != container:
        source = src
    return [{"action": "cell_storage", "source": source, "container": container, "volume": q.find_volume(sub.text) or _conv.value("default_storage_volume")}]


def rule_transfer_liquid(sub: Sub, state: MapperState) -> list[Action] | None:
    """Moving a cell suspension / supernatant / all the liquid from one container to another."""
    low = sub.low
    # rule whole_liquid_transfer: "transfer all the diluted blood", "the white cell layer / ring" are
    # liquids moved whole, whatever their name
    if not _has(sub, r"suspension|supernatant|all (?:the )?liquid|the liquid|mixture|filtrate|digest|cells|contents|upper layer|particles|"
                     r"\btransfer all (?:the )?[a-z]|\b(?:cell )?(?:layer|ring|band|interphase)\b"):
        return None
    if not re.search(r"\b(?:transfer|move|pour|dispense|add|collect|put|place|pipette)\b", low):
        return None
    found = lx.containers(sub.text)
    target = _into_container(sub.text)
    source = lx.container_after(sub.text, ("from",))
    if target is None or (source is not None and target == source and len(found) < 2):
        return None
    if re.search(r"\bdispense it back|back into the (?:same )?tube", low):
        return None
    # rule reagent_name_is_not_a_suspension: "aspirate 3 mL of digestion buffer" adds a reagent even
    # though its name contains a suspension-like word
    named = re.search(r"\baspirate\s+\d+(?:\.\d+)?\s*(?:ml|μl|µl|ul)\s+of\s+(?:the\s+)?(.+?)\s+(?:from|and)\b", low)
    if named and not re.search(r"suspension|supernatant|mixture|filtrate|cells|contents|layer|particles|cell fluid|liquid", named.group(1)):
        return None
    # rule measured_suspension_is_pipetting: "aspirate 4 mL of the cell suspension and add it to the
    # flask" pipettes a measured amount (aspirate + dispense); transfer_liquid moves all (or V mL) of it
    # (so is a measured reagent whose name only looks like a layer or mixture: "aspirate 3.5 mL of the
    # agar mixture", "2 mL of bottom layer solution"; a measured supernatant is moved by transfer_liquid)
    measured = re.search(r"\baspirate\s+\d+(?:\.\d+)?\s*(?:ml|μl|µl|ul)\s+of\s+(?:the\s+)?(.+?)(?:\s+(?:from|and)\b|$)", low)
    if measured and not re.search(r"\ball\b|\bentire\b", low) and (
            re.search(r"^(?:\w+\s+)?(?:cell suspension|suspension|cell fluid)", measured.group(1))
            or not re.search(r"suspension|supernatant|cells|filtrate|contents|digest|particles|liquid|phase", measured.group(1))):
        return None
    if source is None:
        others = [n for _, n in found if n != target]
        source = others[0] if others else (state.vessel if state.vessel != target else state.tube) or "culture dish"
    if source == target:
        return None
    src_name = source
    if "supernatant" in low and re.search(r"\ball (?:the )?supernatant|supernatant\b.*\b(?:transfer|into (?:a |the )?new)", low):
        src_name = f"supernatant in {source}"
    state.touch(target)
    if "tube" in target.lower():
        state.tube = target
    state.last_aspirated = None
    return [{"action": "transfer_liquid", "source": src_name, "target": target}]


def rule_resuspend(sub: Sub, state: MapperState) -> list[Action] | None:
    if not _has(sub, r"resuspen|re-suspen|pipett(?:e|ing) up and down|press and release|blow|pipetting process|triturat|homogeneous|uniform (?:cell )?suspension"):
        return None
    if re.search(r"\b\d+(?:\.\d+)?\s*(?:ml|μl|µl)\s+of\b", sub.low) and not _has(sub, r"press and release|up and down|pipetting process"):
        return None  # "resuspend the cells in 8 mL of medium" is an add first; handled by rule_add_and_resuspend
    obj = lx.first_container(sub.text) or state.tube or state.vessel or "centrifuge tube"
    state.touch(obj)
    return [{"action": "resuspension", "object": obj}]


def rule_add_and_resuspend(sub: Sub, state: MapperState) -> list[Action] | None:
    """ "Resuspend the cells in 8 mL of medium" -> aspirate + dispense + resuspension."""
    if not _has(sub, r"resuspen") or not re.search(r"\b\d+(?:\.\d+)?\s*(?:ml|μl|µl)\s+of\b", sub.low):
        return None
    liquid = _liquid_of(sub) or "culture medium"
    amount = _amount(sub)
    obj = lx.first_container(sub.text) or state.tube or state.vessel or "centrifuge tube"
    state.touch(obj)
    return [{"action": "aspirate", "object": liquid, "amount": amount}, {"action": "dispense", "place": obj, "amount": amount},
            {"action": "resuspension", "object": obj}]


def rule_shake(sub: Sub, state: MapperState) -> list[Action] | None:
    if not re.search(r"\b(?:shake|swirl|rock|agitate|tilt|invert|mix gently|gently mix)\b", sub.low):
        return None
    if re.search(r"\b(?:aspirate|add)\b", sub.low):
        return None
    obj = lx.first_container(sub.text) or state.vessel or "culture dish"
    state.touch(obj)
    return [{"action": "shake", "object": obj}]


def rule_aspirate_dispense(sub: Sub, state: MapperState) -> list[Action] | None:
    """Adding a liquid: aspirate <amount> of <liquid> (and dispense it into <container>)."""
    low = sub.low
    asp = re.search(r"\b(?:aspirate|draw|take up|pipette|add|pour|fill)\b", low)
    disp = re.search(r"\b(?:dispense|add|into|onto|to the|expel)\b", low)
    if not asp and not re.search(r"\bdispense\b", low):
        return None
    out: list[Action] = []
    amount = q.find_volume(sub.text)
    if asp:
        liquid = _liquid_of(sub) or "culture medium"
        amount = amount or DEFAULT_VOLUME
        out.append({"action": "aspirate", "object": liquid, "amount": amount})
        state.last_aspirated = (liquid, amount)
    if disp:
        place = _into_container(sub.text) or state.vessel
        if place is None:
            if not out:
                return None
        else:
            amount = amount or (state.last_aspirated[1] if state.last_aspirated else DEFAULT_VOLUME)
            out.append({"action": "dispense", "place": place, "amount": amount})
            state.touch(place)
    return out or None


SUBTASK_RULES: tuple[tuple[str, Rule], ...] = (
    ("repeat", rule_repeat),
    ("cell_counting", rule_cell_counting),
    ("filter", rule_filter),
    ("rinse_filter", rule_rinse_filter),
    ("centrifuge", rule_centrifuge),
    ("incubator", rule_incubator),
    ("container_between_places", rule_container_between_places),
    ("general_device", rule_general_device),
    ("measure", rule_measure),
    ("microscope", rule_microscope),
    ("cut", rule_cut),
    ("storage", rule_storage),
    ("gradient_dilution", rule_gradient_dilution),
    ("dilution", rule_dilution),
    ("seed", rule_seed),
    ("add_to_plate", rule_add_to_plate),
    ("discard", rule_discard),
    ("add_and_resuspend", rule_add_and_resuspend),
    ("resuspend", rule_resuspend),
    ("pick_and_place", rule_pick_and_place),
    ("move_vessel", rule_move_vessel),
    ("transfer_solid", rule_transfer_solid),
    ("transfer_liquid", rule_transfer_liquid),
    ("shake", rule_shake),
    ("aspirate_dispense", rule_aspirate_dispense),
)


def map_subtask(sub: Sub, state: MapperState) -> tuple[list[Action], str | None]:
    """Actions for one subtask and the name of the rule that produced them (None: unrecognised)."""
    text = _strip_pipette_preamble(sub.text)
    sub = Sub(sub.number, text, text.lower(), sub.monitor)
    if not re.search(r"trypan|hemocytometer|counting chamber|\b10\s*(?:μl|µl)", sub.low):
        state.counting = False
    for name, rule in SUBTASK_RULES:
        actions = rule(sub, state)
        if actions is not None:
            return actions, name
    return [], None


# ---------------------------------------------------------------------------- monitor rules

_SENTENCE = re.compile(r"(?<=[.;!?])\s+(?=[A-Z0-9])")
_AVAILABLE = re.compile(r"\b(?:is|are|have been|has been)\s+(?:available|prepared|ready|at hand|provided|on hand|in place)\b|"
                        r"\bavailable\b|\bprepared\b|\bready\b", re.I)


def _split_items(text: str) -> list[str]:
    parts = re.split(r",\s*(?:and\s+)?|\s+and\s+(?=(?:an?|the|\d|[A-Za-z]))", text)
    items = []
    for part in parts:
        part = lx.clean_name(part)
        part = re.sub(r"^(?:an?|the)\s+", "", part, flags=re.I)
        first = part.split(" ", 1)[0]
        if len(first) > 1 and first[0].isupper() and first[1:].islower():
            part = part[0].lower() + part[1:]
        if part:
            items.append(part)
    return items


def monitor_resources(sentence: str) -> list[str] | None:
    """ "DMEM and an empty centrifuge tube are available" -> ["DMEM", "empty centrifuge tube"]."""
    m = _AVAILABLE.search(sentence)
    if not m:
        return None
    subject = sentence[: m.start()].strip()
    rest = sentence[m.end():].strip(" .")
    subject = re.sub(r"^(?:healthy\s+|the following\s+(?:\w+\s+)?(?:are|is)?:?\s*)", "", subject, flags=re.I)
    items = _split_items(subject) if subject else []
    if rest and re.match(r"(?:and\s+)?(?:cultured|grown|maintained|suspended)\b", rest, re.I) and items:
        items[-1] = items[-1] + " " + re.sub(r"^and\s+", "", rest)
    if not items and rest:
        items = _split_items(re.sub(r"^(?:for|:)\s*", "", rest))
    return [i for i in items if i]


def _device_in(sentence: str) -> str | None:
    for _, name in lx.devices(sentence):
        return name
    return None


def monitor_wait(sentence: str, running: str | None) -> dict[str, str] | None:
    low = sentence.lower()
    time = q.find_duration(sentence)
    if not time:
        return None
    if not re.search(r"stand|incubat|cultur|treat|complet|digest|wait|elaps|passed|after|react|left|kept|rest|for|run|oper|soak|stain|allow", low):
        return None
    if re.search(r"\b(?:calculated|available|prepared)\b", low) and not re.search(r"for\s+\d", low):
        return None
    monitor: dict[str, str] = {"type": "wait_time", "time": time}
    device = _device_in(sentence)
    if device is None and running and re.search(r"cultur|incubat|complet|oper|run|shak|centrifug|bath", low):
        device = running
    if device is None and running and not re.search(r"stand|treat|react|rest|soak|stain", low):
        device = running
    if device:
        monitor["device"] = device
    return monitor


_DEVICE_STATE = re.compile(r"^(?:the\s+)?(.+?)\s+(?:has been|is)\s+(preheated|pre-warmed|prewarmed|precooled|pre-cooled)$|"
                           r"^(?:the\s+)?(.+?)\s+cycle\s+has\s+(?:been\s+)?completed$", re.I)


def monitor_device_state(sentence: str) -> dict[str, str] | None:
    """rule device_state_monitor: a device (not the centrifuge or incubator, whose runs are waits) that
    must be preheated, or whose preset cycle has ended: "The thawing device has been preheated." """
    m = _DEVICE_STATE.match(sentence.strip().rstrip("."))
    if not m:
        return None
    device = lx.clean_name(m.group(1) or m.group(3))
    if re.search(r"centrifug|incubator", device, re.I) or device.lower() not in {n.lower() for _, n in lx.devices(device)}:
        return None
    return {"type": "device_state", "device": device, "state": "finished" if m.group(3) else m.group(2).lower()}


def _concise_observation(sentence: str) -> str:
    s = sentence.strip().rstrip(".")
    s = re.sub(r"^(?:it is observed that|observation shows that|inverted microscopy shows that|microscopic observation shows that)\s+", "", s, flags=re.I)
    m = re.match(r"^(?:most of |all of |almost all of )?(?:the )?(.+?)\s+(?:has|have) been (?:almost completely |completely |mostly )?removed\b", s, re.I)
    if m:
        return f"{m.group(1)} removed"
    s = re.sub(r"\b(?:has|have) been\b", "", s)
    s = re.sub(r"\s{2,}", " ", s)
    return s.strip()


def map_monitor(text: str, running: str | None) -> list[dict[str, str]]:
    """Monitor items for one block's condition text, in the gold order: wait/visual first, then one
    resource_ready listing everything that must be at hand."""
    firsts: list[dict[str, str]] = []
    resources: list[str] = []
    for sentence in _SENTENCE.split(text.strip()):
        sentence = sentence.strip()
        if not sentence:
            continue
        # "X has been removed ..., and Y is available" inside one sentence
        parts = [sentence]
        m = re.search(r",\s*(?:and\s+)?(?=[^,]*\b(?:is|are) (?:available|prepared|ready)\b)", sentence)
        if m and re.search(r"\b(?:has|have|been|is|are|was|were)\b", sentence[: m.start()]):
            parts = [sentence[: m.start()], sentence[m.end():]]
        for part in parts:
            part = part.strip(" ,.")
            if not part:
                continue
            if (m := monitor_device_state(part)) is not None:
                firsts.append(m)
                continue
            if (m := monitor_wait(part, running)) is not None:
                firsts.append(m)
                continue
            res = monitor_resources(part)
            if res is not None and not re.search(r"\bcalculated\b", part, re.I):
                resources.extend(res)
                continue
            observe = _concise_observation(part)
            if observe:
                firsts.append({"type": "visual_state", "observe": observe})
    out = firsts
    seen: set[str] = set()
    unique = [r for r in resources if not (r.lower() in seen or seen.add(r.lower()))]
    if unique:
        out.append({"type": "resource_ready", "prepare": ", ".join(unique)})
    if not out:
        out.append({"type": "visual_state", "observe": text.strip().rstrip(".") or "ready"})
    return out


# ---------------------------------------------------------------------------- the whole program


def ir_to_program(ir: IntermediateParse) -> tuple[dict[str, Any], list[str], dict[str, Any]]:
    """(program, warnings, stats) for an intermediate parse."""
    state = MapperState()
    stages = []
    unrecognised: list[int] = []
    rule_hits: dict[str, int] = {}
    owners: list[list[int]] = []  # per stage: the subtask number each action was mapped from
    for block in ir.blocks:
        monitor = map_monitor(block.monitor, state.running_device)
        state.running_device = None
        actions: list[Action] = []
        owned: list[int] = []
        for sub in block.subtasks:
            emitted, rule = map_subtask(Sub(sub.number, sub.text, sub.text.lower(), block.monitor), state)
            if rule is None:
                unrecognised.append(sub.number)
                state.warnings.append(f"subtask {sub.number}: no rule recognised {sub.text[:80]!r}; it maps to no action")
            else:
                rule_hits[rule] = rule_hits.get(rule, 0) + 1
            if emitted:
                state.first_action_of.setdefault(sub.number, emitted[0]["action"])
                for a in emitted:
                    state.seen_actions.append(a["action"])
            elif state.seen_actions:
                # a subtask folded into a coarse action (counting, filtration) jumps back to it
                state.first_action_of.setdefault(sub.number, state.seen_actions[-1] if rule in ("filter", "cell_counting") and state.pending_filter == {} else "")
                if not state.first_action_of[sub.number]:
                    del state.first_action_of[sub.number]
            actions.extend(emitted)
            owned.extend([sub.number] * len(emitted))
        owners.append(owned)
        if not actions:
            if stages:
                # a block whose subtasks all fold into the next coarse action: keep its monitor
                stages.append({"monitor": monitor, "subtasks": []})
                continue
        stages.append({"monitor": monitor, "subtasks": actions})
    # fix up filter folding: subtasks that only set up a filtration pointed nowhere above
    stats = {"unrecognised_subtasks": unrecognised, "rule_hits": rule_hits, "owners": owners}
    return {"stages": stages}, state.warnings, stats



_last_mapped: tuple[Any, tuple[dict[str, Any], list[str], dict[str, Any]]] | None = None


def ir_to_program_shared(ir: IntermediateParse) -> tuple[dict[str, Any], list[str], dict[str, Any]]:
    """`ir_to_program(ir)`, computed once for consecutive calls on the same texts (ProtoRAG's itemise
    and ActSchema's assemble map the same Y0 text when no note changed it). The mapping reads only the
    monitor and subtask texts and numbers, so those are the key. The result is shared: read it, never
    change it."""
    global _last_mapped
    key = tuple((block.monitor, tuple((sub.number, sub.text) for sub in block.subtasks)) for block in ir.blocks)
    last = _last_mapped  # one read: another thread may replace it meanwhile
    if last is not None and last[0] == key:
        return last[1]
    result = ir_to_program(ir)
    _last_mapped = (key, result)
    return result
