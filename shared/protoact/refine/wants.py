"""What a note asks for, in the action space's own terms.

A `Want` is a partially specified action: the primitive (and the primitives that would do as
well), plus the parameter values the note states. It can be *matched* against the actions of a
parse (is it there already?) and *built* into a complete action at a place in the parse, taking
the values the note leaves out from what the parse does just before that place (the tube in hand,
the last centrifuge setting), never from nowhere: a required value that neither the note nor the
context gives makes the build fail with the reason.

The rules note reader and the LLM both produce Wants; everything downstream is shared.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

from protoact.refine import compose
from protoact.refine.compose import MICROSCOPE_AREA, WASTE, WORKSPACE, Act, View

Action = dict[str, Any]

# Parameters whose values are quantities (compared by value, not by words).
QUANTITY_KEYS = {"amount", "volume", "time", "temp", "force", "speed", "CO2", "wavelength", "density", "count"}
# Words that name "some liquid" rather than a particular one.
_GENERIC_LIQUIDS = {"liquid", "solution", "the solution", "reagent", "wash liquid", "washing liquid", "wash solution",
                    "washing solution", "washing medium", "wash medium", "buffer"}
_MEDIUM_WORDS = re.compile(r"\b(?:medium|media|dmem|rpmi|mem|f12|f-12|imem|opti-mem|alpha-mem|α-mem|ham)\b", re.I)
_GENERIC_MEDIA = {"medium", "culture medium", "media", "growth medium", "complete medium", "fresh medium",
                  "fresh culture medium", "new medium", "the culture medium"}
_FILTER = re.compile(r"\b(?:strainer|screen|mesh|sieve|filter|gauze)\b")
_PLACES = {WORKSPACE, MICROSCOPE_AREA, WASTE, "incubator", "centrifuge"}


class BuildError(Exception):
    """A Want cannot be made into a complete action here (the reason is the message)."""


class AlreadyThere(BuildError):
    """A move to where the thing already is: nothing to do."""


@dataclass
class Want:
    action: str
    slots: dict[str, str] = field(default_factory=dict)  # values the note states
    alts: tuple[str, ...] = ()  # other primitives that do the same job
    label: str = ""  # how a reviewer would say it ("discard the supernatant")
    hints: dict[str, str] = field(default_factory=dict)  # wording for the sentence (the liquid discarded...)

    @property
    def names(self) -> tuple[str, ...]:
        return (self.action, *self.alts)

    def describe(self) -> str:
        return self.label or self.action.replace("_", " ")

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"action": self.action, **self.slots}
        if self.alts:
            d["or"] = list(self.alts)
        return d

    # ------------------------------------------------------------------ matching
    def matches(self, act: Act) -> bool:
        if act.name not in self.names:
            return False
        for key, wanted in self.slots.items():
            have = act.body.get(_alias(act.name, key))
            if have is None and key == "place" and act.then is not None:
                have = act.then.get("place")  # where an aspirated liquid goes is its dispense's place
            if have is None:
                continue  # the primitive has no such parameter: nothing to contradict
            if key == "source" and str(have) != WORKSPACE:
                continue  # where something comes from the parse tracks itself; a note words it its own way
            if not same_value(key, str(have), wanted):
                return False
        return True

    # ------------------------------------------------------------------ building
    def build(self, ctx: Context) -> list[Action]:
        """The complete action(s) this Want stands for at the place `ctx` describes."""
        builder = _BUILDERS.get(self.action)
        if builder is None:
            return [_complete(self)]
        return builder(self, ctx)


def _alias(action: str, key: str) -> str:
    return {("add_reagent_to_plate", "object"): "reagent", ("add_reagent_to_plate", "amount"): "volume",
            ("cell_dilution", "object"): "diluent"}.get((action, key), key)


# ---------------------------------------------------------------------------- comparing values

def normal_name(name: str) -> str:
    s = name.lower().replace("’", "'")
    s = re.sub(r"^(?:(?:the|a|an|new|fresh|same|clean|empty|sterile|another)\s+)+", "", s.strip())
    s = re.sub(r"\s+", " ", s).strip(" .,;")
    return s


def _head(name: str) -> str:
    words = re.findall(r"[\w²³%/-]+", normal_name(name))
    if not words:
        return ""
    w = words[-1]
    return w[:-1] if w.endswith("s") and len(w) > 3 and not w.endswith("ss") else w


# Words that say what kind of thing something is, not which one.
_GENERIC_WORDS = frozenset(["culture", "medium", "media", "solution", "buffer", "fresh", "complete", "warm", "cold", "pre-warmed", "prewarmed", "cell", "cells", "the", "a", "an", "of", "with", "containing", "supplemented", "and", "in", "new", "clean", "sterile", "empty", "original", "same", "wash", "washing"])


def _stem(word: str) -> str:
    return word[:-1] if word.endswith("s") and len(word) > 3 and not word.endswith("ss") else word


def same_name(have: str, wanted: str) -> bool:
    """Does `have` (a value in the parse) name the thing `wanted` (a note's wording) names? A note
    may name it more loosely ("the medium", "the tube"), but every word that says *which* one
    ("DMEM", "15 mL", "nylon") must be there."""
    h, w = normal_name(have), normal_name(wanted)
    if not w or h == w:
        return True
    if w in _GENERIC_LIQUIDS:
        return True
    if w in _GENERIC_MEDIA and _MEDIUM_WORDS.search(h):
        return True
    if w in h or h in w:
        return True
    hw = {_stem(x) for x in re.findall(r"[\w%/.-]+", h)}
    ww = {_stem(x) for x in re.findall(r"[\w%/.-]+", w)}
    hn, wn = {x for x in hw if re.match(r"\d", x)}, {x for x in ww if re.match(r"\d", x)}
    if hn and wn and not hn & wn:
        return False  # "15 mL tube" is not "50 mL tube"
    if _FILTER.search(h) and _FILTER.search(w):
        return True  # strainers are named by size and material in many ways
    distinctive = {x for x in ww - wn if x not in _GENERIC_WORDS}
    if distinctive:
        return distinctive <= hw or (len(distinctive) > 2 and len(distinctive & hw) >= len(distinctive) - 1)
    return bool(_head(w)) and _head(h) == _head(w)


def _number_unit(value: str) -> tuple[float, str] | None:
    m = re.match(r"^\s*(-?\d+(?:\.\d+)?)\s*(?:×\s*)?(.*?)\s*$", value.replace(",", ""))
    if not m:
        return None
    unit = m.group(2).lower().replace("µ", "μ").replace("°c", "℃").replace("rpm", "r/min").replace(" ", "")
    return float(m.group(1)), unit


_MINUTES = {"s": 1 / 60, "sec": 1 / 60, "min": 1.0, "h": 60.0, "d": 1440.0}


def same_value(key: str, have: str, wanted: str) -> bool:
    if key not in QUANTITY_KEYS:
        return same_name(have, wanted)
    a, b = _number_unit(have), _number_unit(wanted)
    if a is None or b is None:
        return normal_name(have) == normal_name(wanted)
    if key == "time" and a[1] in _MINUTES and b[1] in _MINUTES:
        return abs(a[0] * _MINUTES[a[1]] - b[0] * _MINUTES[b[1]]) < 1e-6  # 1 d is 24 h
    return abs(a[0] - b[0]) < 1e-9 and (a[1] == b[1] or not a[1] or not b[1])


# ---------------------------------------------------------------------------- context

@dataclass
class Context:
    """What the parse is doing just before a place: the values a new action can reuse."""

    vessel: str | None = None  # the container most recently worked on
    tube: str | None = None  # the most recent tube (what goes into a centrifuge)
    liquid_in_hand: str | None = None
    last: dict[str, Action] = field(default_factory=dict)  # last action of each primitive
    location: dict[str, str] = field(default_factory=dict)  # container -> where it is now
    device: str | None = None  # the last general-purpose device used
    filter_tool: str | None = None
    volumes: dict[str, str] = field(default_factory=dict)  # liquid -> the volume last added
    media: list[str] = field(default_factory=list)  # culture media named so far, latest last
    seen: list[str] = field(default_factory=list)  # containers named so far, latest last
    protocol: str = ""

    @classmethod
    def before(cls, view: View, index: int, protocol: str = "") -> Context:
        ctx = cls(protocol=protocol)
        for act in view.acts[:index]:
            ctx.observe(act.body)
        return ctx

    def observe(self, a: Action) -> None:
        name = a.get("action", "")
        self.last[name] = a
        for key in ("object", "place", "target", "source", "plate"):
            value = a.get(key)
            if not isinstance(value, str) or not _is_container(value):
                continue
            if key == "source" and name in ("transfer_liquid", "cell_seed", "filter_cell_suspension"):
                continue
            self.vessel = value
            if value in self.seen:
                self.seen.remove(value)
            self.seen.append(value)
            if "tube" in value.lower():
                self.tube = value
        if name in ("transfer_liquid", "filter_cell_suspension") and _is_container(a.get("target", "")):
            self.vessel = a["target"]
            if "tube" in a["target"].lower():
                self.tube = a["target"]
        for key in ("object", "diluent", "reagent"):
            liquid = a.get(key)
            if name in ("aspirate", "cell_dilution") and isinstance(liquid, str) and _MEDIUM_WORDS.search(liquid):
                self.media.append(liquid)
        if name == "aspirate":
            self.liquid_in_hand = a.get("object")
            if a.get("object") and a.get("amount"):
                self.volumes[normal_name(a["object"])] = a["amount"]
        if name in ("put_into_device", "set_device", "start_device", "take_out_device"):
            dev = a.get("device", "")
            if dev and dev not in ("centrifuge", "incubator"):
                self.device = dev
        if name == "filter_cell_suspension":
            self.filter_tool = a.get("filter_tool")
        where = {"put_into_incubator": "incubator", "take_out_incubator": WORKSPACE, "put_into_centrifuge": "centrifuge",
                 "take_out_centrifuge": WORKSPACE}.get(name)
        if where and a.get("object"):
            self.location[a["object"]] = where
        if name == "transfer" and a.get("object"):
            self.location[a["object"]] = a.get("target", WORKSPACE)
        if name in ("put_into_device", "take_out_device") and a.get("object"):
            self.location[a["object"]] = a.get("device", "") if name == "put_into_device" else WORKSPACE

    def known(self, name: str) -> str:
        """The parse's own name for a container a note names loosely ("the tube": "15 mL centrifuge tube")."""
        for have in reversed(self.seen):
            if normal_name(have) != normal_name(name) and same_name(have, name) and len(have) > len(name):
                return have
        return name

    def other_than(self, name: str) -> str | None:
        """The most recent container that is not `name`."""
        return next((c for c in reversed(self.seen) if not same_name(c, name)), None)

    def volume_of(self, liquid: str) -> str | None:
        key = normal_name(liquid)
        if key in self.volumes:
            return self.volumes[key]
        for k, v in reversed(list(self.volumes.items())):
            if same_name(k, liquid):
                return v
        return None


def _is_container(value: str) -> bool:
    if not value or value in _PLACES or value.startswith("the inner surface"):
        return False
    return compose.first_container(value) is not None


# ---------------------------------------------------------------------------- builders

def _need(w: Want, key: str, *fallbacks: str | None, what: str) -> str:
    if w.slots.get(key):
        return w.slots[key]
    for f in fallbacks:
        if f:
            return f
    raise BuildError(f"the note does not say which {what}, and the parse names none just before")


def _vessel(w: Want, ctx: Context, key: str = "object") -> str:
    return _need(w, key, ctx.vessel, what="container")


def _b_aspirate(w: Want, ctx: Context) -> list[Action]:
    liquid = _need(w, "object", None, what="liquid")
    if normal_name(liquid) in _GENERIC_MEDIA and ctx.media:
        liquid = ctx.media[-1]  # "the culture medium": the one the parse has been using
    amount = w.slots.get("amount") or ctx.volume_of(liquid) or "appropriate volume"
    place = w.slots.get("place") or ctx.vessel
    if place is None:
        raise BuildError(f"the note does not say where the {liquid} goes, and the parse names no container before it")
    return [{"action": "aspirate", "object": liquid, "amount": amount},
            {"action": "dispense", "place": place, "amount": amount}]


def _b_discard(w: Want, ctx: Context) -> list[Action]:
    a = {"action": w.action, "object": _vessel(w, ctx)}
    if w.action == "discard_medium" and w.hints.get("liquid"):
        a["_liquid"] = w.hints["liquid"]
    return [a]


def _b_object(w: Want, ctx: Context) -> list[Action]:
    return [{"action": w.action, "object": _vessel(w, ctx)}]


def _b_tube(w: Want, ctx: Context) -> list[Action]:
    return [{"action": w.action, "object": _need(w, "object", ctx.tube, ctx.vessel, what="tube")}]


def _b_set_centrifuge(w: Want, ctx: Context) -> list[Action]:
    last = ctx.last.get("set_centrifuge", {})
    a: Action = {"action": "set_centrifuge"}
    if w.slots.get("force") or w.slots.get("speed"):
        a.update({k: w.slots[k] for k in ("force", "speed") if w.slots.get(k)})
    elif last.get("force") or last.get("speed"):
        a.update({k: last[k] for k in ("force", "speed") if last.get(k)})
    else:
        raise BuildError("the note gives no centrifugal force or speed, and the parse has no earlier centrifugation to follow")
    a["time"] = _need(w, "time", last.get("time"), what="centrifugation time")
    return [a]


def _b_set_incubator(w: Want, ctx: Context) -> list[Action]:
    last = ctx.last.get("set_incubator", {})
    temp = w.slots.get("temp") or last.get("temp") or compose.temperature(_incubator_sentence(ctx.protocol))
    co2 = w.slots.get("CO2") or last.get("CO2") or compose.co2(ctx.protocol)
    if not temp or not co2:
        raise BuildError("the note gives no incubator temperature and CO2, and neither the parse nor the protocol states them")
    return [{"action": "set_incubator", "CO2": co2, "temp": temp}]


def _incubator_sentence(protocol: str) -> str:
    m = re.search(r"[^.\n]*(?:incubat|CO2|CO₂)[^.\n]*", protocol)
    return m.group(0) if m else ""


def _device(w: Want, ctx: Context) -> str:
    return _need(w, "device", ctx.device, what="device")


def _b_start(w: Want, ctx: Context) -> list[Action]:
    return [{"action": "start_device", "device": _device(w, ctx)}]


def _b_put_into_device(w: Want, ctx: Context) -> list[Action]:
    return [{"action": w.action, "device": _device(w, ctx), "object": _vessel(w, ctx)}]


def _b_set_device(w: Want, ctx: Context) -> list[Action]:
    device = _device(w, ctx)
    a: Action = {"action": "set_device", "device": device}
    last = ctx.last.get("set_device", {})
    settings = {k: v for k, v in w.slots.items() if k not in ("device",)}
    if not settings and last.get("device") == device:
        settings = {k: v for k, v in last.items() if k not in ("action", "device")}
    if not settings:
        raise BuildError(f"the note gives no setting for the {device}, and the parse has none to follow")
    a.update(settings)
    return [a]


def _b_transfer(w: Want, ctx: Context) -> list[Action]:
    obj = _vessel(w, ctx)
    source = w.slots.get("source") or ctx.location.get(obj) or WORKSPACE
    target = _need(w, "target", None, what="destination")
    if source == target:
        raise AlreadyThere(f"the {obj} is already at the {target}")
    return [{"action": "transfer", "object": obj, "source": source, "target": target}]


def _b_transfer_liquid(w: Want, ctx: Context) -> list[Action]:
    target = _need(w, "target", None, what="receiving container")
    source = w.slots.get("source") or (ctx.vessel if ctx.vessel and not same_name(ctx.vessel, target) else None)
    if source is None:
        raise BuildError(f"the note does not say where the liquid moved into the {target} comes from")
    a: Action = {"action": "transfer_liquid", "source": source, "target": target}
    if w.hints.get("what"):
        a["_what"] = w.hints["what"]
    return [a]


def _b_observe(w: Want, ctx: Context) -> list[Action]:
    obj = _vessel(w, ctx)
    out: list[Action] = []
    where = ctx.location.get(obj, WORKSPACE)
    if where != MICROSCOPE_AREA:
        out.append({"action": "transfer", "object": obj, "source": where, "target": MICROSCOPE_AREA})
    out.append({"action": "microscopic_observe", "object": obj})
    return out


def _b_rinse_filter(w: Want, ctx: Context) -> list[Action]:
    tool = _need(w, "filter_tool", ctx.filter_tool, w.hints.get("tool"), what="strainer")
    liquid = w.slots.get("object") or ctx.liquid_in_hand
    amount = w.slots.get("amount") or (ctx.volume_of(liquid) if liquid else None) or "appropriate volume"
    out: list[Action] = []
    if liquid:
        out.append({"action": "aspirate", "object": liquid, "amount": amount})
    out.append({"action": "dispense", "place": f"the inner surface of {tool}", "amount": amount})
    return out


def _b_filter(w: Want, ctx: Context) -> list[Action]:
    tool = _need(w, "filter_tool", None, what="strainer")
    source = _need(w, "source", ctx.vessel, what="container holding the suspension")
    target = _need(w, "target", None, what="container the filtrate goes into")
    return [{"action": "filter_cell_suspension", "source": source, "filter_tool": tool, "target": target}]


def _b_count(w: Want, ctx: Context) -> list[Action]:
    return [{"action": "count_cells_trypan_blue", "source": _need(w, "source", ctx.tube, ctx.vessel, what="suspension")}]


def _b_dilute(w: Want, ctx: Context) -> list[Action]:
    target = _need(w, "target", ctx.tube, ctx.vessel, what="suspension to dilute")
    diluent = _need(w, "diluent", ctx.liquid_in_hand, what="diluent")
    return [{"action": "cell_dilution", "target": target, "diluent": diluent,
             "density": w.slots.get("density") or "target density"}]


def _b_seed(w: Want, ctx: Context) -> list[Action]:
    source = _need(w, "source", ctx.tube, ctx.vessel, what="suspension to seed")
    plate = _need(w, "plate", None, what="vessel to seed into")
    return [{"action": "cell_seed", "source": source, "plate": plate, "volume": w.slots.get("volume") or "appropriate volume"}]


def _b_take_out(w: Want, ctx: Context) -> list[Action]:
    if w.action == "take_out_centrifuge":
        return _b_tube(w, ctx)
    if w.action == "take_out_device":
        return _b_put_into_device(w, ctx)
    obj = w.slots.get("object")
    if obj is None:
        inside = [c for c, where in ctx.location.items() if where == "incubator"]
        obj = inside[-1] if inside else ctx.vessel
    if obj is None:
        raise BuildError("the note does not say what comes out of the incubator")
    return [{"action": "take_out_incubator", "object": obj}]


def _b_put_into_incubator(w: Want, ctx: Context) -> list[Action]:
    return [{"action": "put_into_incubator", "object": _vessel(w, ctx)}]


def _b_transfer_solid(w: Want, ctx: Context) -> list[Action]:
    obj = _need(w, "object", None, what="object moved")
    target = _need(w, "target", None, what="place it goes")
    source = _need(w, "source", ctx.other_than(target), WORKSPACE, what="place it comes from")
    return [{"action": "transfer", "object": obj, "source": source, "target": target}]


_BUILDERS = {
    "aspirate": _b_aspirate,
    "discard_supernatant": _b_discard,
    "discard_medium": _b_discard,
    "resuspension": _b_object,
    "shake": _b_object,
    "put_into_centrifuge": _b_tube,
    "take_out_centrifuge": _b_tube,
    "set_centrifuge": _b_set_centrifuge,
    "put_into_incubator": _b_put_into_incubator,
    "take_out_incubator": _b_take_out,
    "set_incubator": _b_set_incubator,
    "start_device": _b_start,
    "put_into_device": _b_put_into_device,
    "take_out_device": _b_take_out,
    "set_device": _b_set_device,
    "transfer": _b_transfer,
    "transfer_liquid": _b_transfer_liquid,
    "microscopic_observe": _b_observe,
    "dispense": _b_rinse_filter,
    "filter_cell_suspension": _b_filter,
    "count_cells_trypan_blue": _b_count,
    "cell_dilution": _b_dilute,
    "cell_seed": _b_seed,
}


def there_already(w: Want, ctx: Context) -> bool:
    """A wanted move of a vessel to a place where, at this point of the parse, it already is."""
    if w.action != "transfer" or w.hints.get("solid") or not w.slots.get("target"):
        return False
    target = w.slots["target"]
    obj = w.slots.get("object") or ctx.vessel
    where = ctx.location.get(obj) if obj else None
    if where is None and obj:
        where = next((v for k, v in ctx.location.items() if same_name(k, obj)), None)
    return where == target


def _complete(w: Want) -> Action:
    """An action the note (or the LLM) gives in full: it must be valid as it stands."""
    from protoact.action_space import validate_program

    action = {"action": w.action, **w.slots}
    problems = validate_program({"stages": [{"monitor": [{"type": "visual_state", "observe": "ready"}], "subtasks": [action]}]})
    if problems:
        raise BuildError(f"{w.action} is not a complete action: " + "; ".join(str(p) for p in problems[:3]))
    return action


def transfer_solid_want(obj: str, source: str | None, target: str, label: str = "") -> Want:
    slots = {"object": obj, "target": target}
    if source:
        slots["source"] = source
    return Want("transfer", slots, label=label or f"transfer the {obj} to the {target}", hints={"solid": "1"})


def build_all(wants: list[Want], ctx: Context) -> list[Action]:
    out: list[Action] = []
    for w in wants:
        named = {k: ctx.known(v) for k, v in w.slots.items() if k in ("place", "object", "target", "source", "plate")
                 and _is_container(v)}
        if named:
            w = Want(w.action, {**w.slots, **named}, w.alts, w.label, w.hints)
        try:
            built = _b_transfer_solid(w, ctx) if w.action == "transfer" and w.hints.get("solid") else w.build(ctx)
        except AlreadyThere:
            continue
        for a in built:
            ctx.observe(a)
        out.extend(built)
    return out
