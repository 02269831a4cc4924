"""The grounding engine: operations -> blocks of monitor condition + minimal subtasks (Y0).

The planner walks the operations in order with a small world state (which container holds the
material, whether it is already in a centrifuge tube, which liquids and containers have been
introduced) and applies the BioP2E annotation conventions. Each operation class has one handler
(`HANDLERS`, registered with `@handles`); the conventions are named methods of `Planner`:

* centrifuging needs the suspension in a centrifuge tube (implicit transfer), runs as put / set /
  start, waits in a monitor, then takes the tube out and discards the supernatant unless the next
  step uses it;
* washing is add / agitate / remove, then "Repeat Subtasks a–b for a total of N times";
* culturing is put into the incubator / set it / start it, a wait monitor, then take it out;
* waiting appears only in monitors; a "when <state>" condition becomes a microscope check and a
  visual monitor;
* diluting to a density needs trypan-blue counting first; seeding uses the word seed;
* a value or name the text does not state comes from the conventions table (`protoact.conventions`:
  a 2 mL volume, the "culture dish" holding the material, ...), not from a literal here;
* each monitor lists the liquids the block uses and the containers it introduces.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal, TypeVar

from protoact import conventions as _conv
from protoact.ir import IntermediateParse
from protoact.nlp import fastre as re  # re, with its module-level calls cached and guarded (same answers)
from protoact.pipeline.rules import lexicon as lx
from protoact.pipeline.rules import phrasing as ph
from protoact.pipeline.rules import quantities as q
from protoact.pipeline.rules.clauses import Clause
from protoact.pipeline.rules.operations import (
    OPERATION_CLASSES,
    SOLID_PIECES,
    Add,
    AddToWells,
    Centrifuge,
    Count,
    Culture,
    Cut,
    CycleStart,
    DeviceRun,
    Dilute,
    DiscardSolid,
    DiscardSupernatant,
    Filter,
    GradientDilution,
    Incubated,
    Incubation,
    Measure,
    Observe,
    Op,
    Place,
    RemoveMedium,
    Repeat,
    ReplaceMedium,
    Resuspend,
    RinseFilter,
    Seed,
    Shake,
    Stand,
    Store,
    TakeOff,
    TakeOut,
    ToStorage,
    TransferLiquid,
    TransferSolid,
    Wash,
)

DEFAULT_VOLUME = _conv.value("default_volume")
DEFAULT_VESSEL = _conv.value("default_vessel")
DEFAULT_MEDIUM = _conv.value("default_medium")
DEFAULT_WASH_LIQUID = _conv.value("default_wash_liquid")
# containers a centrifuge takes as they are: a run of one needs no move into a centrifuge tube first
_SPUN_AS_IT_IS = re.compile(r"\b(?:(?:micro)?centrifuge\s+tubes?|(?:micro)?tubes?|columns?|conicals?|eppendorfs?|falcons?)\b", re.I)
# besides lx.REFERS_BACK ("wash again", "as before"), words that make a wash one more of those before it:
# "wash twice more", "another wash", "a second wash", "with the same buffer"
_ANOTHER_PASS = re.compile(r"\b(?:same|another|additional|further|more times|twice more|second|third)\b", re.I)
DEFAULT_SOLID = _conv.value("default_solid")
_STATED_TAKE_OUT = True


Span = tuple[int, int]


@dataclass
class Block:
    conditions: list[str] = field(default_factory=list)
    resources: list[str] = field(default_factory=list)
    subtasks: list[str] = field(default_factory=list)
    # provenance: the source spans of each subtask (parallel to `subtasks`) and of the conditions
    sources: list[tuple[Span, ...]] = field(default_factory=list)
    condition_sources: list[Span] = field(default_factory=list)
    implied: list[bool] = field(default_factory=list)  # parallel to `subtasks`: added by a convention, not stated
    # parallel to `subtasks`: the names the planner chose for what the text leaves unnamed there (a wash
    # that names no liquid gets the last liquid used); with conventions off the faithful pass writes them
    # as unnamed instead of as the text's name of another thing
    assumed: list[frozenset[str]] = field(default_factory=list)

    def replace_last(self, text: str, source: tuple[Span, ...]) -> None:
        """Rewrite the last subtask (two operations merged into one): it keeps both sources."""
        self.subtasks[-1] = text
        self.sources[-1] = tuple(dict.fromkeys((*self.sources[-1], *source)))


@dataclass
class World:
    vessel: str = DEFAULT_VESSEL  # where the material is now
    vessel_named: bool = False
    medium: str | None = None  # the culture medium named in the initial state
    last_liquid: str | None = None
    in_tube: bool = False  # material is in a centrifuge tube
    tube_count: int = 0
    introduced: set[str] = field(default_factory=set)
    filter_tool: str | None = None
    counted: bool = False
    diluted: bool = False
    subject: str = "cells"
    at_incubator: bool = False
    prewarmed: dict[str, str] = field(default_factory=dict)
    prev_vessel: str | None = None  # device -> "" or the stated temperature
    first_vessel: str | None = None
    mass_g: float | None = None  # tissue mass stated in the protocol ("4 g of adipose tissue")
    prev_vessel: str | None = None  # where the material was before a liquid went into another container
    cycle_first: int | None = None  # first subtask of a named cycle ("Wash the cells: ...")
    step_first: dict[str, int] = field(default_factory=dict)  # step label -> its first subtask number
    step_text: dict[str, str] = field(default_factory=dict)  # step label -> its clauses' words (lower case)
    last_volume: str | None = None
    resuspended_in: str | None = None  # volume the cells were last taken up in (rule seed_whole_resuspension)
    last_spin: tuple[str | None, str | None, str | None] | None = None  # (force, speed, time) of the last run, as the text gave them


class Planner:
    def __init__(self) -> None:
        self.blocks: list[Block] = [Block()]
        self.world = World()
        self.subtask_count = 0
        self.warnings: list[str] = []
        self.current: tuple[Span, ...] = ()  # source spans of the operation being planned
        self.implied = False  # True while a convention adds steps the text does not state
        self.assumed: frozenset[str] = frozenset()  # names chosen for what the operation being planned leaves unnamed

    # ---------------------------------------------------------------- output helpers
    @property
    def block(self) -> Block:
        return self.blocks[-1]

    def emit(self, text: str, liquids: tuple[str | None, ...] = (), containers: tuple[str | None, ...] = ()) -> int:
        for liquid in liquids:
            if liquid and liquid not in self.block.resources:
                self.block.resources.append(liquid)
        for container in containers:
            if container and container.lower() not in self.world.introduced:
                self.world.introduced.add(container.lower())
                if container not in self.block.resources:
                    self.block.resources.append(container)
        self.block.subtasks.append(text)
        self.block.sources.append(self.current)
        self.block.implied.append(self.implied)
        self.block.assumed.append(self.assumed)
        self.subtask_count += 1
        return self.subtask_count

    def new_block(self, *conditions: str) -> None:
        if not self.block.subtasks:
            self.block.conditions.extend(c for c in conditions if c)
            self.block.condition_sources.extend(self.current)
            return
        self.blocks.append(Block(conditions=[c for c in conditions if c], condition_sources=list(self.current)))

    def resolve_liquid(self, liquid: str | None) -> str:
        """A generic "culture medium" means the medium named in the initial state."""
        if not liquid:
            return self.world.last_liquid or self.world.medium or DEFAULT_MEDIUM
        # "500µl filtered buffer" read as a name: the amount is no part of it (the op carries the volume)
        liquid = _LEADING_VOLUME.sub("", liquid) or liquid
        low = liquid.lower()
        if self.world.medium and re.fullmatch(r"(?:fresh |complete |the )?(?:culture )?medium|media", low):
            return self.world.medium
        return liquid

    def resolve_container(self, name: str | None) -> str:
        """A bare or shortened container name ("the dish") means the current vessel ("culture dish")."""
        current = self.world.vessel
        if not name:
            return current
        low, cur = name.lower(), current.lower()
        if cur.endswith(low) or low in ("it", "them"):
            return current
        # rule container_words_subset: "the new flask" is the current "new T25 flask" (same head noun,
        # every word of the short name in the current one)
        words, cur_words = low.split(), cur.split()
        if words and cur_words and words[-1] == cur_words[-1] and set(words) <= set(cur_words):
            return current
        return name

    def set_vessel(self, container: str | None) -> None:
        if container and container != self.world.vessel:
            self.world.prev_vessel = self.world.vessel
        if container:
            self.world.vessel = container
            self.world.vessel_named = True
            self.world.in_tube = bool(_SPUN_AS_IT_IS.search(container))

    # ---------------------------------------------------------------- conventions
    def start_from_initial_state(self, initial: str | None, first_vessel: str | None) -> None:
        if not initial:
            return
        text = initial.strip().rstrip(".")
        m = re.search(r"\b(?:cultured|grown|maintained)\s+in\s+(.+?)(?:\s+(?:in|at|until|to)\s+(?:a|an|the)\b|[,;]|$)", text, re.I)
        if m and not lx.first_container(m.group(1)):
            self.world.medium = m.group(1).strip()
        else:
            # rule initial_medium: the liquid named after "in" ("grow in a T25 flask in DMEM supplemented
            # with 10% FBS and have reached ...") is the culture medium
            for im in re.finditer(r"\bin\s+(?:\d+(?:\.\d+)?\s*(?:mL|ml|μL)\s+of\s+)?", text):
                name = lx.liquid_after(text, im.end())
                if name and lx.is_liquid_word(name) and not lx.first_container(name):
                    self.world.medium = name
                    break
        # rule prewarmed_device_in_initial_state: "The water bath has been pre-warmed to 37 °C" -- the device
        # is ready: its first use is a device_state checkpoint, not set + start
        for pm in re.finditer(r"\b(?:the\s+)?((?:[\w-]+\s+){0,2}?(?:water bath|bath|heating block|thermomixer|thawing device|incubator|"
                              r"shaker|oven|heater))\s+(?:has been|had been|is|was|are)\s+(?:already\s+)?(?:pre-?warmed|pre-?heated|"
                              r"warmed|heated)(?:\s+to\s+(\d+(?:\.\d+)?\s*(?:°C|℃)))?", text, re.I):
            self.world.prewarmed[pm.group(1).lower().strip()] = (pm.group(2) or "").replace(" ", "")
        # "X are cultured in Y" -> resource "X cultured in Y"
        item = re.sub(r"\b(?:is|are|has been|have been|was|were)\s+", "", text, count=1)
        item = re.sub(r"^(?:a|an|the)\s+", "", item, flags=re.I)
        self.block.resources.append(item)
        low = text.lower()
        # rule initial_container: the vessel the initial state names ("held in a 15 mL centrifuge tube")
        # holds the material; it is the current container from the start (no invented culture dish)
        named = lx.first_container(text)
        if named:
            named = re.sub(r"^one\s+", "", named, flags=re.I)  # "One cryovial of HepG2 cells" is the cryovial
            first_vessel = named
            self.set_vessel(named)
            self.world.introduced.add(named.lower())
            self.world.first_vessel = named
            if self.world.in_tube:
                self.world.tube_count = 1
        if re.search(r"\bcells?\b.*\b(?:cultured|grown|grow|grows|growing|maintained)\b", low) and first_vessel is not None:
            self.set_vessel(first_vessel)
            self.emit(ph.to_workspace(first_vessel, "incubator"))
            self.world.introduced.add(first_vessel.lower())
        for word in re.findall(r"\b(?:tissue|cells|pancreas|liver|lung|aorta|cartilage|bone)\b", low)[:1]:
            self.world.subject = "tissue" if word != "cells" else "cells"

    def ensure_in_centrifuge_tube(self) -> str:
        if self.world.in_tube:
            return self.world.vessel
        tube = "centrifuge tube" if self.world.tube_count == 0 else "new centrifuge tube"
        self.world.tube_count += 1
        what = "cell suspension"
        # a convention: the text spins what it has; moving it into a centrifuge tube first is not stated
        implied, self.implied = self.implied, True
        self.emit(ph.transfer_suspension(what, self.world.vessel, tube), containers=(tube,))
        self.implied = implied
        self.world.vessel = tube
        self.world.in_tube = True
        return tube

    def centrifuge(self, op: Centrifuge, next_op: Op | None) -> None:
        spun = lx.first_container(op.clause.text)
        if spun and _SPUN_AS_IT_IS.search(spun):
            self.set_vessel(spun)  # "spin the 1.5 mL tube": the run takes the tube it names
        tube = self.ensure_in_centrifuge_tube()
        force, speed, time = op.force, op.speed, op.time
        if not (force or speed) and self.world.last_spin and lx.REFERS_BACK.search(op.clause.low):
            # "spin again", "centrifuge as before": the last run's setting (its time too, unless stated)
            force, speed = self.world.last_spin[0], self.world.last_spin[1]
            time = time or self.world.last_spin[2]
        # "again" is the run just before, as the text gave it (one that stated no speed carries none)
        self.world.last_spin = (force, speed, time)
        if not (force or speed):
            force = _conv.value("default_centrifuge_force")
            self.warnings.append(f"step {op.clause.step}: centrifugation without a force or speed; the BioP2E convention "
                                 f"assumes {ph.human_force(force)} (--conventions biop2e only; none writes no default)")
        time = time or _conv.value("default_centrifuge_time")
        self.emit(ph.put_into(tube, "centrifuge"))
        self.emit(ph.set_centrifuge(force, speed, time))
        self.emit(ph.start("centrifuge"))
        self.new_block(ph.waited("cells", time, "centrifuge"))
        self.emit(ph.take_out(tube, "centrifuge"))
        uses_supernatant = isinstance(next_op, TransferLiquid) and next_op.liquid == "supernatant"
        # rule layer_kept: a density-gradient run is followed by collecting a layer, not by discarding
        if isinstance(next_op, TransferLiquid) and next_op.liquid and re.search(r"\b(?:ring|layer|band|interphase)\b", next_op.liquid):
            uses_supernatant = True
        explicit_discard = isinstance(next_op, (DiscardSupernatant, RemoveMedium))
        if not uses_supernatant and not explicit_discard:
            # a convention: a spin is followed by discarding the supernatant unless the text says what
            # becomes of it; not stated, so marked implied (with conventions off it is not emitted)
            implied, self.implied = self.implied, True
            self.discard_supernatant()
            self.implied = implied

    def discard_supernatant(self) -> None:
        tube = self.world.vessel
        self.emit(ph.discard_supernatant(tube))
        self.new_block(ph.removed("supernatant", tube))

    def remove_liquid(self, liquid: str | None, vessel: str | None) -> None:
        vessel = self.resolve_container(vessel)
        liquid = liquid or DEFAULT_MEDIUM
        if re.fullmatch(r"(?:the )?(?:solution|liquid|medium|it)", liquid, re.I) and self.world.last_liquid:
            liquid = self.world.last_liquid
        self.set_vessel(vessel)
        self.emit(ph.discard_liquid(liquid, vessel))

    def add(self, liquid: str | None, volume: str | None, target: str | None, clause: Clause | None = None) -> None:
        liquid = self.resolve_liquid(liquid)
        if clause is not None and self.world.mass_g:
            per_g = re.search(r"(\d+(?:\.\d+)?)\s*mL\s*/\s*g\b", clause.text)
            if per_g:
                volume = f"{float(per_g.group(1)) * self.world.mass_g:g}mL"
            elif re.search(r"\bequal volume\b", clause.low):
                volume = f"{self.world.mass_g:g}mL"
        target = self.resolve_container(target)
        if target != self.world.vessel:
            self.world.prev_vessel = self.world.vessel
        self.emit(ph.add_liquid(volume or DEFAULT_VOLUME, liquid, target), liquids=(liquid,), containers=(target,))
        self.world.last_liquid = liquid
        self.world.last_volume, self.world.resuspended_in = volume, None
        self.set_vessel(target)

    def wash(self, op: Wash, next_op: Op | None = None) -> None:
        if not op.liquid and not (lx.REFERS_BACK.search(op.clause.text) or _ANOTHER_PASS.search(op.clause.text)):
            # "wash the pellet": which liquid is not said; the last one used (or the conventional PBS) is a guess
            assumed, self.assumed = self.assumed, frozenset({self.world.last_liquid or DEFAULT_WASH_LIQUID})
            try:
                self._wash(op, next_op)
            finally:
                self.assumed = assumed
            return
        self._wash(op, next_op)

    def _wash(self, op: Wash, next_op: Op | None) -> None:
        if self.world.filter_tool and re.search(r"strainer|screen|mesh|filter", op.clause.low):
            self.rinse_filter(op.liquid, op.volume)
            return
        liquid = self.resolve_liquid(op.liquid) if op.liquid else (self.world.last_liquid or DEFAULT_WASH_LIQUID)
        vessel = self.world.vessel
        if op.vessel and op.vessel != vessel and not self.world.in_tube:
            vessel = op.vessel
            self.set_vessel(vessel)
        times = op.times
        volume = op.volume or DEFAULT_VOLUME
        if op.centrifuge:
            first = self.emit(ph.add_liquid(volume, liquid, vessel), liquids=(liquid,))
            self.emit(ph.resuspend(vessel))
            # the text's own next step may say what becomes of the supernatant (discard it, keep it)
            self.centrifuge(Centrifuge(op.clause, force=op.clause.force, speed=op.clause.speed, time=op.clause.duration), next_op)
            if times > 1:
                self.emit(ph.repeat(first, self.subtask_count, times))
            return
        if op.spun_after:  # the step's own shake and spin follow; the spin's discard removes the liquid
            self.emit(ph.add_liquid(volume, liquid, vessel), liquids=(liquid,))
            self.world.last_liquid = liquid
            return
        first = self.emit(ph.add_liquid(volume, liquid, vessel), liquids=(liquid,))
        self.emit(ph.shake(vessel))
        last = self.emit(ph.discard_liquid(liquid, vessel))
        if times > 1:
            self.emit(ph.repeat(first, last, times))
        self.new_block(ph.removed(liquid, vessel))
        self.world.last_liquid = liquid

    def culture(self, op: Culture) -> None:
        vessel = self.resolve_container(op.vessel if op.vessel and "medium" not in op.vessel.lower() else None)
        if op.vessel:
            self.set_vessel(vessel)
        temp = op.temp or _conv.value("incubator_temperature")
        co2 = op.co2 or _conv.value("incubator_co2")
        self.emit(ph.put_into(vessel, "incubator"), containers=(vessel,))
        self.emit(ph.set_incubator(str(temp), str(co2)))
        self.emit(ph.start("incubator"))
        time = op.time
        self.world.at_incubator = not time
        if time:
            self.new_block(ph.waited(self.world.subject, str(time), "incubator"))
            self.emit(ph.take_out(vessel, "incubator"))
            if op.until:
                self.observe(op.until)

    def incubated(self, op: Incubated) -> None:
        """The culture already in the incubator has run its time: wait, then take the vessel out."""
        vessel = self.world.vessel
        self.new_block(ph.waited(self.world.subject, str(op.time), "incubator"))
        self.emit(ph.take_out(vessel, "incubator"), containers=(vessel,))
        self.world.at_incubator = False

    def stand(self, op: Stand) -> None:
        time = op.time
        if time:
            self.new_block(ph.waited(self.world.subject, str(time), None))

    def device_run(self, op: DeviceRun, nxt: Op | None = None) -> None:
        device = op.device
        # rule container_words_subset (devices): "digest the flask in a shaking water bath" is the current
        # "25 mL conical flask"
        vessel = self.resolve_container(op.vessel) if op.vessel else self.world.vessel
        if op.vessel:
            self.set_vessel(vessel)
        # rule prewarmed_device_in_initial_state: a device the initial state calls pre-warmed is ready:
        # "The water bath has been preheated to 37°C." is the checkpoint, the container goes in, no set or
        # start; a following "until <visible state>" (rule until_visual_end_point) is the next checkpoint
        warm = next((t for d, t in self.world.prewarmed.items() if d.endswith(device.lower()) or device.lower().endswith(d)), None)
        if warm is not None:
            self.world.prewarmed.pop(next(d for d in self.world.prewarmed if d.endswith(device.lower()) or device.lower().endswith(d)))
            self.new_block(f"The {device} has been preheated" + (f" to {warm}." if warm else "."))
            src = re.search(r"\b(?:out of|from)\s+(?:the\s+)?((?:[\w-]+\s+){0,3}?(?:tank|dewar|freezer|refrigerator|fridge|box|rack))\b", op.clause.low)
            self.emit(ph.move_between(vessel, lx.clean_name(src.group(1)), device) if src else ph.put_into(vessel, device), containers=(vessel,))
            state = nxt.until_visual if isinstance(nxt, Incubation) else None
            if state and isinstance(nxt, Incubation):
                nxt.consumed = True
                self.new_block(state[:1].upper() + state[1:].rstrip(".").replace(" in the vessel", f" in the {vessel}") + ".")
            else:
                self.new_block(ph.waited(self.world.subject, str(op.time), device) if op.time else f"The {device} cycle has been completed.")
            self.emit(ph.take_out(vessel, device))
            return
        # rule preheated_device: "place it in a preheated thawing device" -> a device-state checkpoint
        if lx.compiled(r"\b(?:pre-?heated|pre-?warmed)\s+(?:[\w-]+\s+){0,2}?" + re.escape(device)).search(op.clause.low):
            self.new_block(f"The {device} has been preheated.")
        storage = bool(_STORAGE.search(device))
        time = op.time
        if storage and not time and isinstance(nxt, Incubated) and nxt.bare:
            time = nxt.time  # "After 12 h of freezing" is how long it stays in storage
            nxt.consumed = True
        settings = []
        for key, value in (("temp", op.temp), ("speed", op.speed), ("time", op.time)):
            if value:
                settings.append(ph.human_temp(str(value)) if key == "temp" else ph.human_time(str(value)) if key == "time" else str(value))
        # rule container_between_places: "remove the vial from the storage tank and place it in the
        # device" is one move of the container from one place to the other
        src = re.search(r"\bremove\s+(?:the\s+)?[\w-]+(?:\s+[\w-]+)?\s+from\s+(?:the\s+|an?\s+)?((?:[\w-]+\s+){0,3}?(?:tank|dewar|freezer|refrigerator|fridge|box|rack))\b", op.clause.low)
        if src and not self.block.subtasks:
            self.emit(ph.move_between(vessel, lx.clean_name(src.group(1)), device), containers=(vessel,))
        else:
            self.emit(ph.put_into(vessel, device), containers=(vessel,))
        # rule device_presets: a device with no stated setting is only started (its program is preset)
        if settings:
            self.emit(ph.set_device(device, settings))
        if storage:
            # rule storage_is_not_started: a freezer or refrigerator holds things; it is not run, and the
            # wait is the storage time
            if time:
                self.new_block(ph.stored(vessel, device, str(time)))
                self.emit(ph.take_out(vessel, device))
            else:
                self.new_block()
            return
        self.emit(ph.start(device))
        # rule device_run_ends_with_wait: every run waits (time, or the end of its cycle) and takes out
        self.new_block(ph.waited(self.world.subject, str(time), device) if time else f"The {device} cycle has been completed.")
        self.emit(ph.take_out(vessel, device))

    def to_storage(self, op: ToStorage) -> None:
        place = op.target
        vessel = op.vessel or self.world.vessel  # ("move the vials into liquid nitrogen": the vials named)
        last = self.block.subtasks[-1] if self.block.subtasks else ""
        m = re.match(r"^Remove (?:the )?(.+?) from (?:the )?(.+?) and place it in the workspace\.$", last)
        if m:
            self.block.replace_last(ph.move_between(m.group(1), m.group(2), place, remove=True), self.current)
        else:
            self.emit(ph.move_between(vessel, "workspace", place))

    def filter(self, op: Filter, next_ops: list[Op]) -> None:
        tool = op.tool
        source = op.vessel or self.world.vessel
        if source and "tube" in source.lower() and op.vessel is None and self.world.in_tube:
            source = self.world.vessel
        target = op.target or ("centrifuge tube" if self.world.tube_count == 0 else "new centrifuge tube")
        self.world.tube_count += 1
        self.new_block()
        self.block.resources.append(tool)
        self.world.introduced.add(target.lower())
        self.block.resources.append(target)
        self.emit(ph.install_filter(tool, target))
        self.emit(ph.aspirate_suspension(source))
        self.emit(ph.filter_dropwise(tool))
        self.world.filter_tool = tool
        self.new_block(f"Most of the cell suspension in {ph._the(source)} has been filtered.")
        self.set_vessel(target)
        self.world.in_tube = "tube" in target.lower()
        rinse = next((o for o in next_ops[:2] if isinstance(o, RinseFilter) or (isinstance(o, Wash) and re.search(r"strainer|screen|mesh|filter", o.clause.low))), None)
        if rinse is None:  # convention: the strainer is rinsed after filtering
            self.implied = True
            self.rinse_filter(None, None)
            self.implied = False

    def rinse_filter(self, liquid: str | None, volume: str | None) -> None:
        tool = self.world.filter_tool or "filter"
        liquid = self.resolve_liquid(liquid) if liquid else (self.world.last_liquid or DEFAULT_WASH_LIQUID)
        self.emit(ph.aspirate_only(volume or DEFAULT_VOLUME, liquid), liquids=(liquid,))
        self.emit(ph.rinse_filter(tool))
        self.new_block(f"All the filtrate has been collected in {ph._the(self.world.vessel)}.")

    def observe(self, condition: str | None) -> None:
        vessel = self.world.vessel
        # rule incubator_to_microscope: a vessel just taken out of the incubator goes straight to the
        # microscope observation area in one subtask
        # (round 6: also when the initial state's vessel was just moved out of the incubator)
        if self.block.subtasks and self.block.subtasks[-1] in (ph.take_out(vessel, "incubator"), ph.to_workspace(vessel, "incubator")):
            self.block.replace_last(ph.take_out_to_microscope(vessel), self.current)
        else:
            self.emit(ph.to_microscope(vessel))
        self.emit(ph.observe(vessel))
        if condition:
            self.new_block(_state_sentence(condition))
        self.emit(ph.back_to_workspace(vessel))

    def count(self) -> None:
        if self.world.counted:
            return
        self.new_block()
        self.block.resources.extend(["trypan blue solution", "hemocytometer", "empty tube"])
        for text in ph.counting(self.world.vessel):
            self.emit(text)
        self.world.counted = True

    def dilute(self, op: Dilute) -> None:
        self.count()
        medium = self.resolve_liquid(op.liquid)
        density = op.density
        d = f" ({str(density).replace('cell/', 'cells/')})" if density else ""
        self.new_block(f"Based on the counting result and the target density{d}, the required volume V mL of {medium} has been calculated.")
        self.emit(ph.dilute(medium, self.world.vessel, str(density) if density else None), liquids=(medium,))
        self.world.diluted = True

    def seed(self, op: Seed) -> None:
        plate = op.target or _conv.value("default_seed_plate")
        per_well = bool(re.search(r"well", plate + op.clause.low))
        # rule seed_whole_resuspension: "taken up in 4 mL of medium, seeded into a new dish" seeds the
        # whole resuspension (no per-well seeding, no dilution in between)
        whole = self.world.resuspended_in if not per_well and not self.world.diluted else None
        volume = op.volume or (_conv.value("per_well_volume_96") if per_well and re.search(r"96", plate) else whole or DEFAULT_VOLUME)
        # rule seed_at_density_dilutes: seeding "at a density of ..." needs the suspension diluted to it
        # (after a trypan-blue count); an explicit count before does not replace the dilution
        if not self.world.diluted and (op.density or re.search(r"density|cells/", op.clause.low)):
            self.dilute(Dilute(op.clause, liquid=None, density=op.density))
        self.emit(ph.seed(volume, self.world.vessel, plate, per_well), containers=(plate,))
        self.set_vessel(plate)


_STORAGE = re.compile(r"^(?!program)(?:[\w-]+\s+)*?(?:freezer|refrigerator|fridge)$", re.I)


_SUBJECT_VERB = re.compile(r"^(?:the\s+)?(.+?)\s+(become|becomes|are|is|reach|reaches|have|has|detach|detaches|appear|appears|show|shows|turn|turns)\b(.*)$", re.I)


def _state_sentence(condition: str) -> str:
    """ "the cells become rounded and detach" -> "The cells have become rounded and detached." """
    text = condition.strip().rstrip(".")
    text = re.sub(r"\bbecome\b", "have become", text, count=1)
    text = re.sub(r"\bround up\b", "have rounded up", text, count=1)
    text = re.sub(r"\bdetach\b", "detached", text)
    return text[0].upper() + text[1:] + "."


_MASS = re.compile(r"(?<![×x*]\s)(?<![×x*])\b(\d+(?:\.\d+)?)\s*g\s+(?:of\b|tissue\b|\w+ tissue\b)")


@dataclass
class Step:
    """Where the operation being planned stands: the whole list, its index, and the operation planned
    before it (None at the start, or when every one before restated a line already written)."""

    ops: list[Op]
    i: int
    last: Op | None

    @property
    def nxt(self) -> Op | None:
        return self.ops[self.i + 1] if self.i + 1 < len(self.ops) else None


# A handler plans one operation. It returns False when the operation restates a line already
# written (it then does not count as the operation before the next one), otherwise None.
Handled = Literal[False] | None
Handler = Callable[[Planner, Any, Step], Handled]
HANDLERS: dict[type[Op], Handler] = {}
_O = TypeVar("_O", bound=Op)


def handles(cls: type[_O]) -> Callable[[Callable[[Planner, _O, Step], Handled]], Callable[[Planner, _O, Step], Handled]]:
    """Register the planner's handler for one operation class (exactly that class, not its subclasses)."""
    def register(fn: Callable[[Planner, _O, Step], Handled]) -> Callable[[Planner, _O, Step], Handled]:
        if cls in HANDLERS:
            raise ValueError(f"two planner handlers for {cls.__name__}")
        HANDLERS[cls] = fn
        return fn
    return register


def handler_for(op: Op) -> Handler:
    try:
        return HANDLERS[type(op)]
    except KeyError:
        known = ", ".join(c.__name__ for c in OPERATION_CLASSES)
        raise TypeError(f"the planner has no handler for the operation class {type(op).__name__} "
                        f"(operations are one of: {known})") from None


@handles(Add)
def _add(p: Planner, op: Add, s: Step) -> None:
    holder = p.world.vessel, p.world.in_tube
    p.add(op.liquid, op.volume, op.target, op.clause)
    # rule spread_dissociation_reagent: trypsin added onto an adherent layer is swirled over it
    # before the digestion (unless the protocol mixes it itself)
    if (re.search(r"\b(?:trypsin|accutase|tryple)\b", str(op.liquid), re.I) and re.search(r"\b(?:flask|dish|plate)\b", p.world.vessel)
            and not isinstance(s.nxt, (Shake, Resuspend))):
        p.emit(ph.shake(p.world.vessel))
    if op.prefill:  # the suspension is still where it was
        p.world.vessel, p.world.in_tube = holder


@handles(Shake)
def _shake(p: Planner, op: Shake, s: Step) -> None:
    p.emit(ph.shake(p.resolve_container(op.vessel)))


@handles(RemoveMedium)
def _remove_medium(p: Planner, op: RemoveMedium, s: Step) -> None:
    p.remove_liquid(op.liquid, op.vessel)
    if isinstance(s.nxt, Wash):
        p.new_block(ph.removed(op.liquid or DEFAULT_MEDIUM, p.world.vessel))


@handles(DiscardSupernatant)
def _discard_supernatant(p: Planner, op: DiscardSupernatant, s: Step) -> Handled:
    if p.block.subtasks and "supernatant" in p.block.subtasks[-1] and "waste" in p.block.subtasks[-1]:
        return False
    if p.block.conditions and any("supernatant has been removed" in x for x in p.block.conditions) and not p.block.subtasks:
        return False
    p.discard_supernatant()
    return None


@handles(Wash)
def _wash(p: Planner, op: Wash, s: Step) -> None:
    p.wash(op, s.nxt)


@handles(Centrifuge)
def _centrifuge(p: Planner, op: Centrifuge, s: Step) -> None:
    p.centrifuge(op, s.nxt)


@handles(Resuspend)
def _resuspend(p: Planner, op: Resuspend, s: Step) -> None:
    p.emit(ph.resuspend(p.world.vessel))
    p.world.resuspended_in = p.world.last_volume


@handles(CycleStart)
def _cycle_start(p: Planner, op: CycleStart, s: Step) -> None:
    p.world.cycle_first = p.subtask_count + 1


@handles(TransferLiquid)
def _transfer_liquid(p: Planner, op: TransferLiquid, s: Step) -> None:
    if op.layer:
        source = p.world.prev_vessel or p.world.vessel
        target = p.resolve_container(op.target) if op.target else p.world.vessel
        p.emit(ph.transfer_suspension(op.liquid or "cell suspension", source, target), containers=(target,))
        p.set_vessel(target)
        return
    target = op.target or ("centrifuge tube" if p.world.tube_count == 0 else "new centrifuge tube")
    if op.new_vessel:
        target = "new " + (p.world.first_vessel or DEFAULT_VESSEL)
    if "centrifuge tube" in target.lower():
        p.world.tube_count += 1
    source = op.vessel or p.world.vessel
    # rule dropwise_addition: the tube just filled with medium is the target; the cells come from
    # the vessel before it
    if source.lower() == target.lower() and p.world.prev_vessel:
        source = p.world.prev_vessel
    volume = op.volume if op.fraction is None else None
    text = ph.transfer_suspension(op.liquid or "cell suspension", source, target, volume)
    if op.fraction:
        text = text.replace("transfer all ", "transfer V mL of ", 1)
    p.emit(text, containers=(target,))
    p.set_vessel(target)


@handles(TransferSolid)
def _transfer_solid(p: Planner, op: TransferSolid, s: Step) -> None:
    target = op.target or p.world.vessel
    p.emit(ph.transfer_solid(op.obj or SOLID_PIECES, op.vessel, target), containers=(target,))
    p.set_vessel(target)


@handles(TakeOff)
def _take_off(p: Planner, op: TakeOff, s: Step) -> None:
    vessel = p.resolve_container(op.vessel)
    p.emit(ph.take_off(vessel, op.holder), containers=(vessel,))


@handles(Place)
def _place(p: Planner, op: Place, s: Step) -> None:
    obj = p.resolve_container(op.obj) if op.obj and lx.first_container(op.obj) else (op.obj or p.world.vessel)
    p.emit(ph.set_down(obj, op.preposition, op.place), containers=(obj,) if lx.first_container(obj) else ())


@handles(DiscardSolid)
def _discard_solid(p: Planner, op: DiscardSolid, s: Step) -> None:
    p.emit(f"Use forceps to transfer {ph._the(op.obj or DEFAULT_SOLID)} from {ph._the(op.vessel or p.world.vessel)} into the waste container.")


@handles(Culture)
def _culture(p: Planner, op: Culture, s: Step) -> None:
    p.culture(op)


@handles(Stand)
def _stand(p: Planner, op: Stand, s: Step) -> None:
    if not op.consumed:
        p.stand(op)


@handles(TakeOut)
def _take_out(p: Planner, op: TakeOut, s: Step) -> None:
    vessel = p.resolve_container(op.vessel)
    done = any(t.startswith(f"Remove {ph._the(vessel)} from the incubator") for t in p.block.subtasks[-2:])
    # rule take_out_stated: the text says the vessel is in the incubator; when nothing planned so
    # far involves the incubator (a protocol that starts there), the removal is written as stated
    stated = not any("incubator" in t.lower() for blk in p.blocks for t in blk.subtasks)
    if (p.world.at_incubator or (stated and _STATED_TAKE_OUT)) and not done:
        p.emit(ph.take_out(vessel, "incubator"))
        p.set_vessel(vessel)
        p.world.at_incubator = False


@handles(Incubated)
def _incubated(p: Planner, op: Incubated, s: Step) -> None:
    if op.consumed:
        return
    if op.bare and not p.world.at_incubator:
        return  # "After 48 h" restating a wait already written
    if not (isinstance(s.last, Culture) and s.last.time):
        p.incubated(op)


@handles(DeviceRun)
def _device_run(p: Planner, op: DeviceRun, s: Step) -> None:
    p.device_run(op, s.nxt)


@handles(ToStorage)
def _to_storage(p: Planner, op: ToStorage, s: Step) -> None:
    p.to_storage(op)


@handles(Filter)
def _filter(p: Planner, op: Filter, s: Step) -> None:
    p.filter(op, s.ops[s.i + 1:])


@handles(RinseFilter)
def _rinse_filter(p: Planner, op: RinseFilter, s: Step) -> None:
    p.rinse_filter(op.liquid, op.volume)


@handles(Observe)
def _observe(p: Planner, op: Observe, s: Step) -> None:
    # rule observation_then_condition: "observe them. If clustering is present, ..." -- the
    # observed state is the next block's checkpoint
    nxt = s.nxt
    cond = op.clause.condition or (nxt.clause.condition if nxt is not None and nxt.clause.condition else None)
    p.observe(cond)


@handles(Count)
def _count(p: Planner, op: Count, s: Step) -> None:
    p.count()
    if not any(isinstance(o, (Dilute, Seed)) for o in s.ops[s.i + 1:s.i + 3]):
        p.new_block("The cell counting result has been obtained.")


@handles(Dilute)
def _dilute(p: Planner, op: Dilute, s: Step) -> None:
    p.dilute(op)


@handles(Seed)
def _seed(p: Planner, op: Seed, s: Step) -> None:
    p.seed(op)


@handles(AddToWells)
def _add_to_wells(p: Planner, op: AddToWells, s: Step) -> None:
    plate = op.target or p.world.vessel
    # a bare volume added to wells after the cells were diluted is the cell suspension
    liquid = op.liquid or ("cell suspension" if p.world.diluted else _conv.value("default_well_reagent"))
    p.emit(ph.add_to_wells(op.volume or DEFAULT_VOLUME, liquid, plate), liquids=(liquid,), containers=(plate,))
    p.set_vessel(plate)


@handles(Measure)
def _measure(p: Planner, op: Measure, s: Step) -> None:
    p.emit(ph.measure(op.wavelength, p.world.vessel))


@handles(Cut)
def _cut(p: Planner, op: Cut, s: Step) -> None:
    p.emit(ph.cut(op.obj or DEFAULT_SOLID, op.size))


@handles(Store)
def _store(p: Planner, op: Store, s: Step) -> None:
    target = op.target or _conv.value("default_storage_vials")
    p.emit(ph.store(op.volume or _conv.value("default_storage_volume"), p.world.vessel, target), containers=(target,))


@handles(GradientDilution)
def _gradient_dilution(p: Planner, op: GradientDilution, s: Step) -> None:
    p.emit(ph.gradient(_conv.value("default_gradient_solute"), op.liquid or p.resolve_liquid(None)), liquids=(op.liquid,))


@handles(ReplaceMedium)
def _replace_medium(p: Planner, op: ReplaceMedium, s: Step) -> None:
    c = op.clause
    # rule medium_change_after_time: "replace the medium after 24 h" (with no culture of that
    # length written before) means: culture for 24 h, take the vessel out, then change it
    after = re.search(r"\bafter\s+(\d+(?:\.\d+)?\s*(?:h|hours?|d|days?))\b", c.text, re.I)
    if after and not (isinstance(s.last, (Culture, Incubated)) and s.last.time):
        p.culture(Culture(c, time=q.find_duration(after.group(1))))
    liquid = p.resolve_liquid(op.liquid)
    p.remove_liquid(DEFAULT_MEDIUM, p.world.vessel)  # the medium being replaced
    p.add(liquid, op.volume, p.world.vessel)


@handles(Repeat)
def _repeat(p: Planner, op: Repeat, s: Step) -> None:
    if not op.cycle:
        n = p.subtask_count
        if _STEP_REFERENCE.search(op.clause.text):
            referred = _referred_steps(p, op.clause, n)
            if referred is not None:  # steps it names that cannot be found: nothing is guessed
                p.emit(ph.repeat(*referred, op.times))
            return
        if n:
            start = max(1, n - len(p.block.subtasks) + 1)
            p.emit(ph.repeat(max(start, _named_kind_start(p, op.clause, n)), n, op.times))
        return
    # rule count_modifier: the whole cycle before (the named cycle, else this step's subtasks,
    # else the previous step's) is done that many times in total
    c = op.clause
    n, times = p.subtask_count, op.times
    first = p.world.cycle_first
    if first is None:
        first = p.world.step_first.get(c.step, n + 1)
        if first > n:  # the count stands alone in its step: the step before
            prev = [v for lab, v in p.world.step_first.items() if lab != c.step and v <= n]
            first = max(prev) if prev else 1
    p.world.cycle_first = None
    if n and times > 1 and first <= n:
        pending = None
        if len(p.blocks) > 1 and not p.block.subtasks:
            # the cycle ended by opening a monitor-only block ("supernatant removed"): the repeat
            # belongs to the cycle's last block, the monitor comes after it
            pending = p.blocks.pop()
        p.emit(ph.repeat(first, n, times))
        if pending is not None:
            p.blocks.append(pending)


# rule repeat_names_its_kind: "repeat twice more, four washes in all", "repeat the spin": what is
# repeated starts at the latest step of that kind, not at an earlier step of the same block
_REPEATED_KIND = re.compile(r"\b(?P<k>wash|rins|spin|centrifug|elut|extract)\w*", re.I)


def _named_kind_start(p: Planner, clause: Clause, n: int) -> int:
    m = _REPEATED_KIND.search(clause.text)
    if m is None:
        return 1
    stem = m.group("k").lower()
    steps = [(p.world.step_first[label], words.strip()) for label, words in p.world.step_text.items()
             if label != clause.step and stem in words and p.world.step_first.get(label, n + 1) <= n]
    # the pass starts where the step of that kind opens with its own verb or adds its liquid ("add 50 µl of
    # wash buffer"), not at the removal that ends it ("aspirate the wash buffer")
    opening = [first for first, words in steps if re.match(r"(?:\w+ly\s+)?(?:" + stem + r"|add|pipett?e|dispense|fill|cover)", words)]
    chosen = opening or [first for first, _words in steps]
    return max(chosen) if chosen else 1


_LEADING_VOLUME = re.compile(r"^(?:~\s*)?\d+(?:[.,]\d+)?\s*(?:mL|ml|μL|µL|uL|μl|ul|µl|L)s?\s+(?:of\s+)?(?=[A-Za-z0-9])", re.I)


# rule repeat_named_steps: "repeat steps 3-4", "repeat step 5": the subtasks planned from those steps
# of the text's own numbering (unnumbered lines have no number a reference could mean)
# ("repeat 10-12 twice more": a range of step numbers right after "repeat" names steps too)
_STEP_REFERENCE = re.compile(r"\bsteps?\s+#?(?P<a>\d{1,2})(?:\s*(?:-|–|—|to|through|and|&)\s*#?(?P<b>\d{1,2}))?\b"
                             r"|^(?:\w+ly\s+)?repeat\s+#?(?P<a2>\d{1,2})\s*(?:-|–|—|to|through)\s*#?(?P<b2>\d{1,2})\b"
                             r"(?!\s*(?:x\b|×|times\b|more\b|%|min|h\b|hours?\b|s\b|sec|[µμ]|ml\b|ul\b|µl\b|rounds?\b|cycles?\b))",
                             re.I)


def _referred_steps(p: Planner, clause: Clause, n: int) -> tuple[int, int] | None:
    """(first, last) subtask numbers of the steps the repeat names, or None when they were not planned
    or the text does not number its steps."""
    m = _STEP_REFERENCE.search(clause.text)
    if not m:
        return None
    a = m.group("a") or m.group("a2")
    b = m.group("b") or m.group("b2") or a
    first = p.world.step_first.get(a)
    if first is None or int(b) < int(a) or first > n:
        return None
    after = p.world.step_first.get(str(int(b) + 1))
    last = n if after is None or after > n + 1 else after - 1
    return (first, last) if first <= last else None


def plan(initial: str | None, ops: list[Op], full_text: str = "", initial_span: Span | None = None,
         sources_out: list[tuple[tuple[Span, ...], list[tuple[Span, ...]]]] | None = None) -> tuple[IntermediateParse, list[str]]:
    """Y0 and warnings. With `sources_out` (a list), it receives one (monitor sources, [subtask
    sources]) pair per block of Y0: the spans of the protocol text each line was planned from.
    Each operation goes to the handler registered for its class (`HANDLERS`)."""
    p = Planner()
    p.current = (initial_span,) if initial_span else ()
    mass = _MASS.search(full_text)
    if mass:
        p.world.mass_g = float(mass.group(1))
    first_vessel = next((o.vessel for o in ops if o.vessel), None) or next((o.target for o in ops if o.target), None)
    p.world.first_vessel = first_vessel
    p.start_from_initial_state(initial, first_vessel)
    last_op: Op | None = None
    for i, op in enumerate(ops):
        handler = handler_for(op)
        c = op.clause
        p.current = c.source
        p.world.step_first.setdefault(c.step, p.subtask_count + 1)
        p.world.step_text[c.step] = p.world.step_text.get(c.step, "") + " " + c.low
        if c.condition and not isinstance(last_op, Observe) and not isinstance(op, Observe):
            p.observe(c.condition)
        if handler(p, op, Step(ops, i, last_op)) is not False:
            last_op = op
    return _assemble(p, sources_out), p.warnings


def _assemble(p: Planner, sources_out: list | None = None) -> IntermediateParse:
    blocks = []
    for b in p.blocks:
        # a block with no subtasks is dropped, except a last one that waits for something (a final
        # "incubate for 5 min" has no step after it, and the wait is still part of the protocol)
        if not b.subtasks and not (b is p.blocks[-1] and any(ph.is_wait(c) for c in b.conditions)):
            continue
        if sources_out is not None:
            sources_out.append((tuple(dict.fromkeys(b.condition_sources)), list(b.sources), list(b.implied), list(b.assumed)))
        parts = list(b.conditions)
        avail = ph.available(b.resources)
        if avail:
            parts.append(avail)
        if not parts:
            parts.append("The previous subtasks have been completed.")
        blocks.append((" ".join(parts), b.subtasks))
    if not blocks:
        return IntermediateParse()
    return IntermediateParse.from_lists(blocks)


__all__ = ["HANDLERS", "Block", "Clause", "Planner", "Step", "World", "handler_for", "handles", "plan", "q"]
