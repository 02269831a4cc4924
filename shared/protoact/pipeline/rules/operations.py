"""Recognising what a clause asks for: clause -> operations.

Each recogniser is a small named function over one `Clause`; `OPERATION_RULES` lists them in the
order they are tried; one clause can yield several operations (a spin followed by
"and discard ..." is split earlier into two clauses, but an incubation with its temperature and time gives
one `culture`). Operations are plain data for the planner, which applies the conventions.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import ClassVar

from protoact import conventions as _conv
from protoact.nlp import fastre as re  # re, with its module-level calls cached and guarded (same answers)
from protoact.nlp.guarded import guarded
from protoact.pipeline.rules import lexicon as lx
from protoact.pipeline.rules import quantities as q
from protoact.pipeline.rules.clauses import Clause, is_known_verb, is_state_condition, make_clause, means_text


@dataclass
class Op:
    """One operation read from a clause. The concrete classes below are the closed set of operations
    (`OPERATION_CLASSES`); each adds the typed settings it carries. The shared roles are the things a
    clause can name: the liquid and its volume, the container acted on (or the source), the
    destination, a solid object (tissue) and a device. `label` is the operation's name in the
    parse record's sentence reasons ("read as add, culture ...")."""

    label: ClassVar[str] = ""
    clause: Clause
    liquid: str | None = None
    volume: str | None = None
    vessel: str | None = None  # container acted on / source
    target: str | None = None  # destination container
    obj: str | None = None  # tissue or other solid
    device: str | None = None

    def __init_subclass__(cls, label: str = "", **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        if label:
            cls.label = label


@dataclass(kw_only=True)
class Repeat(Op, label="repeat"):
    """Repeat what came before. `cycle`: the count is the total of the cycle before (rule
    count_modifier), otherwise the subtasks of the current block are repeated."""

    times: int
    cycle: bool = False


@dataclass
class CycleStart(Op, label="cycle_start"):
    """A named cycle ("Wash the cells: ...") starts here."""


@dataclass(kw_only=True)
class Cut(Op, label="cut"):
    size: str


@dataclass
class Count(Op, label="count"):
    pass


@dataclass(kw_only=True)
class Measure(Op, label="measure"):
    wavelength: str


@dataclass(kw_only=True)
class Filter(Op, label="filter"):
    tool: str


@dataclass
class RinseFilter(Op, label="rinse_filter"):
    pass


@dataclass(kw_only=True)
class Wash(Op, label="wash"):
    times: int
    centrifuge: bool = False  # washed by centrifugation (add, resuspend, spin)
    # the step spins next ("wash the pellet in ethanol, vortex and centrifuge ..."): the wash liquid
    # is removed after that spin, by its own clauses, never before it
    spun_after: bool = False


@dataclass(kw_only=True)
class Centrifuge(Op, label="centrifuge"):
    force: str | None = None
    speed: str | None = None
    time: str | None = None


@dataclass
class DiscardSupernatant(Op, label="discard_supernatant"):
    pass


@dataclass
class TakeOut(Op, label="take_out"):
    """The vessel is taken out of the incubator."""


@dataclass
class DiscardSolid(Op, label="discard_solid"):
    pass


@dataclass
class RemoveMedium(Op, label="remove_medium"):
    pass


@dataclass
class ReplaceMedium(Op, label="replace_medium"):
    pass


@dataclass(kw_only=True)
class Add(Op, label="add"):
    prefill: bool = False  # the target is filled first; the material stays where it was


@dataclass
class Resuspend(Op, label="resuspend"):
    pass


@dataclass(kw_only=True)
class Dilute(Op, label="dilute"):
    density: str | None = None


@dataclass
class Shake(Op, label="shake"):
    pass


@dataclass
class GradientDilution(Op, label="gradient_dilution"):
    pass


@dataclass(kw_only=True)
class Seed(Op, label="seed"):
    density: str | None = None


@dataclass
class Store(Op, label="store"):
    """Aliquoting into storage vials."""


@dataclass
class AddToWells(Op, label="add_to_wells"):
    pass


@dataclass
class Observe(Op, label="observe"):
    pass


@dataclass(kw_only=True)
class DeviceRun(Op, label="device_run"):
    """A run on a shaker, water bath or other device with its settings."""

    device: str  # the device is what makes it a device run
    temp: str | None = None
    speed: str | None = None
    time: str | None = None


@dataclass(kw_only=True)
class Incubated(Op, label="incubated"):
    """An incubation in progress has run its time. `bare`: only a time ("After 48 h") that ends an
    open-ended incubation; `consumed`: the planner already used it (a storage time)."""

    time: str | None = None
    bare: bool = False
    consumed: bool = False


@dataclass(kw_only=True)
class ToStorage(Op, label="to_storage"):
    """Containers moved into a cold-storage place (`target`, always named)."""

    target: str


@dataclass(kw_only=True)
class Incubation(Op):
    """Settings shared by a culture and a stand. `until`: a state checked under the microscope at the
    end; `until_visual`: a seen end point with no time (the next checkpoint); `consumed`: the planner
    already used it as the end of the device run before it."""

    time: str | None = None
    temp: str | None = None
    co2: str | None = None
    until: str | None = None
    until_visual: str | None = None
    consumed: bool = False


@dataclass(kw_only=True)
class Culture(Incubation, label="culture"):
    """Incubation in the incubator."""


@dataclass(kw_only=True)
class Stand(Incubation, label="stand"):
    """Standing at room temperature."""


@dataclass(kw_only=True)
class TransferLiquid(Op, label="transfer_liquid"):
    """`fraction`: only part is moved; `new_vessel`: into a new vessel like the first one; `layer`:
    layered onto the liquid just put into the target."""

    fraction: str | None = None
    new_vessel: bool = False
    layer: bool = False


@dataclass
class TransferSolid(Op, label="transfer_solid"):
    pass


@dataclass(kw_only=True)
class TakeOff(Op, label="take_off"):
    """A container lifted off the holder it stood in or on (a magnet, a rack, ice) and set down on the
    workspace ("remove the tube from the magnet")."""

    holder: str


@dataclass(kw_only=True)
class Place(Op, label="place"):
    """A container or other solid set down somewhere ("place the tube on ice"); `obj` None: the
    current container. `preposition` is the text's ("on", "in", "into")."""

    place: str
    preposition: str = "on"


# the closed set of operations (the planner has one handler for each)
OPERATION_CLASSES: tuple[type[Op], ...] = (
    Repeat, CycleStart, Cut, Count, Measure, Filter, RinseFilter, Wash, Centrifuge, DiscardSupernatant, TakeOut,
    DiscardSolid, RemoveMedium, ReplaceMedium, Add, Resuspend, Dilute, Shake, GradientDilution, Seed, Store,
    AddToWells, Observe, DeviceRun, Incubated, ToStorage, Culture, Stand, TransferLiquid, TransferSolid, Place, TakeOff)


OpRule = Callable[[Clause], list[Op] | None]

# "repeat the wash" with no count: the wash once more (convention default_repeat), so twice in total
_DEFAULT_REPEAT_TOTAL = 1 + int(_conv.value("default_repeat"))
SOLID_PIECES = f"{_conv.value('default_solid')} pieces"  # convention default_solid, for pieces moved

_OF = re.compile(r"(?:\d+(?:\.\d+)?\s*(?:mL|ml|μL|µL|uL|μl|ul|L)(?:\s*(?:/|per\s+)(?:well|tube|sample|plate|dish))?|(?:an?\s+)?(?:equal|appropriate|same|sufficient)\s+(?:volume|amount)|"
                 r"\d+(?:\.\d+)?(?:/\d+)?\s+vol(?:ume)?s?)(?:\s*\([^()]{1,30}\))?\s+(?:of\s+)", re.I)  # "an equal volume (60 µL) of"


_VERB_VOLUME = re.compile(r"^(?:\w+ly\s+)?(?:add|pipette|dispense)\s+(?:~\s*|about\s+|approximately\s+)?\d+(?:[.,]\d+)?(?:\s*[-–]\s*\d+(?:[.,]\d+)?)?\s*"
                          r"(?:mL|ml|μL|µL|uL|μl|ul|L)(?:\s*(?:/|per\s+)(?:well|tube|sample|plate|dish))?"  # "200 µL/well blocking buffer"
                          r"\s+(?!(?:of|to|into|onto|per|each|for|from|in|at|on|with|and|or|total|final|more|additional)\b)(?=[A-Za-z0-9])", re.I)
_END_POINT = re.compile(r"\b(?:until|till|so that|such that)\b.*$", re.I)


def _liquid(c: Clause, after: str | None = None) -> str | None:
    # "mix until the suspension is even" states an end point, not a liquid to add
    text = _END_POINT.sub("", c.text)
    m = _OF.search(text)
    first = _VERB_VOLUME.match(text)
    if first and (m is None or m.start() > first.end()):
        # rule added_volume_first: "add 5ml whole blood to a tube containing 5 ml of buffer" adds what
        # follows the verb's volume; a later "<volume> of" is what the destination holds
        return lx.liquid_after(text, first.end())
    if m:
        return lx.liquid_after(text, m.end())
    if after:
        m = _rx(after, re.I).search(text)
        if m:
            return lx.liquid_after(text, m.end())
    return None


def _target(c: Clause) -> str | None:
    return lx.container_after(c.text, ("into", "to", "onto", "on", "in", "inside"))


def _source(c: Clause) -> str | None:
    return lx.container_after(c.text, ("from", "in", "of"))


_rx = lru_cache(maxsize=None)(lambda pattern, flags=0: guarded(re.compile(pattern, flags)))
# cheaper per call than re.search's own cache lookup; guarded: a clause without the literals a match needs
# is not scanned (protoact.nlp.guarded; the same answers)


def _has(c: Clause, pattern: str) -> bool:
    return _rx(pattern).search(c.verb_low) is not None


# ------------------------------------------------------------------------------- recognisers


def op_repeat_previous(c: Clause) -> list[Op] | None:
    """ "Repeat the wash twice" / "repeat steps 2-3 three times"."""
    if not _has(c, r"^(?:repeat|perform .* again)\b"):
        return None
    if _repeat_times(c) is None and _has(c, r"\bintervals?\b|\bevery\s+(?:\d|few|other|hour|day|minute)|\b(?:periodically|hourly|daily)\b"):
        return None  # "repeat at 15 min intervals for 1 h": a schedule, no count of passes the text states
    return [Repeat(c, times=_repeat_times(c) or _DEFAULT_REPEAT_TOTAL)]


def op_cycle_start(c: Clause) -> list[Op] | None:
    """rule cycle_header (clauses.py): the named cycle ("Wash the cells: ...") starts here."""
    if not c.text.startswith("cycle start: "):
        return None
    return [CycleStart(c)]


_COUNT_MODIFIER = re.compile(
    r"^(?:(?:wash|rinse)\w*(?:\s+(?:the\s+)?(?:cells?|pellet|them))?|repeat(?:\s+(?:this|the)\s+(?:wash(?:ing)?|rinse|cycle|procedure|step))?|"
    r"perform\s+(?:this|the)\s+(?:wash(?:ing)?|rinse|cycle|procedure)|do\s+this|(?:the\s+)?(?:wash(?:ing)?|rinse|cycle)\s+(?:is|was)\s+(?:repeated|performed|done))"
    r"\s+(?:(?:a\s+)?total\s+of\s+)?(?:once|twice|thrice|(?:one|two|three|four|five|six|[1-6])\s*(?:times|x)|x\s?[1-6])"
    r"(?:\s+in\s+total|\s+altogether|\s+overall)?$", re.I)


def op_count_modifier(c: Clause) -> list[Op] | None:
    """rule count_modifier: a sentence that only states how often ("Wash twice in total.", "Repeat 3x.",
    "The wash is performed three times") sets the total of the cycle before it; it names no liquid."""
    if not _COUNT_MODIFIER.match(c.text.strip(" .")) or not c.times:
        return None
    return [Repeat(c, times=_repeat_times(c), cycle=True)]


def _repeat_times(c: Clause) -> int | None:
    """The total a repetition states: "repeat once" is the step once more, two times in all."""
    if c.times == 1 and re.search(r"\brepeat\w*\b.*\b(?:once|one more time)\b", c.text, re.I):
        return 2
    return c.times


def op_cut(c: Clause) -> list[Op] | None:
    if not _has(c, r"\b(?:cut|mince|chop|dice)\b") or _has(c, r"has been|have been|was|were"):
        return None
    m = re.search(r"\b(?:cut|mince|chop|dice)\s+(?:the\s+)?(.+?)(?:\s+(?:into|to|with|using)\b|[,.]|$)", c.text, re.I)
    obj = lx.clean_name(m.group(1)) if m else _conv.value("default_solid")
    return [Cut(c, obj=obj, size=c.size or _conv.value("default_piece_size"))]


def op_count(c: Clause) -> list[Op] | None:
    if not _has(c, r"\bcount(?:ing)?\b|hemocytometer|trypan"):
        return None
    return [Count(c)]


def op_measure(c: Clause) -> list[Op] | None:
    if not _has(c, r"absorbance|optical density|\bod\s*\d|plate reader|microplate"):
        return None
    return [Measure(c, wavelength=c.wavelength or _conv.value("default_wavelength"))]


def op_filter(c: Clause) -> list[Op] | None:
    # filtering is the clause's verb ("filter the lysate", "pass it through a strainer", "was filtered"),
    # not a participle naming a liquid ("0.02 µm filtered BSA") or a filter named as a thing ("discard the spin filter")
    if not _has(c, r"^(?:then\s+|and\s+|gently\s+|carefully\s+)?(?:filter|strain|sieve)\w*\b|\b(?:and|then|to)\s+(?:filter|strain|sieve)\b"
                   r"|\b(?:was|were|is|are|be|been)\s+(?:\w+\s+)?(?:filtered|strained|sieved)\b|\bfilter[- ]steril\w*"
                   r"|\b(?:pass\w*|pour\w*|run|push\w*|force\w*|pipett?e?\w*|filter\w*|strain\w*|\w+)\s+(?:\w+\s+){0,6}?through\s+"
                   r"(?:a |an |the )?(?:\S+\s+){0,3}?(?:mesh|strainer|screen|sieve|filter|membrane|gauze)\b"
                   r"|^(?:steril\w*|clarif\w*)\b.*\b(?:using|with|through)\s+(?:a |an |the )?(?:\S+\s+){0,3}?(?:filter|membrane)\b"):
        return None
    if _has(c, r"^(?:after filtration,?\s*)?(?:rinse|wash)"):
        return None
    # rule strainer_named_after_through: "filter the suspension through a 70 μm cell strainer sitting on a
    # 50 mL tube" -- the tool is the phrase after "through" (not the verb), the tube it sits on the target
    thr = re.search(r"\bthrough\s+", c.text, re.I)
    tool = (lx.filter_tool(c.text[thr.end():]) if thr else None) or lx.filter_tool(re.sub(r"^\s*filter\w*\s+", "", c.text, flags=re.I)) \
        or (f"{c.mesh} nylon mesh" if c.mesh else _conv.value("default_filter_tool"))
    if c.mesh and c.mesh not in tool.replace(" ", ""):
        tool = f"{c.mesh} {tool}"
    target = lx.container_after(c.text, ("into", "in")) if _has(c, r"collect|into") else None
    sits = re.search(r"\b(?:sitting|placed|mounted|set|resting|fitted)\s+(?:on(?:\s+top\s+of)?|onto|over|in)\s+", c.text, re.I)
    if target is None and sits:
        target = lx.first_container(c.text[sits.end():])
    source = lx.container_after(c.text[: sits.start()] if sits else c.text, ("in", "from"))
    return [Filter(c, vessel=source, target=target, tool=tool)]


def op_rinse_filter(c: Clause) -> list[Op] | None:
    if not _has(c, r"\b(?:rinse|wash)\b") or not _has(c, r"strainer|screen|mesh|filter|sieve"):
        return None
    liquid = _liquid(c, r"\bwith\s+") or None
    return [RinseFilter(c, liquid=liquid, volume=c.volume)]


def op_wash(c: Clause) -> list[Op] | None:
    # "clean" washes only as the clause's verb ("Clean the slide with ethanol"), not as an adjective ("a clean tube")
    if not _has(c, r"\b(?:wash|rinse)\w*\b|^(?:then\s+|and\s+)?clean\b"):
        return None
    # "blot the plate after the last wash", bench "discard rinse": every wash word is a noun after a
    # determiner, an ordinal or a verb of removal
    if not _has(c, r"^(?:then\s+|and\s+)?clean\b") and all(
            re.search(r"\b(?:the|a|an|each|every|this|that|last|first|final|second|third|next|previous|between|"
                      r"discard|remove|aspirate|decant|(?:pour|pipette|pipet|tip)\s+off)\s+$", c.low[:m.start()])
            for m in re.finditer(r"\b(?:wash|rinse)\w*\b", c.verb_low)):
        return None
    if _has(c, r"has been washed|have been washed|washed and"):
        return None
    liquid = _liquid(c, r"\bwith\s+") or _liquid(c, r"\bin\s+")
    if liquid and re.match(r"(?:once|twice|thrice|\d+\s*(?:x|×|times)\b|\d+(?:\.\d+)?\s*(?:mL|ml|μL|µL|L)\b)", liquid):
        liquid = None  # a count or a bare volume, not a liquid ("70% ethanol" is one)
    if liquid:
        liquid = re.sub(r"\s+(?:once|twice|thrice|\w+ times)$", "", liquid)
        liquid = re.sub(r"^(?:\d+(?:\.\d+)?\s*(?:mL|μL)\s+of\s+)", "", liquid)
    m = re.search(r"\b(?:wash|rinse)\w*\s+(?:the\s+)?(.+?)(?:\s+(?:with|in|using|once|twice|three|two|\d)\b|[,.]|$)", c.text, re.I)
    washed = lx.clean_name(m.group(1)) if m else None
    vessel = lx.first_container(c.text)
    by_centrifuge = _has(c, r"centrifug|microfug|\bspin(?:ning)?\b(?![-\s]?columns?\b)")
    return [Wash(c, liquid=liquid, volume=c.volume, vessel=vessel, obj=washed,
                 times=c.times or 1, centrifuge=by_centrifuge)]


def op_centrifuge(c: Clause) -> list[Op] | None:
    # "pellet the cells", and "pellet" opening a clause that states a run ("pellet beads at 500 g")
    pellet_run = _has(c, r"^(?:\w+ly\s+)?pellet\b") and (c.force or c.speed or c.duration)
    if not (_has(c, r"^(?:then\s+)?(?:\w+ly\s+)?centrifuge\b|\bcentrifug(?:e|ed|ation)\b(?!\s+(?:tubes?|bottles?|vials?|flasks?|cups?|buckets?|containers?|conicals?|plates?|rotors?)\b)|\bspin\b(?![-\s]?columns?\b)|\bpellet the\b") or pellet_run):
        return None
    if not (c.force or c.speed or c.duration):
        # "centrifuge the tube", "spin briefly at maximum speed", "give it a quick spin": a run whose
        # settings the text leaves unstated (or states only as a symbol)
        if _has(c, r"^(?:then\s+)?(?:\w+ly\s+(?:\([^()]*\)\s+)?)?(?:centrifug|spin\b)|\b(?:quick|brief|short|pulse)[- ]spin\b|\bspin\s+(?:\w+\s+)?(?:briefly|down)\b"
                   r"|\b(?:max(?:imum|imal)?|full|top)\s+speed\b|^(?:\w+ly\s+)?pellet\b.*\bby\s+(?:centrifug|spinn)\w*\b(?!.*\bor\b)"):
            return [Centrifuge(c)]
        return None
    ops = []
    if _has(c, r"\b(?:collect|transfer)\b.*\b(?:supernatant|suspension)\b"):
        ops.extend(op_transfer_liquid(c) or [])
    ops.append(Centrifuge(c, force=c.force, speed=c.speed, time=c.duration))
    return ops


def op_discard_supernatant(c: Clause) -> list[Op] | None:
    if not _has(c, r"supernatant") or not _has(c, r"\b(?:discard|remove|aspirate|decant|pour off)\b"):
        return None
    # rule removed_to_a_vessel: "remove the supernatant to a fresh tube" keeps it there
    moved = _REMOVED_TO.search(c.text)
    if moved and re.search(r"supernatant", moved.group("what"), re.I) and \
            (target := lx.container_after(c.text[moved.start("to"):], ("to", "into"))) and not re.search(r"\bwaste\b", target, re.I):
        return [TransferLiquid(c, liquid="supernatant", vessel=_source(c), target=target, volume=_amount_of_liquid(c))]
    return [DiscardSupernatant(c)]


def op_take_out(c: Clause) -> list[Op] | None:
    """rule take_out_of_incubator: "take the T25 out of the incubator" takes the vessel out
    (the planner writes it once: a timed culture has already taken it out)."""
    m = re.search(r"\b(?:remove|take)\s+(?:out\s+)?(?:the\s+)?(.+?)\s+(?:out\s+)?(?:of|from)\s+(?:the\s+)?incubator\b", c.text, re.I)
    if not m or not lx.first_container(m.group(1)):
        return None
    return [TakeOut(c, vessel=lx.first_container(m.group(1)))]


# the holders a container stands in or on while a step is done, none of them a device with a primitive
_TAKEN_OFF = re.compile(r"^(?:\w+ly\s+)?(?:remove|take|lift)\s+(?P<what>[^,;]+?)\s+(?:out\s+of|off(?:\s+of)?|from)\s+(?:the\s+|a\s+)?"
                        r"(?P<holder>magnet(?:ic)?(?:\s+(?:stand|rack|separator|plate|device))?|(?:tube\s+)?rack|ice(?:\s+bucket)?)"
                        r"(?:\s+(?:holder|stand))?\s*$", re.I)  # (the clause is the lifting alone)


def op_take_off(c: Clause) -> list[Op] | None:
    """rule taken_off_its_holder: "remove the tube from the magnet", "take the plate off the magnetic stand":
    the container is lifted off and set down on the workspace (nothing is drawn off or discarded)."""
    m = _TAKEN_OFF.match(c.text.strip())
    if not m or not (vessel := lx.first_container(m.group("what"))):
        return None
    return [TakeOff(c, vessel=vessel, holder=m.group("holder").lower())]


def op_remove_medium(c: Clause) -> list[Op] | None:
    if not _has(c, r"\b(?:discard|remove|aspirate|decant|pour off|withdraw)\b"):
        return None
    if _has(c, r"supernatant"):
        return None
    if _has(c, r"\band\s+(?:\w+ly\s+)?(?:transfer|put|place|move|dispense|add|pour|load|return)\s+(?:it|them)\b"):
        return None  # "aspirate the layer ... and transfer it into a tube": what is drawn up is kept
    if _has(c, r"\b(?:discard|remove)\s+(?:the\s+)?(?:\w+\s+){0,2}(?:tissue|aorta|organ|fragments|pieces|debris)\b"):
        m = re.search(r"\b(?:discard|remove)\s+(?:the\s+)?(.+?)(?:\s+(?:from|into)\b|[,.]|$)", c.text, re.I)
        return [DiscardSolid(c, obj=lx.clean_name(m.group(1)) if m else _conv.value("default_solid"), vessel=_source(c))]
    # (the liquid ends before a manner phrase: "remove the coating solution by flicking the plate")
    m = re.search(r"\b(?:discard|remove|aspirate|decant|withdraw)\s+(?:off\s+)?(?:the\s+)?(.+?)(?:\s+(?:from|in|by|with|using|into|onto|over)\b|[,.]|$)", c.text, re.I)
    liquid = lx.clean_name(m.group(1)) if m else _conv.value("default_medium")
    if liquid.lower() in ("it", "them", "solution", "liquid") or re.fullmatch(r"(?:(?:each|every|all|both)\s+(?:of\s+)?)?(?:the\s+)?wells?",
                                                                            liquid, re.I):
        liquid = "solution"  # ("aspirate each well": the wells are where the liquid is drawn from)
    # rule removed_to_a_vessel: "remove the upper phase to a fresh tube" keeps what it removes: it is moved there
    moved = _REMOVED_TO.search(c.text)
    if moved and (target := lx.container_after(c.text[moved.start("to"):], ("to", "into"))) and not re.search(r"\bwaste\b", target, re.I):
        return [TransferLiquid(c, liquid=lx.clean_name(moved.group("what")), vessel=_source(c), target=target)]
    # rule removed_thing_is_a_container: "remove the cryovial from the tank" moves a container
    if m and lx.first_container(liquid) and not lx.is_liquid_word(liquid):
        return None
    return [RemoveMedium(c, liquid=liquid, vessel=_source(c))]


_REMOVED_TO = re.compile(r"\b(?:remove|withdraw)\s+(?:off\s+)?(?:the\s+)?(?P<what>[^,;]+?)\s+(?:\w+ly\s+)?(?P<to>to|into)\s+"
                         r"(?:an?|the|each)\s+", re.I)


def op_replace_medium(c: Clause) -> list[Op] | None:
    if not _has(c, r"\b(?:replace|change|refresh|renew)\b.*\b(?:medium|media)\b|\bmedium (?:change|replacement)\b"
                   r"|^(?:\w+ly\s+)?replace\s+(?:it\s+|them\s+)?with\s+(?:\S+\s+){0,3}?(?:new|fresh)\b"):
        return None
    return [ReplaceMedium(c, liquid=_liquid(c, r"\bwith\s+"), volume=c.volume)]


# a product name such as "PB1 Resuspension Buffer" names a liquid, not a resuspension (rule product_name_not_verb)
_NAMED_PRODUCT = re.compile(r"\b(?:[A-Z0-9][\w-]*\s+)*(?:Re-?[Ss]uspension|Resuspending)\s+(?:Buffer|Solution|Medium|Reagent|Mix)\b")


def op_resuspend(c: Clause) -> list[Op] | None:
    if _NAMED_PRODUCT.search(c.text) and not re.search(r"resuspen", _NAMED_PRODUCT.sub("", c.text), re.I):
        return None
    # ("dissolve the pellet in 30 µL of water": a pellet taken up in a measured liquid)
    # (an elided object, "... and dissolved in 50 µL of TE", is the pellet of the clause before)
    dissolve = _has(c, r"^(?:\w+ly\s+)?(?:dissolve|redissolve)\s+(?:(?:the\s+)?(?:\w+\s+)?(?:pellets?|it|them|dna|rna)\s+)?in\b") and _OF.search(c.text)
    if not (_has(c, r"resuspen|re-suspen|pipet\w* up and down|triturat|blow\w* (?:gently|repeatedly)|\bmix\w*\b.*\bby (?:gentle |repeated )?pipet|pipet\w* (?:gently |repeatedly )?to (?:mix|break up|disperse|dissociate|separate)"
               r"|^(?:\w+ly\s+)?pipette(?:\s+(?:gently|slowly|repeatedly|several times|\d+\s*(?:x|times)))?$|\bmix\w*\s+(?:\w+\s+)?with\s+(?:an?\s+|the\s+)?(?:[\w-]+\s+)?pipet\w*(?:\s+tips?)?$")
            or dissolve):
        return None
    liquid = _liquid(c) or _liquid(c, r"\bin\s+(?:fresh\s+)?")
    # a name after a measured volume ("in 250 µL of P1") is a liquid whatever the name; a bare name
    # must read as one ("in the tube" is none)
    if liquid and not lx.is_liquid_word(liquid) and not (_OF.search(c.text) and re.match(r"[A-Za-z0-9]", liquid)):
        liquid = None
    ops = []
    if liquid:
        ops.append(Add(c, liquid=liquid, volume=c.volume))
    ops.append(Resuspend(c))
    return ops


_DILUENT_AMOUNT = re.compile(r"\b(?:with|in|using)\s+(?:~\s*|about\s+)?(?P<v>\d+(?:[.,]\d+)?\s*(?:mL|ml|μL|µL|uL|ul|µl|μl))\s+(?:of\s+)?(?=[^\d\s])")


def op_dilute(c: Clause) -> list[Op] | None:
    # rule adjust_density_is_dilution: "adjust to 3 × 10^5 cells/mL (density)" is a dilution
    if _has(c, r"\badjust\w*\b.*\b(?:density|concentration)\b") and c.density:
        return [Dilute(c, liquid=None, density=c.density)]
    if not _has(c, r"\bdilut") or _has(c, r"serial|gradient"):
        return None
    # rule diluted_as_adjective (2): "the diluted blood" / "the diluted suspension" names what was diluted
    if not _has(c, r"\bdilut(?:e|es|ing|ion)\b|\bdiluted\s+(?:to|with|in|using|by|\d)"):
        return None
    # rule dilution_as_noun: "pipette 50 μL of every dilution into its well" adds a ready-made dilution
    if _has(c, r"\bof\s+(?:each|every|the)\s+dilutions?\b"):
        return None
    # rule dilution_as_noun (2): "add 100 μL of drug dilution per well" adds a ready-made dilution
    if _has(c, r"^(?:then\s+)?(?:add|dispense|pipette|transfer)\b.*\bdilutions?\b") and not _has(c, r"\bdilute\b"):
        return None
    # rule diluted_as_adjective: "pipette 50 μL of drug diluted in RPMI per well" adds
    # a ready-made solution; only diluting the cells / suspension is a cell dilution
    if _has(c, r"\b(?:substance|compound|drug|reagent|solution)s?\s+(?:\w+\s+)?diluted\b") and not _has(c, r"\bdilute\s+(?:the\s+)?(?:cells?|cell suspension|suspension)"):
        return None
    liquid = _liquid(c, r"\b(?:with|in|using)\s+(?:fresh\s+)?")
    volume = c.volume
    # rule diluent_carries_its_amount: "dilute 1 ml of the lysate with 4 ml of PBS" adds the 4 ml of PBS;
    # the 1 ml is what is diluted
    # ("using 5 µl in 45 µl TE": the last amount that names its liquid is the diluent's)
    with_amount = next((m for m in reversed(list(_DILUENT_AMOUNT.finditer(c.text))) if lx.liquid_after(c.text, m.end())), None)
    if with_amount:
        liquid, volume = lx.liquid_after(c.text, with_amount.end()), q.find_volume(with_amount.group("v"))
    # rule same_liquid_is_the_last_one: "with the same medium" is the liquid used last (the planner's)
    if _has(c, r"\b(?:with|in|using)\s+the\s+same\s+(?:medium|media|solution|buffer)\b"):
        liquid = None
    # rule no_density_dilution: "Dilute the blood with 5 mL of PBS (and mix gently)" states an amount and
    # no target density: a plain addition of that amount (+ the mixing asked for), no count
    if not c.density and volume and liquid and not _has(c, r"\bdensity|concentration|cells?\s*/"):
        liquid = re.sub(r"^\d+(?:\.\d+)?\s*(?:mL|ml|μL|µL|uL)\s+of\s+", "", liquid)
        ops = [Add(c, liquid=liquid, volume=volume)]
        if _has(c, r"\bmix\w*|\bswirl|\binvert"):
            ops.append(Shake(c))
        return ops
    return [Dilute(c, liquid=liquid, density=c.density)]


def op_gradient(c: Clause) -> list[Op] | None:
    # a gradient by itself is most often a density gradient (sucrose, CsCl, Percoll layers: a
    # centrifugation medium), no concentration series of a test substance: only a dilution series is
    if not _has(c, r"serial(?:ly)? dilut|dilution series|gradient dilut|concentration gradient|series of concentrations"):
        return None
    if _has(c, r"\b(?:add|each well)\b"):
        return None
    return [GradientDilution(c, liquid=_liquid(c, r"\b(?:with|in)\s+"))]


def op_seed(c: Clause) -> list[Op] | None:
    if not _has(c, r"\b(?:seed|plate (?:the )?cells|inoculat)"):
        return None
    plate = None
    for _, name in lx.containers(c.text):
        plate = name
    # rule seed_into_medium: "seed 2 x 10^6 cells into a new flask with 15 mL of medium": the medium is what the
    # vessel holds (it goes in first), not the amount of suspension seeded
    # ("each holding 12 ml of medium", "containing 10 ml of medium": the same)
    medium = _WITH_MEASURED.search(c.text) or _HOLDING_MEASURED.search(c.text)
    if medium and c.volume == q.find_volume(medium.group("amount")) and (liquid := lx.liquid_after(c.text, medium.end())) \
            and lx.is_liquid_word(liquid):
        return [Add(c, liquid=liquid, volume=c.volume, target=plate, prefill=True), Seed(c, target=plate, density=c.density)]
    return [Seed(c, target=plate, volume=c.volume, density=c.density)]


# aliquoting as the operation ("aliquot the lysate", "divide into 50 µL aliquots", "pipette 100 µL aliquots of
# the cells into tubes"), not aliquots that already exist ("rock the aliquots for 20 min", "thaw one aliquot")
_ALIQUOTING = (r"^(?:\w+ly\s+)?aliquot\b|\baliquot(?:ed|ing|ted|ting)\b|\b(?:into|in)\s+(?:\S+\s+){0,3}?aliquots?\b|\b(?:make|prepare|divide|split)\b.*\baliquots\b|"
               r"^(?:\w+ly\s+)?(?:pipet\w*|dispens\w*|distribut\w*|transfer\w*)\b.*\baliquots\b")


def op_store(c: Clause) -> list[Op] | None:
    if not _has(c, _ALIQUOTING + r"|cryovial|cryopreservation (?:tube|vial)|freezing (?:tube|vial)|cryotube"):
        return None
    # rule store_needs_aliquoting: taking a cryovial out of storage or moving vials is no aliquoting
    if not _has(c, _ALIQUOTING + r"|dispens|distribut|divid|split|\b(?:into|to)\s+(?:each|every|\d+|several|the)?\s*(?:cryo|freezing|cryopreservation)"):
        return None
    if _has(c, r"\b(?:remove|take)\b.*\bfrom\b"):
        return None
    container = None
    for _, name in lx.containers(c.text):
        container = name
    return [Store(c, target=container or _conv.value("default_storage_vials"), volume=c.volume)]


def op_store_at(c: Clause) -> list[Op] | None:
    """rule store_at_temperature: "store the DNA at -20 °C" puts the sample into cold storage held at
    that temperature. The text names no device, so the program's device stays unnamed; the planner
    only needs to know it is a store that is not started. How long it may stay ("for up to a week")
    is no wait."""
    if not _has(c, r"^(?:\w+ly\s+)?(?:store|freeze)\b") or not c.temperature:
        return None
    degrees = _degrees(c.temperature)
    if degrees > 10:
        return None  # "store at room temperature": left on the bench, no device
    named = _device_of(c)
    device = named or ("freezer" if degrees < 0 else "refrigerator")
    return [DeviceRun(c, device=device, vessel=lx.first_container(c.text), temp=c.temperature)]


def op_add_to_wells(c: Clause) -> list[Op] | None:
    if not _has(c, r"each well|every well|per well|all wells|to the (?:\w+\s+)?wells\b|into the (?:\w+\s+)?wells\b"):
        return None
    if _has(c, r"\bseed"):
        return None
    if _has(c, r"^(?:then\s+)?(?:\w+ly\s+)?(?:remove|aspirate|discard|decant|withdraw|empty|(?:pour|pipette|pipet|tip|suck)\s+off)\b"):
        return None  # "remove the medium from each well" takes liquid out of the wells; nothing is added
    liquid = _liquid(c) or _liquid(c, r"\badd\s+")
    if liquid and q.find_volume(liquid) and not re.search(r"[A-Za-z]{3,}", re.sub(r"\d+(?:\.\d+)?\s*(?:mL|ml|μL|µL|uL)", "", liquid)):
        liquid = None  # rule bare_volume_to_wells: "put 50 μL per well" names no liquid
    return [AddToWells(c, liquid=liquid, volume=c.volume, target=lx.first_container(c.text))]


def op_observe(c: Clause) -> list[Op] | None:
    if not _has(c, r"microscop(?!e\s+slides?\b)|\bobserve|\bexamine|\bcheck (?:the )?cells"):
        return None
    return [Observe(c, vessel=lx.first_container(c.text))]


def _device_of(c: Clause) -> str | None:
    for _, name in lx.devices(c.text):
        if name not in ("centrifuge", "incubator"):
            return name
    return None


def op_device_run(c: Clause) -> list[Op] | None:
    """Agitation on a shaker with its settings, or a run in a water bath."""
    device = _device_of(c)
    if device is None:
        return None
    return [DeviceRun(c, device=device, vessel=lx.first_container(c.text),
                      temp=c.temperature, speed=c.speed, time=c.duration)]


_ALREADY_CULTURED = re.compile(r"^(?:after|once|when)\s+(?:the\s+)?(?:[\w-]+\s+){0,3}?(?:cells?|tissues?|cultures?|\w+)\s+(?:have|has)\s+been\s+(?:cultured|incubated|grown|maintained)\b", re.I)


_AFTER_TIME = re.compile(r"^(?:after|following)\s+(?:another\s+|an additional\s+)?[\d.\-–]+\s*(?:h|hours?|d|days?|min|minutes?)(?:\s+of\s+(?:culture|culturing|incubation|freezing|storage|cryopreservation))?$", re.I)


def op_after_time(c: Clause) -> list[Op] | None:
    """rule bare_time_ends_incubation: "After 5 days, ..." right after an open-ended incubation is the
    length of that incubation (the planner ignores it when nothing is incubating)."""
    if not _AFTER_TIME.match(c.text.strip()) or not c.duration:
        return None
    return [Incubated(c, time=c.duration, bare=True)]


# rule containers_to_storage: "move the vials into the LN2 dewar" moves the containers
# (not their contents) into a cold-storage place
_TO_STORAGE = re.compile(r"^(?:((?:after|the\s+next\s+day|next\s+day|on\s+the\s+next\s+day)\b[^,]*?),\s*)?(?:then\s+)?(?:transfer|move|place|put)\s+"
                         r"(?:them|it|(?P<what>(?:the\s+|all\s+(?:the\s+)?|these\s+)?(?:[\w-]+\s+){0,2}?(?:vials|cryovials|tubes|cryotubes|boxes|racks|"
                         r"samples|aliquots|straws)))\s+(?:to|into|in)\s+(?:an?\s+|the\s+)?"
                         r"((?:[\w°℃-]+\s+){0,3}?(?:storage\s+tank|tank|dewar)|liquid\s+nitrogen|LN2|LN₂)\b", re.I)


def op_to_storage(c: Clause) -> list[Op] | None:
    m = _TO_STORAGE.match(c.text.strip())
    if not m or _has(c, r"suspension|supernatant|liquid(?![- ]nitrogen)|medium|solution"):
        return None
    what = lx.clean_name(m.group("what")) if m.group("what") else None
    ops = [ToStorage(c, target=lx.clean_name(m.group(3)), vessel=what)]
    if m.group(1) and (t := q.find_duration(m.group(1))):  # "After 6 h of freezing, move them to ..."
        ops.insert(0, Incubated(c, time=t, bare=True))
    return ops


def _degrees(temperature: str) -> float:
    """The (lower) number of a spelled temperature ("95℃", "55-60℃"), or +inf when there is none."""
    m = re.match(r"-?\d+(?:\.\d+)?", temperature)
    return float(m.group(0)) if m else float("inf")


_ALLOWED_TO = re.compile(r"^(?:\w+ly\s+)?allow\s+(?:(?!to\b)[\w-]+\s+){0,5}?(?:to\s+)?(?:form|adsorb|proceed|react|settle|sit|stand|bind|"
                         r"develop|diffuse|expand|equilibrate|solidify|set|polymeri[sz]e|air[- ]?dry|dry|cool|warm|incubate|rest|"
                         r"recover|attach|hybridi[sz]e|anneal|absorb|soak|stain|clot|complex)\b", re.I)


# rule treated_with_a_measured_liquid: "detach the cells with 2 ml of TrypLE for 5 min at 37 °C", "block the
# membrane in 10 ml of blocking buffer for 1 h": the measured liquid is added, then held for the time stated
# (on the bench at room temperature, or on ice; otherwise in a device the text may leave unnamed)
_TREATING = re.compile(r"^(?:\w+ly\s+)?(?:detach|dissociate|trypsini[sz]e|treat|expose|block)\b", re.I)


def op_treat_with(c: Clause) -> list[Op] | None:
    if not _TREATING.match(c.text.strip()) or _several_measured_liquids(c.text) \
            or not (added := _in_measured_liquid(c, _USING_MEASURED)):
        return None  # (several measured liquids: which is applied is not read, see why_not_read)
    if not c.duration:
        return added
    on_bench = q.bench_temperature(c.text) is not None or (c.temperature is not None and _degrees(c.temperature) <= 25)
    return [*added, (Stand if on_bench else Culture)(c, time=c.duration, temp=c.temperature, co2=c.co2)]


def op_culture(c: Clause) -> list[Op] | None:
    """Incubation in the incubator (37 °C / CO2 / "culture"), or standing at room temperature."""
    # rule already_cultured_is_a_wait: "Once the culture has grown for 2 days, ..." states the
    # end of an incubation in progress: a wait monitor and taking the vessel out, not a new incubation
    if _ALREADY_CULTURED.search(c.text) and c.duration:
        return [Incubated(c, time=c.duration)]
    # a hold at a temperature ("heat for 10 min at 95 °C", "cool on ice for 2 min", "thaw at room
    # temperature for 5 min") is an incubation of the sample when the clause states how long
    held = bool(c.duration) and _has(c, r"^(?:\w+\s+){0,2}(?:heat\w*|warm\w*|bak(?:e|ed|ing)|cool\w*|chill\w*|thaw\w*|"
                                        r"dry|dried|drying|air-dry\w*|equilibrat\w*)\b"
                                        r"|^(?:place|put|set|keep|hold|leave|store)\b(?:(?!\b(?:in|into|onto)\s+(?:a|an|the)\b).)*"
                                        r"\b(?:on ice\b|at\s+-?\d|at room temp|at rt\b)")
    # "culture" as a verb ("culture the cells", "were cultured", "culturing"), not the noun ("1 mL of culture")
    # "grow overnight at 30 °C with shaking": growing for a stated time or at a stated temperature is a culture
    grown = bool(c.duration or c.temperature) and _has(c, r"^(?:\w+ly\s+|then\s+)?grow(?:n|s|ing)?\b")
    # "allow the RNP to form for 15 min", "allow the phage to adsorb for 1 h at 37 °C": a process left to run
    # for a stated time is a wait (on the bench, or at the stated temperature)
    allowed = bool(c.duration) and _ALLOWED_TO.search(c.low) is not None  # (not verb_low: "proceed" is no participle)
    if not held and not grown and not allowed and not _has(c, r"\b(?:incubat\w*|(?:^|\b(?:and|then|to|were|was|are|be|is)\s+)cultur(?:e|ed|ing)\b|"
                                r"cultured\b|culturing\b|return\w* .*incubator|place\w* .*incubator|digest\w*|"
                                r"stand\b|allow\w* .*to stand|leave\b|left\b|let .*sit|keep\b|^(?:\w+ly\s+|then\s+)?wait\b)"):
        return None
    if _has(c, r"culture (?:medium|media|dish|flask|plate|vessel)") and not _has(c, r"\b(?:incubat|cultur(?:e|ed|ing)\s+(?:for|at|in|the|them|it|overnight|until))|incubator|continue"):
        return None
    # the bench's temperature in any spelling the quantity reader knows ("room temp", "RT", "r.t.", "on ice")
    on_bench = q.bench_temperature(c.text) is not None and (c.temperature is None or _degrees(c.temperature) <= 25)
    room = (on_bench or _has(c, r"room temperature|\bstand(?:ing)?\b|\bleave\b|\bleft\b|let .*sit|\bkeep\b|\bon ice\b|"
                                r"^(?:\w+ly\s+|then\s+)?wait\b")) and not _has(c, r"incubator|co2|co₂|37")
    if held:  # on ice, at room temperature or below: the bench; warmer: a device (named, or unnamed with conventions off)
        room = on_bench or _has(c, r"\bon ice\b|\bice\b|room temp\w*|\brt\b") or (c.temperature is not None and _degrees(c.temperature) <= 25)
        room = room or (c.temperature is None and not _has(c, r"heat|warm|bak|oven|block|bath|denatur"))
    if allowed:
        room = c.temperature is None or _degrees(c.temperature) <= 25
    kind = Stand if room else Culture
    # rule until_state_is_checked: "incubate ... for 2 min until the cells round up and detach" ends with
    # taking the vessel out and checking that state under the microscope
    until = re.search(r"\buntil\s+(.+)$", c.text, re.I)
    until_state = until.group(1) if until and c.duration and is_state_condition(until.group(1)) else None
    vessel = None
    for _, name in lx.containers(c.text):
        if "medium" not in name.lower():
            vessel = name
    # rule until_visual_end_point: "leave it in the bath until only a small ice crystal remains" -- no time,
    # the end is something seen; it becomes the next checkpoint (read by the device run before it)
    visual = None
    if until and not c.duration and re.search(r"\b(?:remains?|thaw\w*|melt\w*|dissolv\w*|turns?|becomes?|is|are|appears?|"
                                               r"disappears?|clears?|visible|gone)\b", until.group(1), re.I):
        visual = until.group(1).strip(" .")
        visual = re.sub(r"^only\s+(a|an)\s+(.+?)\s+remains?$", r"Only \1 \2 remains in the vessel", visual, flags=re.I)
    return [kind(c, vessel=vessel, time=c.duration, temp=c.temperature, co2=c.co2, until=until_state,
                 until_visual=visual)]


def op_transfer_solid(c: Clause) -> list[Op] | None:
    if not _has(c, r"\b(?:transfer|move|place|put)\b") or _has(c, r"suspension|supernatant|liquid|mixture|medium"):
        return None
    if not lx.TISSUE_RE.search(c.low):
        return None
    m = re.search(r"\b(?:transfer|move|place|put)\s+(?:the\s+)?(.+?)(?:\s+(?:from|into|to|onto|on|in|with|using|by|at|for)\b|[,.]|$)", c.text, re.I)
    if m and lx.first_container(m.group(1)):
        return None  # "place the sample tube on ice" moves a container (op_place), not tissue
    return [TransferSolid(c, obj=lx.clean_name(m.group(1)) if m else SOLID_PIECES, vessel=lx.container_after(c.text, ("from",)),
               target=_target(c))]


# "set up a reaction", "put together the mix" prepare something: no object is moved
_PLACE = re.compile(r"^(?:\w+ly\s+)?(?:place|put|set|stand|return)\s+(?!(?:up|together|aside\s+time|out)\b)(?:(?P<obj>(?:the|a|an|each|all|your|both)?\s*[^,;]*?)\s+)??"
                    r"(?P<prep>on|onto|in|into|inside)\s+(?P<place>[^,;]+?)(?=\s+(?:for|at|until|till|to|and|with|while|so|before|after|"
                    r"overnight|immediately)\b|[,;]|\.(?!\d)|$)", re.I)
# "return the tube to ice": only "return" takes its place with "to"
_RETURN_TO = re.compile(r"^(?:\w+ly\s+)?return\s+(?:(?P<obj>(?:the|a|an|each|all|your|both)?\s*[^,;]*?)\s+)??"
                        r"(?P<prep>to)\s+(?P<place>[^,;]+?)(?=\s+(?:for|at|until|till|and|with|while|before|after|immediately)\b|[,;.]|$)", re.I)
_NOT_A_PLACE = re.compile(r"^(?:the\s+)?(?:dark|darkness|light|order|turn|place|position|advance|use|case|parallel|duplicate|"
                          r"triplicate|total|addition|each|every|between|half|series)\b", re.I)


def op_place(c: Clause) -> list[Op] | None:
    """rule place_object: "place the tube on ice", "put the column into a new tube": a container or
    other solid is picked up and set down. Nothing liquid is placed ("place 1 mL of medium in the
    dish" is an addition), and "in the dark" or "in order" is no place."""
    m = _PLACE.match(c.text.strip()) or _RETURN_TO.match(c.text.strip())
    if not m or _NOT_A_PLACE.match(m.group("place")):
        return None
    obj = (m.group("obj") or "").strip()
    if obj and (_OF.search(obj) or q.find_volume(obj) or lx.is_liquid_word(obj.split()[-1])):
        return None
    if obj.lower() in ("it", "them", "this", "these", "samples", "the samples", "sample", "the sample"):
        obj = ""
    place = lx.clean_name(m.group("place"))
    if not place or not re.search(r"[a-z]{2,}", place, re.I):
        return None
    if lx.devices(place) or re.search(r"\b(?:incubator|centrifuge|rotor)\b", place, re.I):
        return None  # into a device: loading it is part of that device's run (its own rules)
    obj = re.sub(r"\s+back$", "", obj)
    return [Place(c, obj=lx.clean_name(obj) if obj else None, place=place, preposition=m.group("prep").lower())]


_TAKEN_UP_IN = re.compile(r"^(?:\w+ly\s+)?(?:collect|harvest)\s+(?:the\s+)?(?:[\w-]+\s+)?cells?\s+in\s+(?:~\s*)?"
                          r"(?P<v>\d+(?:[.,]\d+)?\s*(?:mL|ml|μL|µL|uL|ul|µl|μl))\s+(?:of\s+)?", re.I)


# rule moved_object_is_no_liquid: "move the coverslip, cells facing up, into the dish": what the verb moves is
# a thing (a container, a slide, a membrane), whatever liquid or cells the rest of the clause names
_MOVED_THING = re.compile(r"^(?:\w+ly\s+)?(?:transfer|move)\s+(?:the\s+|a\s+|each\s+|this\s+)?(?:[\w-]+\s+)?"
                          r"(?P<head>" + "|".join(sorted((re.escape(h) for h in lx.CONTAINER_HEADS), key=len, reverse=True))
                          + r"|cover\s?glass(?:es)?|cover\s?slips?|slides?|membranes?|filters?|gels?|grids?|sections?)"
                          r"(?=\s*[,;]|\s+(?:to|into|onto|from|in|with|back)\b|\s*$)", re.I)


def op_transfer_liquid(c: Clause) -> list[Op] | None:
    if not _has(c, r"\b(?:transfer|collect|move|pour|harvest)\b"):
        return None
    if (thing := _MOVED_THING.match(c.text.strip())) is not None:
        # the vessel it goes into may be filled first ("to a fresh plate containing 1 mL of buffer")
        # ("move the column into a fresh collection tube": the thing itself is moved, into that vessel)
        target = _target(c)
        if target is None:
            return None
        prefill = _prefill(c, target)
        obj = lx.clean_name(re.sub(r"^(?:\w+ly\s+)?(?:transfer|move)\s+", "", thing.group(0), flags=re.I))
        return [*([prefill] if prefill else []), Place(c, obj=obj, place=target, preposition="into")]
    if not _has(c, r"suspension|supernatant|liquid|mixture|filtrate|cells|digest|contents|solution|layer|particles|everything|\bphase\b"):
        # "move them into a dish" right after resuspending: the cells
        if not (_has(c, r"^(?:transfer|move)\s+(?:them|it)\b") and _target(c)):
            return _measured_transfer(c) or _named_liquid_transfer(c)
    # rule collected_in_a_liquid: "collect the cells in 7 ml of medium" takes the cells up in that liquid
    # (an addition and a resuspension where they are); no amount of them is moved anywhere
    taken_up = _TAKEN_UP_IN.search(c.text)
    if taken_up and not _target(c) and (liquid := lx.liquid_after(c.text, taken_up.end())):
        return [Add(c, liquid=liquid, volume=q.find_volume(taken_up.group("v"))), Resuspend(c)]
    what = "supernatant" if _has(c, r"supernatant") else "cell suspension"
    if _has(c, r"mixture"):
        what = "mixture"
    target = _target(c)
    fraction = None
    m = re.search(r"\b(one[- ]third|one[- ]half|half|a third|a quarter|one[- ]quarter|\d+/\d+)\b", c.low)
    # rule ordinal_is_no_fraction: "into a third 15 mL centrifuge tube" names a container
    if m and not _ORDINAL_CONTAINER.match(c.text[m.end():]):
        fraction = m.group(1)
    # rule layer_is_the_liquid: "collect the white ring of mononuclear cells at the interface" moves
    # that layer (it names what is moved)
    lm = _LAYER.search(c.text)
    if lm and what == "cell suspension":
        what = lx.clean_name(lm.group(1))
    # rule prefilled_target: "seed 0.2 mL of cells into a dish holding 3 mL of
    # medium": the medium goes into the dish first, then the suspension
    prefill = _prefill(c, target)
    if prefill is not None:
        return [prefill, TransferLiquid(c, liquid=what, vessel=lx.container_after(c.text, ("from",)), target=target,
                                        volume=c.volume if c.volume != prefill.volume else None, fraction=fraction)]
    into_liquid = re.search(r"\binto\s+(\d+(?:\.\d+)?\s*(?:mL|ml|μL|µL))\s+of\s+", c.text)
    if into_liquid and target is None:
        ops = [TransferLiquid(c, liquid=what, vessel=lx.container_after(c.text, ("from",)), target=None,
                              fraction=fraction or "part", new_vessel=True),
               Add(c, liquid=lx.liquid_after(c.text, into_liquid.end()), volume=q.find_volume(into_liquid.group(1)))]
        if re.search(r"\bcultur", c.low[into_liquid.end():]):
            ops.append(Culture(c, time=c.duration, temp=c.temperature, co2=c.co2))
        return ops
    return [TransferLiquid(c, liquid=what, vessel=lx.container_after(c.text, ("from",)), target=target,
                           volume=_amount_of_liquid(c), fraction=fraction)]


_PREFILLED = re.compile(r"\b(?:into|to)\s+(?:an?\s+|the\s+)?(?:new\s+|fresh\s+)?(.+?)\s+(?:containing|holding|with|pre-?filled with|"
                        r"(?:that|which)\s+(?:already\s+)?(?:contains|holds|has))\s+(\d+(?:\.\d+)?\s*(?:mL|ml|μL|µL|uL|ul|µl|μl))\s+of\s+")


def _prefill(c: Clause, target: str | None) -> Add | None:
    """The addition that fills the destination first ("into a dish holding 3 mL of medium"), or None."""
    prefilled = _PREFILLED.search(c.text)
    if not prefilled or not target:
        return None
    liquid = lx.liquid_after(c.text, prefilled.end())
    return Add(c, liquid=liquid, volume=q.find_volume(prefilled.group(2)), target=target, prefill=True) if liquid else None


_ORDINAL_CONTAINER = re.compile(r"\s+(?:\d+(?:\.\d+)?\s*(?:mL|ml)\s+)?(?:[\w-]+\s+){0,2}?(?:tube|flask|dish|plate|vial|bottle|beaker)s?\b", re.I)
_LAYER = re.compile(r"\b(?:collect|harvest|aspirate|transfer|remove|take|pipette off)\s+(?:off\s+)?(?:the\s+)?((?:[\w-]+\s+){0,4}?(?:ring|layer|band|interphase|phase)"
                    r"(?:\s+of\s+(?:[\w-]+\s+){0,2}?cells?)?)", re.I)


# rule measured_draw_is_a_transfer: "transfer 500 µL of the culture into a tube", "take 2 mL of the
# lysate and put it into a fresh tube": a stated amount of a named liquid drawn and given a destination
# is one transfer of that liquid (the destination's own contents, "a tube containing 1 mL of
# glycerol", go in first)
_MEASURED_DRAW = re.compile(r"^(?:\w+ly\s+)?(?:transfer|move|pour|take|remove|withdraw|draw(?:\s+off|\s+up)?|pipette(?:\s+off)?)\s+"
                            r"(?:~\s*|about\s+|approximately\s+)?(?P<volume>\d+(?:[.,]\d+)?\s*(?:mL|ml|μL|µL|uL|ul|µl|μl))\s+of\s+", re.I)


# "move the eluate to a fresh tube", "transfer the 640 µl extract into a clean tube", "transfer 2 mL to a
# conical tube": a liquid (named, or measured and left unnamed) moved from the current vessel into the
# vessel named. An object phrase that names a container ("transfer the column to ...") moves no liquid.
_MOVED_LIQUID = re.compile(r"^(?:\w+ly\s+)?(?P<verb>transfer|pour|move|load|apply)\s+(?P<what>(?:all\s+(?:of\s+)?)?(?:the\s+|your\s+|each\s+)?[^,;]*?)\s*"
                           r"\b(?:(?:in|on)?to|on)\s+(?:an?|the|one|two|each|fresh|new|clean|\d)", re.I)
_LIQUID_PRODUCT = re.compile(r"^(?:(?:~\s*)?\d+(?:[.,]\d+)?\s*(?:[µμu]l|ml)\s+(?:of\s+)?(?:the\s+)?)?(?:[\w-]+\s+){0,3}?"
                             r"(?:elu(?:ate|ant|ent)|lysates?|extracts?|librar(?:y|ies)|homogenate|aqueous(?:\s+phase)?|flow-?through|"
                             r"eluted\s+(?:dna|rna|protein|sample)|(?:dna|rna)(?:\s+solution)?|reactions?|products?)$|"
                             r"^(?:~\s*)?\d+(?:[.,]\d+)?\s*(?:[µμu]l|ml)$", re.I)


def _named_liquid_transfer(c: Clause) -> list[Op] | None:
    m = _MOVED_LIQUID.match(c.text.strip())
    target = _target(c)
    if not m or not target:
        return None
    what = re.sub(r"^(?:all\s+(?:of\s+)?)?(?:the|your|each)\s+", "", m.group("what").strip(), flags=re.I)
    verb = m.group("verb").lower()
    if verb == "apply":
        # "apply the supernatant (~800 µl) to the spin column": a liquid put onto a column, membrane or filter
        if not re.search(r"\b(?:columns?|membranes?|filters?|cartridges?)\b", target, re.I):
            return None
        what = re.sub(r"\s*\((?:~\s*)?\d[^()]*\)$", "", what)  # its expected amount: all of it is moved
    # a sample loaded onto a column or into a plate is the liquid the vessel held ("load the sample onto the column")
    loaded = verb in ("load", "apply") and re.fullmatch(r"(?:(?:~\s*|up\s+to\s+)?\d+(?:[.,]\d+)?\s*(?:[µμu]l|ml)\s+(?:of\s+)?(?:the\s+)?)?"
                                                    r"(?:[\w-]+\s+)?(?:samples?|supernatants?|lysates?|mixtures?)|(?:~\s*)?\d+(?:[.,]\d+)?\s*(?:[µμu]l|ml)",
                                                    what, re.I)
    if not (loaded or _LIQUID_PRODUCT.match(what)) or lx.first_container(what):
        return None
    if re.search(r"\bor\s+(?:an?\s+|the\s+)?(?:[\w.-]+\s+){0,4}?(?:" + "|".join(lx.CONTAINER_HEADS) + r")\b", c.text[m.end():], re.I):
        return None  # "to a new tube or a 2 mL tube": the text leaves the vessel open
    # the amount moved is the one of the moved phrase, never a vessel's size ("a 2 ml collection tube")
    return [TransferLiquid(c, liquid=lx.clean_name(re.sub(r"^(?:~\s*|up\s+to\s+)?\d+(?:[.,]\d+)?\s*(?:[µμu]l|ml)\s*(?:of\s+)?", "", what,
                                                          flags=re.I)) or "liquid",
                           vessel=lx.container_after(c.text, ("from",)), target=target, volume=q.find_volume(what))]


def _measured_transfer(c: Clause) -> list[Op] | None:
    m = _MEASURED_DRAW.match(c.text.strip())
    target = _target(c) or _well_of(c.text)
    if not m or not target:
        return None
    text = c.text.strip()
    liquid = lx.liquid_after(text, m.end())
    if not liquid or (not lx.is_liquid_word(liquid) and not re.search(r"cultur|lysate|sample|extract|reaction", liquid, re.I)):
        return None  # a measured solid or an object is no liquid to draw
    volume = q.find_volume(m.group("volume"))
    prefill = _prefill(c, target)
    return [*([prefill] if prefill else []),
            TransferLiquid(c, liquid=liquid, vessel=lx.container_after(text, ("from",)), target=target, volume=volume)]


_MEASURED_FROM = re.compile(r"^(?:\w+ly\s+)?(?:pipette|transfer|move|take)\s+(?:~\s*|about\s+)?(?P<volume>\d+(?:[.,]\d+)?\s*(?:mL|ml|μL|µL|uL|ul|µl|μl))"
                            r"\s+from\s+(?:the\s+|each\s+)?(?P<source>[^,;]+?)\s+(?:in)?to\s+", re.I)


def _measured_from(c: Clause) -> list[Op] | None:
    """rule measured_from_vessel: "pipette 1 ml from the flask into a 1.5 ml tube": that amount of what the
    first vessel holds goes into the second (the liquid is the vessel's content, not named)."""
    m = _MEASURED_FROM.match(c.text.strip())
    target = _target(c)
    source = lx.container_after(c.text, ("from",))
    if not m or not target or not source or source == target:
        return None
    return [TransferLiquid(c, liquid="liquid", vessel=source, target=target, volume=q.find_volume(m.group("volume")))]


def _well_of(text: str) -> str | None:
    """"... to wells A1-H1 of the destination plate", "into the matching well of plate 2": the plate holding the
    wells named as the destination."""
    m = re.search(r"\b(?:to|into)\s+(?:the\s+|each\s+|every\s+)?(?:[\w-]+\s+)?wells?\b[^,;]*?\bof\s+(?P<rest>[^,;]+)", text, re.I)
    return lx.first_container(m.group("rest")) if m else None


def _amount_of_liquid(c: Clause) -> str | None:
    """rule container_size_is_not_a_volume: in "into a 15 mL conical" the volume is the tube's
    size; only "<volume> of <liquid>" is an amount moved."""
    text = c.text
    if (dest := _TARGET_WORD.search(text)) is not None:
        text = text[:dest.start()]  # the amount moved comes before its destination, whose own contents follow it
    m = re.search(r"(\d+(?:\.\d+)?\s*(?:mL|ml|μL|µL|uL))\s+of\b", text)
    return q.find_volume(m.group(1)) if m else None


_ELUTE_IN = re.compile(r"^(?:\w+ly\s+)?elute(?:\s+|\b[^;]*?\b(?:in|into|with)\s+)(?=(?:~\s*|about\s+)?\d)", re.I)


def op_elute(c: Clause) -> list[Op] | None:
    """rule elute_in_measured_liquid: "elute (the DNA from the beads) in 20 µL of buffer EB", "elute 50 µL
    EB" adds that liquid to what is eluted; the incubation or spin that completes the elution is stated
    on its own."""
    m = _ELUTE_IN.match(c.text)
    if not m or not c.volume:
        return None
    amount = next((x for x, _spelled in q.volume_quantities(c.text) if x.span[0] >= m.end()), None)
    if amount is None or amount.span[0] - m.end() > len("about "):
        return None  # the measured liquid is what the elution is done in, written right after "in" / "with"
    if re.search(r"\d\s*[x×]\s*$", c.text[:amount.span[0]]):
        return None  # "elute in 3 × 50 µL": several elutions, which one addition would not say
    of = re.match(r"\s*(?:of\s+)?", c.text[amount.span[1]:])
    liquid = lx.liquid_after(c.text, amount.span[1] + (of.end() if of else 0))
    if not liquid or re.match(r"(?:and|or|plus|then)\b", liquid, re.I) or q.volume_quantities(liquid):
        return None  # "elute in 12 µl and then 4 µl": two amounts and no liquid named
    return [Add(c, liquid=liquid, volume=q.find_volume(c.text[amount.span[0]:]))]


def op_add(c: Clause) -> list[Op] | None:
    if not _has(c, r"\b(?:add|added|supplement|cover|fill|pipette|dispense|pour|immerse)\b"):
        # rule measured_liquid_put: "Put / place 5 mL of Ficoll-Paque into a tube" adds that liquid
        if not (_has(c, r"^(?:put|place|load|apply)\b") and _OF.search(c.text)):
            return None
    liquid = _liquid(c) or _liquid(c, r"\badd\s+(?:fresh\s+|another\s+|an?\s+)?")
    if liquid is None:
        return None
    liquid = re.sub(r"^(?:another|additional|more)\s+", "", liquid)
    volume = c.volume
    # bench notes name the liquid, then its amount: "add RNase inhibitor 1 µL", "add trypsin 2ml"
    if (after := _AMOUNT_AFTER_NAME.match(liquid)) and not q.find_volume(after.group(1)):
        liquid, volume = after.group(1), volume or q.find_volume(after.group(2))
    target = _target(c)
    listed = _listed_amounts(c.text)
    if listed:  # "add 10 mL of buffer A and 3 mL of buffer B to the tube": one addition each
        return [Add(c, liquid=name, volume=volume, target=target) for volume, name in listed]
    contents = _measured_contents(c, liquid)
    if not contents and (_volume_of_another(c.text, liquid) or _several_measured_liquids(c.text)):
        return None
    return [*contents, Add(c, liquid=liquid, volume=volume, target=target)]


_AMOUNT_AFTER_NAME = re.compile(r"^(?!(?:to|into|in|of|with|per|each|for|from|at|on|up)\b)([A-Za-z][^,;]*?\S)\s+"
                                r"(~?\d+(?:[.,]\d+)?\s*(?:mL|ml|μL|µL|uL|ul|µl|μl))$", re.I)
_ADDING_VERB = re.compile(r"^(?:\w+ly\s+)?(?:add|combine|mix|pool|pipette|dispense|pour|load|put|place|transfer|treat)\b", re.I)


def why_not_read(c: Clause) -> str | None:
    """The reason recorded for a clause no rule read, where it is known: an addition of several measured
    liquids that could not be paired with their amounts (rule no_liquid_dropped), or a removal that must
    leave an amount behind (see `recognise`)."""
    if _ADDING_VERB.match(c.text.strip()) and _several_measured_liquids(c.text):
        return ("several measured liquids are named, but which amount belongs to which liquid (or which of them "
                "are added) was not read: none is added rather than one alone")
    if _LEAVES_AN_AMOUNT.search(c.text) and _empties(_recognise_first(c)[0]):
        return ("the liquid is to be removed only down to an amount left in the vessel; a discard removes all of it, "
                "so none is run")
    return None


_SIZE_OR_TOTAL_AFTER = re.compile(r"\s*(?:(?:final|total)\b|(?!of\b)(?:[\w-]+\s+){0,2}?(?:"
                                  + "|".join(sorted((re.escape(h) for h in lx.CONTAINER_HEADS), key=len, reverse=True)) + r")\b)", re.I)
_RATIO_BEFORE = re.compile(r"\b(?:per|for\s+(?:every|each))\s+(?:~\s*)?$", re.I)


def _several_measured_liquids(text: str) -> bool:
    """rule no_liquid_dropped: two or more amounts outside brackets before the destination ("add 5 µl of enzyme
    (NEB) and 20 µl of buffer (10 µl for small preps) to the tube") that the list reading did not pair with
    their liquids: one addition would drop the others without a word, so none is made (the clause is
    not_understood)."""
    text = _TOTAL_BRACKET.sub(lambda m: " " * len(m.group()), text)
    if total := _TOTAL_TAIL.search(text):
        text = text[:total.start()]
    volumes = [v for v, _ in q.volume_quantities(text)
               if text[:v.span[0]].count("(") <= text[:v.span[0]].count(")")  # a bracket's amount restates or qualifies
               and not _RATIO_BEFORE.search(text, max(0, v.span[0] - 12), v.span[0])  # "per 11 ml of substrate"
               and not _SIZE_OR_TOTAL_AFTER.match(text, v.span[1])]  # "a 50 ml volumetric flask", "a 1 mL final volume"
    if len(volumes) < 2:
        return False
    dest = _TARGET_WORD.search(text, volumes[0].span[1])
    return sum(1 for v in volumes if dest is None or v.span[0] < dest.start()) >= 2


def _volume_of_another(text: str, liquid: str) -> bool:
    """rule volume_beside_its_liquid: "add 1/10 volume of buffer R (~10 µL) and 2 µL of enzyme" that the pairing
    rules do not read must not become "10 µL of enzyme": where several amounts come before the destination and
    the first one read is not written beside the liquid named, which amount is that liquid's is not known."""
    volumes = q.volume_quantities(text)
    dest = _TARGET_WORD.search(text, volumes[0][0].span[1]) if volumes else None
    before = [v for v, _ in volumes if dest is None or v.span[0] < dest.start()]
    if len(before) < 2:
        return False
    first = before[0].span
    after = text[first[1]:]
    if text[:first[0]].count("(") > text[:first[0]].count(")") and ")" in after:
        after = after[after.index(")") + 1:]  # "0.1 volumes (10 µL) of sodium acetate": the amount restates its volume
    after = re.sub(r"^\s*(?:\([^()]*\)\s*\**\s*)?(?:of\s+)?(?:the\s+)?", "", after).lower()
    ahead = re.sub(r"\s*\(\s*(?:~\s*)?$", "", text[:first[0]]).lower()
    word = liquid.lower().split()[0]
    return not (after.startswith(word) or ahead.rstrip(" ,(~").endswith(liquid.lower()))


# rule measured_destination_contents: "add 2 µL of probe to 200 µL of hybridisation buffer", "pipette 5 µL of the
# ligation into 25 µL of competent cells": the liquid is added to a stated amount of another one, which the text
# thereby asks to be measured out first. A portion named as one already there ("to 50 µL of the lysate", "of each
# sample") is not measured again: nothing is added for it.
_INTO_MEASURED = re.compile(r"\s(?:to|into|in)\s+(?:~\s*)?(?P<volume>\d+(?:[.,]\d+)?\s*(?:mL|ml|μL|µL|uL|ul|µl|μl))\s+(?:of\s+)?"
                            r"(?!(?:of|the|each|this|these|that|those|your|its|their|every|all|total|final)\b)(?=[A-Za-z])", re.I)


def _measured_contents(c: Clause, liquid: str) -> list[Op]:
    added = _VERB_AMOUNT.search(c.text)
    if not c.volume or added is None:
        return []
    into = _INTO_MEASURED.search(c.text, added.end())
    if into is None or (volume := q.find_volume(into.group("volume"))) is None:
        return []
    content = re.sub(r"\s+(?:containing|with|of|in)$", "", lx.liquid_after(c.text, into.end()) or "", flags=re.I)
    if re.fullmatch(r"rt|room temperature", content, re.I):
        return []  # "to 10 µL RT": an abbreviation the reader takes for a setting names no liquid here
    # a measured volume of it makes it a liquid ("200 µL of crude extract", "25 µL competent cells"); a container
    # ("into 1.5 mL tubes") holds one
    if not content or content.lower() == liquid.lower() or lx.first_container(content) or not re.search(r"[a-z]{2,}", content, re.I):
        return []
    return [Add(c, liquid=content, volume=volume, target=_target(c))]


# the clause's verb adds a stated amount: "add 2 µL of probe", "in a tube, pipette ~5 µL of the reaction"
_VERB_AMOUNT = re.compile(r"(?:^|\b)(?:\w+ly\s+)?(?:add|pipette|dispense)\s+(?:~\s*|about\s+|approximately\s+)?\d+(?:[.,]\d+)?\s*"
                          r"(?:mL|ml|μL|µL|uL|μl|ul|L)\s", re.I)


_TARGET_WORD = re.compile(r"\s(?:to|into|onto|in)\s", re.I)
# an amount given in brackets after a relative one: "0.7 volumes (70 µL) of isopropanol"
_RESTATED_OPEN = re.compile(r"\d+(?:\.\d+)?(?:/\d+)?\s*(?:th\s+)?vol(?:ume)?s?\.?\s*\(\s*(?:~\s*)?$", re.I)
_RESTATED_CLOSE = re.compile(r"\s*\)\s*", re.I)
_NAME_THEN_AMOUNT = re.compile(r"(?:\bof|^(?:\w+ly\s+)?(?:add|pipett?e|dispense))\s+(?:the\s+)?(?P<name>[^,;()\d][^,;()]*?)\s*\(\s*(?:~\s*)?$", re.I)
# a bracket with no volume in it (a concentration, a supplier, a catalogue number)
_QUALIFYING_BRACKET = re.compile(r"^\s*\((?![^()]*\d\s*[µμu]?[lL]\b)[^()]*\)")
_LIST_JOIN = re.compile(r"^\s*(?:,\s*(?:and\s+|then\s+)?|and\s+(?:then\s+)?|\+\s*|&\s*|plus\s+)$", re.I)


_TOTAL_VOLUME = r"(?:~\s*)?\d+(?:[.,]\d+)?\s*[µμum]?[lL]"
_TOTAL_BRACKET = re.compile(r"\(\s*(?:(?:total|final)(?:\s+volume)?\s*(?:of\s*|[:=]\s*)?" + _TOTAL_VOLUME + r"|" + _TOTAL_VOLUME
                            + r"\s*(?:in\s+total|total|final(?:\s+volume)?))\s*\)", re.I)
_TOTAL_TAIL = re.compile(r",?\s*\(?\b(?:for|to|giving|to give|making|to make|bringing\s+(?:it|the\s+\w+)\s+to)\s+(?:an?\s+)?"
                         r"(?:total|final)\b(?:\s+(?:reaction\s+)?volume)?\s*(?:of\s+)?(?:~\s*)?\d", re.I)


def _listed_amounts(text: str, joins: re.Pattern[str] = _LIST_JOIN) -> list[tuple[str, str]] | None:
    """The (volume, liquid) pairs of an addition that lists two or more measured liquids before its
    destination, joined by "and", a comma or "+"; None for one liquid. A volume after "to"/"into"
    is what the destination holds ("add 25 µL of beads to 200 µL of extract"), not one of the listed
    additions (`_measured_contents` reads it)."""
    text = _TOTAL_BRACKET.sub(lambda m: " " * len(m.group()), text)  # "(13 ml in total)", same length: spans hold
    total = _TOTAL_TAIL.search(text)
    if total:
        text = text[:total.start()]  # "... for a total of 80 µL": the sum of the listed amounts, no addition
    volumes = q.volume_quantities(text)
    if len(volumes) < 2:
        return None
    first_end = volumes[0][0].span[1]
    dest = _TARGET_WORD.search(text, first_end)
    volumes = [v for v in volumes if dest is None or v[0].span[0] < dest.start()]
    if len(volumes) < 2:
        return None
    pairs: list[tuple[str, str]] = []
    for k, (quantity, spelled) in enumerate(volumes):
        start = quantity.span[1]
        end = volumes[k + 1][0].span[0] if k + 1 < len(volumes) else (dest.start() if dest else len(text))
        restated = _RESTATED_CLOSE.match(text, start)
        if restated and not _RESTATED_OPEN.search(text[:quantity.span[0]]) and (named := _NAME_THEN_AMOUNT.search(text[:quantity.span[0]])):
            # "1/10 volume of buffer R (~10 µL) and 2 µL of enzyme": the bracket gives the amount of the name before it
            if k + 1 < len(volumes) and not joins.match(text[restated.end():end]):
                return None
            pairs.append((spelled, lx.clean_name(named.group("name"))))
            continue
        if restated and _RESTATED_OPEN.search(text[:quantity.span[0]]):
            start = restated.end()  # "0.1 volumes (10 µL) of sodium acetate": the name follows the bracket
        of = re.match(r"\s*(?:of\s+)?", text[start:])
        name = lx.liquid_after(text[:end], start + (of.end() if of else 0))
        if name and joins is _MIX_JOIN:
            name = re.sub(r"\s+with$", "", name)
        if not name:
            return None
        if k + 1 < len(volumes):  # the words between this liquid and the next volume must only join them
            tail = _RESTATED_OPEN.sub("", text[start + (of.end() if of else 0) + len(name):end])
            # a bracket that qualifies the liquid ("10 µL of DNase (3 U/µL) and 62 µL of water") joins nothing
            tail = _QUALIFYING_BRACKET.sub("", tail, count=1)
            if not joins.match(tail):
                name_end = text.find(name, start) + len(name)
                if not joins.match(text[name_end:end]):
                    return None
        pairs.append((spelled, re.sub(r"\s*(?:,|and|\+|&|plus)\s*$", "", name).strip()))
    return pairs


# "combine 8 µL of buffer with 10 µL of enzyme": in a mix, "with" joins the measured liquids too
_MIX_JOIN = re.compile(r"^\s*(?:,\s*(?:and\s+|then\s+)?|and\s+(?:then\s+)?|with\s+|\+\s*|&\s*|plus\s+)$", re.I)


def op_combine(c: Clause) -> list[Op] | None:
    """rule combine_listed_amounts: "combine 8 µL of buffer with 10 µL of enzyme and 62 µL of water",
    "mix 5 µL of A and 5 µL of B in a tube": one addition per measured liquid, into the container the
    clause names (else the current one)."""
    if not _has(c, r"^(?:\w+ly\s+)?(?:combine|mix|pool)\b"):
        return None
    listed = _listed_amounts(c.text, _MIX_JOIN)
    if not listed:
        return None
    target = lx.container_after(c.text, ("in", "into", "to"))
    return [Add(c, liquid=name, volume=volume, target=target) for volume, name in listed]


_BARE_VOLUME = re.compile(r"^(?:then\s+|and\s+|another\s+|finally\s+)?\d+(?:\.\d+)?\s*(?:mL|ml|μL|µL|uL|L)\s+of\s+", re.I)


def op_bare_volume(c: Clause) -> list[Op] | None:
    """rule bare_volume_addition: a verbless clause "6 mL of complete medium" (left by "..., followed by
    6 mL of ...") continues an addition: it is one more add of that liquid."""
    m = _BARE_VOLUME.match(c.text)
    if not m:
        return None
    liquid = lx.liquid_after(c.text, m.end())
    if not liquid:
        return None
    return [Add(c, liquid=liquid, volume=c.volume, target=_target(c))]


def op_stop_digestion(c: Clause) -> list[Op] | None:
    """rule stop_digestion_is_addition: "Stop / neutralise the digestion (trypsin) with 4 mL of medium"
    adds that liquid to the vessel being digested; it is no incubation."""
    if not _has(c, r"\b(?:stop|terminate|neutrali[sz]e|quench|inactivate)\w*\b"):
        return None
    liquid = _liquid(c) or _liquid(c, r"\b(?:with|using|by adding)\s+(?:fresh\s+|an?\s+)?")
    if not liquid:
        return None
    return [Add(c, liquid=liquid, volume=c.volume)]


def op_layer(c: Clause) -> list[Op] | None:
    """rule layer_onto: "slowly layer the diluted blood on top of it" moves the named liquid from where it
    is onto the liquid just put into the other container (a transfer, not a dilution)."""
    m = re.search(r"^(?:(?:then|slowly|carefully|gently)\s+)*(?:layer|overlay)\s+(?:the\s+)?(.+?)\s+(?:on\s+top|onto|over|on)\b", c.text.strip(), re.I)
    if not m:
        return None
    what = lx.clean_name(m.group(1))
    if what.lower() in ("it", "them", "suspension"):
        what = "cell suspension"
    return [TransferLiquid(c, liquid=what, target=lx.container_after(c.text, ("onto", "into")), layer=True)]


def op_shake(c: Clause) -> list[Op] | None:
    """Shaking, swirling, vortexing, inverting or flicking a closed vessel ("mix by inverting"). A
    "mix" that names amounts of liquids combines them (an addition), and mixing by pipetting is a
    resuspension: neither is a shake."""
    if not _has(c, r"\b(?:shake|swirl\w*|rock|rocking|agitat\w*|mix gently|gently mix|tilt|vortex\w*|invert\w*(?!\s+(?:[\w-]+\s+)?microscop)|flick\w*)\b|^(?:\w+ly\s+)?rotat\w*\b"):
        if not _has(c, r"^(?:\w+\s+)?mix(?:es|ed|ing)?\b") or c.volume or _has(c, r"pipett|following|together|with\b|and\b.*\binto\b"):
            return None
    if _has(c, r"\b(?:vortex\w*|shak\w*)\s+(?:table|platform|mixer)\b|\bon\s+(?:a|the)\s+(?:vortex|shaker)\b.*\bfor\b") and not c.duration:
        return None
    return [Shake(c, vessel=lx.first_container(c.text))]


OPERATION_RULES: tuple[tuple[str, OpRule], ...] = (
    ("cycle_start", op_cycle_start),
    ("count_modifier", op_count_modifier),
    ("repeat_previous", op_repeat_previous),
    ("layer", op_layer),
    ("cut", op_cut),
    ("count", op_count),
    ("measure", op_measure),
    ("rinse_filter", op_rinse_filter),
    ("filter", op_filter),
    ("centrifuge", op_centrifuge),
    ("discard_supernatant", op_discard_supernatant),
    ("replace_medium", op_replace_medium),
    ("wash", op_wash),
    ("gradient_dilution", op_gradient),
    ("dilute", op_dilute),
    ("seed", op_seed),
    ("store", op_store),
    ("store_at", op_store_at),
    ("add_to_wells", op_add_to_wells),
    ("to_storage", op_to_storage),
    ("transfer_first", lambda c: op_transfer_liquid(c) if _has(c, r"^(?:transfer|collect|move|pour)\b") else None),
    ("load", lambda c: _named_liquid_transfer(c) if _has(c, r"^(?:\w+ly\s+)?(?:load|apply)\b") else None),
    ("measured_from", _measured_from),
    ("measured_draw", lambda c: _measured_transfer(c) if _has(c, r"^(?:\w+ly\s+)?(?:take|remove|withdraw|draw)\b.*\band\s+(?:put|place|transfer|add|dispense|pipette)\s+(?:it|them)\b") else None),
    ("resuspend", op_resuspend),
    ("take_out", op_take_out),
    ("take_off", op_take_off),
    ("remove_medium", op_remove_medium),
    ("observe", op_observe),
    ("device_run", op_device_run),
    ("transfer_solid", op_transfer_solid),
    ("place", op_place),
    ("transfer_liquid", op_transfer_liquid),
    ("combine", op_combine),
    ("elute", op_elute),
    ("add", op_add),
    ("stop_digestion", op_stop_digestion),
    ("treat_with", op_treat_with),
    ("after_time", op_after_time),
    ("culture", op_culture),
    ("shake", op_shake),
    ("bare_volume", op_bare_volume),
)


def merge_device_settings(ops: list[Op]) -> list[Op]:
    """A shaker run followed by a digestion clause with its own settings: the settings of the
    incubation clause belong to the device run before it."""
    out: list[Op] = []
    for op in ops:
        prev = out[-1] if out else None
        if (isinstance(prev, DeviceRun) and isinstance(op, Incubation)
                and op.clause.step == prev.clause.step and not prev.time):
            prev.temp = prev.temp or op.temp
            prev.time = prev.time or op.time
            prev.speed = prev.speed or op.clause.speed
            continue
        # "set the vials on the rotator; rotate them for 3 h in the cold room": the agitation is the run of the
        # device just loaded, with that clause's settings
        if (isinstance(prev, DeviceRun) and isinstance(op, Shake) and op.clause.step == prev.clause.step
                and not (prev.time or prev.temp or prev.speed) and (op.clause.duration or op.clause.temperature or op.clause.speed)):
            prev.temp, prev.time, prev.speed = op.clause.temperature, op.clause.duration, op.clause.speed
            continue
        out.append(op)
    return out


_NOISE = re.compile(r"^(?:after|following|for|at|over)\s+[\d.\-]+\s*[a-zμ]+$|^(?:then|next|finally)$", re.I)


def is_noise(c: Clause) -> bool:
    """Clauses that only restate a time already given ("After 48 h")."""
    return bool(_NOISE.match(c.text.strip()))


def _culture_outside_liquid(c: Clause, liquid: str | None) -> list[Op] | None:
    """rule culture_verb_not_in_liquid_name: "add 10 mL of digestion solution" names a liquid; only an
    incubation verb outside that name ("... and incubate for 30 min") adds a culture step."""
    if liquid and liquid.lower() in c.low:
        rest = c.low.replace(liquid.lower(), " ")
        if not re.search(r"\b(?:incubat\w*|cultur(?:e|ed|ing)\b|incubator|digest(?:ed|ing)?\b|stand|leave|left|let .*sit|keep)", rest):
            return None
    return op_culture(c)


_DAY = re.compile(r"\bon\s+day\s+(\d+)\b", re.I)


def split_culture_at_medium_change(ops: list[Op]) -> list[Op]:
    """rule medium_change_within_culture: "culture for 5 days; replace the medium on Day 3" is a
    3-day culture, the medium change, then a 2-day culture (the vessel goes back into the incubator)."""
    out: list[Op] = []
    for i, op in enumerate(ops):
        out.append(op)
        if not isinstance(op, Culture) or not str(op.time or "").endswith("d"):
            continue
        nxt = ops[i + 1] if i + 1 < len(ops) else None
        if not isinstance(nxt, ReplaceMedium) or not (m := _DAY.search(nxt.clause.text)):
            continue
        total, day = float(str(op.time)[:-1]), int(m.group(1))
        if not 0 < day < total:
            continue
        op.time = f"{day}d"
        rest = Culture(nxt.clause, vessel=op.vessel, time=f"{total - day:g}d", temp=op.temp, co2=op.co2, until=op.until,
                       until_visual=op.until_visual, consumed=op.consumed)
        ops.insert(i + 2, rest)
    return out


def merge_removal_into_replacement(ops: list[Op]) -> list[Op]:
    """rule removal_then_replacement: "remove the medium and replace it with 2 mL of fresh medium": the
    replacement's removal is the one just stated, so what remains of it is the addition (one removal, not two)."""
    out: list[Op] = []
    for op in ops:
        prev = out[-1] if out else None
        if isinstance(op, ReplaceMedium) and isinstance(prev, (RemoveMedium, DiscardSupernatant)) and op.clause.step == prev.clause.step:
            out.append(Add(op.clause, liquid=op.liquid, volume=op.volume))
            continue
        out.append(op)
    return out


_BARE_REMOVAL = re.compile(r"^(?:then\s+)?(?:\w+ly\s+)?(?:aspirate|remove|discard|decant|pour\s+off|tip\s+off)(?:\s+(?:it|them|off|(?:the\s+)?(?P<named>.+)))?$", re.I)


def merge_wash_removal(ops: list[Op]) -> list[Op]:
    """rule wash_removes_its_liquid: "rinse once with 5 ml of PBS and aspirate": a wash draws its liquid off
    again (see Wash), so the removal stated beside it is that same one, not a second removal."""
    out: list[Op] = []
    for op in ops:
        prev = out[-1] if out else None
        if isinstance(op, RemoveMedium) and isinstance(prev, Wash) and not prev.centrifuge and not prev.spun_after \
                and op.clause.step == prev.clause.step and (m := _BARE_REMOVAL.match(op.clause.text.strip())) \
                and (m.group("named") is None or m.group("named").lower() in ((prev.liquid or "").lower(), "wash", "wash buffer",
                                                                               "rinse", "liquid", "solution")):
            continue
        out.append(op)
    return out


# rule removed_then_moved: "remove the top layer and transfer to a new tube", "aspirate the upper phase, then
# pipette into a fresh tube": a moving verb whose object is elided, right after a removal of the same step,
# moves what was removed (a moving verb with no object and nothing removed before it reads nothing)
_ELIDED_MOVE = re.compile(r"^(?:then\s+|and\s+)?(?:\w+ly\s+)?(?:transfer|move|pipette|pour|put|place)\s+(?=(?:to|into|in)\b)", re.I)


_LIQUID_PART = re.compile(r"\b(?:layer|phase|interphase|lysate|eluate|plasma|coat|fraction|flow[- ]?through|filtrate)\b", re.I)


def elided_transfer(c: Clause, before: Op) -> TransferLiquid | None:
    """The removal `before` as a transfer into the vessel clause `c` names, where `c` moves an elided object."""
    if not isinstance(before, RemoveMedium) or before.clause.step != c.step or before.clause.source != c.source \
            or not _ELIDED_MOVE.match(c.text.strip()) or (target := _target(c)) is None:
        return None
    if not (lx.is_liquid_word(before.liquid or "") or _LIQUID_PART.search(before.liquid or "")):
        return None  # "remove a small piece of the colony and transfer to a tube" moves a solid, no liquid
    return TransferLiquid(before.clause, liquid=before.liquid, vessel=before.vessel, target=target)


def merge_aspirate_then_transfer(ops: list[Op]) -> list[Op]:
    """rule aspirate_then_transfer: "Aspirate the buffy coat layer and transfer it into a new tube" is
    one transfer of what was aspirated (the removal clause names it, the next clause the target)."""
    out: list[Op] = []
    for op in ops:
        prev = out[-1] if out else None
        if (isinstance(prev, RemoveMedium) and isinstance(op, TransferLiquid) and op.target
                and op.clause.step == prev.clause.step and re.match(r"^(?:then\s+)?(?:transfer|move|pipette|put)\s+(?:it|them)\b", op.clause.text.strip(), re.I)):
            what = re.sub(r"\s+(?:at|on|near|above|below)\s+(?:the\s+)?[\w/ -]+$", "", prev.liquid or "") or op.liquid
            out[-1] = TransferLiquid(op.clause, liquid=what, vessel=prev.vessel, target=op.target, fraction=op.fraction,
                                     new_vessel=op.new_vessel, layer=op.layer)
            continue
        out.append(op)
    return out


def mark_wash_spun_after(ops: list[Op]) -> list[Op]:
    """A wash followed in its step by a spin (after shakes at most) is a wash by centrifugation whose
    spin the text states on its own: `Wash.spun_after`."""
    for i, op in enumerate(ops):
        if isinstance(op, Wash) and not op.centrifuge:
            j = i + 1
            while j < len(ops) and isinstance(ops[j], Shake) and ops[j].clause.step == op.clause.step:
                j += 1
            if j < len(ops) and isinstance(ops[j], Centrifuge) and ops[j].clause.step == op.clause.step:
                op.spun_after = True
    return ops


def merge_wash_agitation(ops: list[Op]) -> list[Op]:
    """rule wash_agitation_is_the_wash: "rinse with 3 mL of DPBS, swirl gently" is one wash, which
    already agitates the vessel between adding and removing the liquid; a bare shake clause right
    after a wash of the same step (no time or speed of its own) is that agitation, not a second one."""
    out: list[Op] = []
    for op in ops:
        prev = out[-1] if out else None
        if (isinstance(prev, Wash) and isinstance(op, Shake) and not prev.centrifuge and not prev.spun_after and op.clause.step == prev.clause.step
                and not (op.clause.duration or op.clause.speed) and op.clause.source == prev.clause.source):
            continue
        out.append(op)
    return out


def merge_repeated_culture(ops: list[Op]) -> list[Op]:
    """rule one_incubation_per_return: "put the flask back and keep it growing" is one
    incubation; a culture op with no settings right after another in the same step is dropped."""
    out: list[Op] = []
    for op in ops:
        prev = out[-1] if out else None
        if (isinstance(prev, Culture) and isinstance(op, Culture) and op.clause.step == prev.clause.step
                and not (prev.time and op.time)):
            prev.time = prev.time or op.time
            prev.temp = prev.temp or op.temp
            prev.co2 = prev.co2 or op.co2
            prev.vessel = prev.vessel or op.vessel
            continue
        out.append(op)
    return out


# "remove the supernatant, leaving about 100 µl", "pipette off until 1-2 mL is left": part of the liquid stays
_LEAVES_AN_AMOUNT = re.compile(r"\b(?:leaving|leave|till|until)\s+(?:about\s+|approximately\s+|approx\.?\s+|roughly\s+|~\s*)?"
                               r"\d+(?:[.,]\d+)?(?:\s*[-–]\s*\d+(?:[.,]\d+)?)?\s*(?:mL|ml|μL|µL|uL|ul|µl|μl)\b"
                               r"|\d+(?:[.,]\d+)?\s*(?:mL|ml|μL|µL|uL|ul|µl|μl)\s+(?:of\s+[\w-]+\s+)?(?:is\s+|are\s+)?(?:left|remaining|behind)\b", re.I)


def recognise(c: Clause) -> tuple[list[Op], str | None]:
    """Operations for one clause and the rule that recognised it. A clause that asks for two things
    (an addition joined to an incubation by "and" is two clauses after splitting) is
    handled by the splitter; here the first matching rule wins, except that an incubation with a
    liquid addition in the same clause yields both."""
    ops, name = _recognise_first(c)
    if _empties(ops) and _LEAVES_AN_AMOUNT.search(c.text):
        return [], None  # a discard empties the vessel: one that must leave an amount is not run (why_not_read says so)
    return ops, name


def _empties(ops: list[Op]) -> bool:
    return any(isinstance(op, (DiscardSupernatant, RemoveMedium)) for op in ops)


def _recognise_first(c: Clause) -> tuple[list[Op], str | None]:
    ops, name = _recognise_stated(c)
    head = _without_purpose(c)
    if not ops or head is None:
        return ops, name
    # rule purpose_is_not_run: "dry the pellet in the desiccator to remove the ethanol", "add 1 mL of buffer
    # to wash the beads": the infinitive after the operation says why it is done. Where the words before it
    # read as other operations than the whole clause, those are what is done; where they read as nothing
    # and the whole clause would move or discard material only because of the purpose, the clause is not
    # read at all (a guessed removal destroys a sample). The same operations read either way keep the
    # whole clause's reading ("transfer the cells to culture flasks": "to" is a preposition there).
    head_ops, head_name = _recognise_stated(head)
    if [type(op) for op in head_ops] == [type(op) for op in ops]:
        return ops, name
    if head_ops:
        return head_ops, head_name
    if any(isinstance(op, _MOVES_MATERIAL) for op in ops) and not _INFINITIVE_TAKER.search(head.text):
        return [], None
    return ops, name


# operations that take material away or move it elsewhere: never run for a purpose alone
_MOVES_MATERIAL = (RemoveMedium, DiscardSupernatant, DiscardSolid, TransferLiquid, TransferSolid, ReplaceMedium, Store)
# "to" before a verb of the lexicon, after the operation's own words: "..., to remove the ethanol", "... to pellet
# the cells" (a fronted purpose, "To remove the medium, aspirate it", has the operation after it and is left alone)
_PURPOSE_INFINITIVE = re.compile(r"(?:,\s*|\s+)(?:in\s+order\s+|so\s+as\s+)?to\s+(?:\w+ly\s+)?(?P<verb>[a-z]+)\b", re.I)
# words after which "to" is a preposition ("up to", "prior to", "back to") or an infinitive is the object of the
# verb before it ("use a pipette to remove", "allow the cells to settle", "make sure to", "continue to")
_NOT_PURPOSE_BEFORE = re.compile(r"\b(?:up|prior|next|due|equal|similar|according|back|down|close|compared|relative|"
                                 r"adjacent|attached|belongs?|ratio|added|applied|transferred|moved|returned|brought|"
                                 r"adjusted|diluted|heated|cooled|warmed|chilled|set|raised|lowered|increased|decreased)\s*$", re.I)
_INFINITIVE_TAKER = re.compile(r"\b(?:use|used|using|employ|allow|allowing|let|leave|continue|proceed|begin|start|need|needs|"
                               r"have|has|want|try|remember|sure|careful|able|enough|going|required|necessary|help|serve|"
                               r"tend|care|wish|choose|decide|important|recommended|possible)\b", re.I)


def _without_purpose(c: Clause) -> Clause | None:
    """The clause without a trailing purpose infinitive (its settings kept: they were read from the whole
    clause), or None when it has none."""
    for m in _PURPOSE_INFINITIVE.finditer(c.text):
        head = c.text[:m.start()].strip(" ,;")
        verb = m.group("verb").lower()
        if not head or not is_known_verb(verb) or _NOT_PURPOSE_BEFORE.search(head):
            continue
        if _BARE_VERB.match(head) or verb in _FATE_VERBS:
            return None  # "pipette to remove the supernatant", "pour it off to discard": the infinitive is the operation
        return dataclasses.replace(c, text=head)
    return None


# a verb with no object of its own ("carefully pipette", "vortex briefly", "tap three times") is done in the manner
# the infinitive names; "discard" after a removal says where the material goes
_BARE_VERB = re.compile(r"^(?:\w+ly\s+)?[a-z-]+(?:\s+(?:\w+ly|again|well|once|twice|off|out|up|down))?$", re.I)
_FATE_VERBS = frozenset({"discard", "dispose", "waste", "decant"})


def _recognise_stated(c: Clause) -> tuple[list[Op], str | None]:
    ops, name = _recognise_own(c)
    if not ops or all(isinstance(op, Stand) for op in ops):
        # rule means_is_the_operation: no rule read the clause's own verb, or only its duration as a
        # bench wait ("equilibrate the column by spinning at 1000 x g for 1 min"): the operation is the
        # one its means names (see clauses.means_text)
        means = means_text(c.text)
        if means and (found := _recognise_own(make_clause(c.step, _means_into_goal(c.text, means), c.condition, c.source)))[0] \
                and not all(isinstance(op, Stand) for op in found[0]):
            return found[0], f"means:{found[1]}"
    elif len(ops) == 1 and isinstance(ops[0], Wash) and (means := means_text(c.text)):
        # rule wash_by_its_parts: "wash the column by adding 0.5 mL of buffer (and centrifuging)": the means names
        # the part of the wash the clause states; the rest (the spin, the removal) is stated on its own or not at all
        found = _recognise_own(make_clause(c.step, _means_into_goal(c.text, means), c.condition, c.source))[0]
        if found and all(isinstance(op, (Add, Resuspend)) and op.liquid for op in found):
            return found, "means:wash_part"
    if not ops and (given := _WITH_MEASURED.search(c.text)) and (liquid := lx.liquid_after(c.text, given.end())) \
            and (lx.is_liquid_word(liquid) or given.group("unit").lower().startswith("vol")) \
            and not _several_measured_liquids(c.text):
        # rule treated_with_measured_liquid: "precipitate the DNA with 0.7 volumes of isopropanol", "treat
        # the cells with 20 µL of inhibitor": the verb no rule reads applies a stated amount of a liquid
        return [Add(c, liquid=liquid, volume=q.find_volume(given.group("amount")))], "with_measured_liquid"
    return ops, name


def _means_into_goal(text: str, means: str) -> str:
    """"wash the Nanosep tubes by adding 500 µL of buffer": what the means adds goes into the container the goal
    acts on, where the means names no destination of its own."""
    goal = re.match(r"^(?:\w+ly\s+)?[a-z-]+\s+(?P<obj>.+?)\s+by\s+", text, re.I)
    if goal is None or not re.match(r"(?:add|pipett?e?|dispense|pour|apply|load|fill)\b", means, re.I) or re.search(r"\b(?:to|into|onto|in)\s+(?:the\s+|a\s+|each\s+)?\S", means, re.I):
        return means
    vessel = lx.first_container(goal.group("obj"))
    return f"{means} to the {vessel}" if vessel else means


_HOLDING_MEASURED = re.compile(r"\b(?:each\s+)?(?:holding|containing|pre-?filled\s+with|filled\s+with)\s+(?P<amount>(?:~\s*)?\d+(?:[.,]\d+)?\s*"
                               r"(?P<unit>mL|ml|μL|µL|uL|ul|µl|μl))\s+(?:of\s+)?", re.I)
_WITH_MEASURED = re.compile(r"\bwith\s+(?P<amount>(?:~\s*)?\d+(?:[.,]\d+)?\s*(?P<unit>mL|ml|μL|µL|uL|ul|µl|μl|volumes?|vols?))\s+(?:of\s+)?", re.I)


# rule head_verb_governs: the rules below are started by a noun anywhere in the clause (a microscope, a count,
# a plate reader, a device). Where the clause opens with a verb that handles material, that verb is the
# operation and the noun only names a thing: "add 20 µL of count beads", "pipette 10 µL onto a microscope
# slide", "transfer the lysate to a tube for the plate reader" count, observe and read nothing.
_HANDLING_VERBS = frozenset({"add", "pipette", "pipet", "dispense", "pour", "transfer", "aspirate", "load", "apply",
                             "fill", "combine", "dilute", "resuspend", "rinse", "discard", "decant", "stir",
                             "prepare", "make", "label", "aliquot", "spread", "inoculate", "overlay", "layer",
                             "mount", "dissolve", "weigh", "cover", "wipe", "coat", "seed", "plate", "mix", "vortex",
                             "invert", "shake", "swirl", "rock", "heat", "boil", "freeze", "thaw", "store"})
_LIQUID_VERBS = frozenset({"add", "pipette", "pipet", "dispense", "pour", "aspirate", "fill", "dilute", "resuspend",
                           "rinse", "discard", "decant", "aliquot", "dissolve", "weigh", "coat", "label"})
_NOUN_STARTED_RULES = {"count": _HANDLING_VERBS, "measure": _HANDLING_VERBS, "observe": _HANDLING_VERBS,
                       "device_run": _LIQUID_VERBS}
# the rules a noun in brackets does not start, each with the verbs that make the noun its instrument
_ASIDE_NOUN_RULES = {
    "observe": frozenset({"check", "observe", "examine", "inspect", "look", "view", "monitor", "verify", "confirm", "assess",
                          "image", "visualise", "visualize", "score", "evaluate"}),
    "count": frozenset({"count", "determine", "calculate", "estimate", "quantify", "enumerate", "assess"}),
    "measure": frozenset({"read", "measure", "record", "determine", "quantify", "scan", "detect", "assess", "monitor"}),
}
_HEAD_VERB = re.compile(r"^(?:(?:then|and|next|now|also|first|finally|(?!\w*ply\b)\w+ly)\s+)*([a-z]+)\b")


_ASIDE = re.compile(r"\([^()]*\)")


def _without_asides(c: Clause) -> Clause:
    """The clause with its bracketed asides blanked (same length, so spans hold)."""
    return dataclasses.replace(c, text=_ASIDE.sub(lambda m: " " * len(m.group(0)), c.text))


def head_verb(c: Clause) -> str | None:
    """The word that opens the clause (after "then", "next" and adverbs), lower case."""
    m = _HEAD_VERB.match(c.verb_low.strip())
    return m.group(1) if m else None


# "remove the antifade solution from the -20 °C freezer", "take the enzymes out of the fridge": a thing taken
# out of cold storage is kept (to thaw, to use), never discarded, and the store is not run: where the clause
# would read as a removal or a run of the store, it is read as no operation (a move out of it keeps its reading)
_FROM_STORE = re.compile(r"^(?:\w+ly\s+)?(?:take|remove|get|retrieve|bring|collect|thaw)\b[^.;]*?\b(?:out\s+of|from)\s+(?:the\s+|a\s+)?"
                         r"(?:(?:[-–−]\s?\d+|\+?\s?[2-8])\s*(?:°|º|˚)?\s*C\b|(?:[\w-]+\s+)?(?:freezer|fridge|refrigerator|cold\s+room|"
                         r"cold\s+store|storage|liquid\s+nitrogen|dewar|cryo-?tank|nitrogen\s+tank|ln2))", re.I)


# rule held_in_a_measured_liquid: "incubate the membrane in 10 ml of blocking buffer for 1 h", "block in
# 400 µl buffer on a rocker": the stated amount of that liquid goes in first, then the hold or the run
_IN_MEASURED = re.compile(r"\bin\s+(?:~\s*)?(?P<v>\d+(?:[.,]\d+)?\s*(?:mL|ml|μL|µL|uL|ul|µl|μl))\s+(?:of\s+)?(?=[A-Za-z0-9])", re.I)
_USING_MEASURED = re.compile(r"\b(?:with|using|in)\s+(?:~\s*)?(?P<v>\d+(?:[.,]\d+)?\s*(?:mL|ml|μL|µL|uL|ul|µl|μl))\s+(?:of\s+)?(?=[A-Za-z0-9])", re.I)


def _in_measured_liquid(c: Clause, pattern: re.Pattern[str] = _IN_MEASURED) -> list[Op] | None:
    m = pattern.search(c.text)
    if m is None or q.volume_quantities(c.text[:m.start()]):
        return None  # a measured addition earlier in the clause is its own operation
    liquid = lx.liquid_after(c.text, m.end())
    if not liquid or lx.first_container(liquid) or re.search(r"\b(?:volumes?|total|final|reactions?)$", liquid, re.I):
        return None  # "in 2 ml tubes": a vessel's size; "in a 50 µl reaction volume": the total, no liquid
    return [Add(c, liquid=liquid, volume=q.find_volume(m.group("v")))]


def _recognise_own(c: Clause) -> tuple[list[Op], str | None]:
    head = head_verb(c)
    for name, rule in OPERATION_RULES:
        if head in _NOUN_STARTED_RULES.get(name, ()):
            continue
        ops = rule(c)
        if ops and name in _ASIDE_NOUN_RULES and head not in _ASIDE_NOUN_RULES[name] and "(" in c.text and not rule(_without_asides(c)):
            continue  # the noun is in an aside: "stir for 20 min (Acme Microscopy Supplies)"; "check attachment (microscope)" checks
        if ops and _FROM_STORE.search(c.text) and any(
                isinstance(op, (RemoveMedium, DiscardSupernatant, DiscardSolid))
                or (isinstance(op, DeviceRun) and re.search(r"freez|fridge|refrigerat|storage|nitrogen", op.device or "", re.I)) for op in ops):
            return [], None  # taken out of cold storage: neither discarded nor stored again
        if ops:
            if name == "add" and (more := _culture_outside_liquid(c, ops[0].liquid)):
                ops = ops + more
            elif name in ("culture", "device_run") and (
                    more := (op_add(c) or (None if _several_measured_liquids(c.text) else _in_measured_liquid(c, _USING_MEASURED)))
                    if name == "culture" else _in_measured_liquid(c)):
                ops = more + ops
            return ops, name
    return [], None
