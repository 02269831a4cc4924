"""Canonical phrasing of subtasks and monitor conditions written by the rules backend.

The mapper (`mapper.py`) reads these sentences back, so every template here has a test that maps it
to the intended primitive. Templates are plain functions: one per minimal physical action.
"""

from __future__ import annotations

from protoact.nlp import fastre as re  # re, with its module-level calls cached and guarded (same answers)


def _the(name: str) -> str:
    return name if re.match(r"^(?:the|a|an|each|every)\b", name, re.I) else f"the {name}"


def human_volume(v: str) -> str:
    """ "2mL" -> "2 mL" (prose form; the mapper normalises it back)."""
    return re.sub(r"^(\d+(?:\.\d+)?)\s*(mL|μL|µL|L|nL)$", r"\1 \2", v)


def human_time(t: str) -> str:
    m = re.match(r"^([\d.\-]+)(s|min|h|d)$", t)
    if not m:
        return t
    unit = {"s": "s", "min": "min", "h": "h", "d": "days" if m.group(1) != "1" else "day"}[m.group(2)]
    return f"{m.group(1)} {unit}"


def human_force(f: str) -> str:
    return re.sub(r"^(\d+(?:\.\d+)?)g$", r"\1 × g", f)


def human_temp(t: str) -> str:
    return t.replace("℃", "°C")


# ------------------------------------------------------------------------------ subtasks

def add_liquid(volume: str, liquid: str, container: str) -> str:
    return f"Use a pipette to aspirate {human_volume(volume)} of {liquid} and dispense it into {_the(container)}."


def aspirate_only(volume: str, liquid: str) -> str:
    return f"Use a pipette to aspirate {human_volume(volume)} of {liquid}."


def shake(container: str) -> str:
    return f"Gently shake {_the(container)}."


def discard_liquid(liquid: str, container: str) -> str:
    return f"Aspirate {_the(liquid)} from {_the(container)} with a pipette and dispense it into the waste container."


def discard_supernatant(container: str) -> str:
    return f"Aspirate the supernatant from {_the(container)} with a pipette and dispense it into the waste container."


def transfer_suspension(what: str, source: str, target: str, volume: str | None = None) -> str:
    if volume and volume[:1].isdigit():
        # a measured amount is pipetted (aspirate + dispense), not a whole-suspension transfer
        return f"Use a pipette to aspirate {human_volume(volume)} of {_the(what)} from {_the(source)} and dispense it into {_the(target)}."
    amount = f"{human_volume(volume)} of " if volume else "all "
    return f"Use a pipette to transfer {amount}{_the(what)} from {_the(source)} into {_the(target)}."


def resuspend(container: str) -> str:
    return f"Pipette the liquid in {_the(container)} up and down 3–5 times to resuspend the cells."


def put_into(container: str, device: str) -> str:
    return f"Place {_the(container)} into {_the(device)}."


def set_centrifuge(force: str | None, speed: str | None, time: str) -> str:
    setting = human_force(force) if force else speed or "300 × g"
    return f"Set the centrifuge to {setting} for {human_time(time)} using the control panel."


def set_incubator(temp: str, co2: str) -> str:
    return f"Set the incubator to {human_temp(temp)} and {co2} CO₂ using the control panel."


def set_device(device: str, settings: list[str]) -> str:
    joined = ", ".join(settings[:-1]) + (" and " if len(settings) > 1 else "") + settings[-1] if settings else "the required settings"
    return f"Set {_the(device)} to {joined} using the control panel."


def start(device: str) -> str:
    return f"Start {_the(device)}."


def take_out(container: str, device: str) -> str:
    return f"Remove {_the(container)} from {_the(device)} and place it in the workspace."


def move_between(container: str, source: str, target: str, remove: bool = False) -> str:
    """A container carried from one place (a storage tank, a freezer) to another in one move."""
    if remove:
        return f"Remove {_the(container)} from {_the(source)} and transfer {'them' if container.endswith('s') else 'it'} to {_the(target)}."
    return f"Take {_the(container)} from {_the(source)} and transfer {'them' if container.endswith('s') else 'it'} to {_the(target)}."


def stored(container: str, device: str, time: str) -> str:
    has = "have" if container.endswith("s") else "has"
    return f"The {container} {has} been stored in {_the(device)} for {human_time(time)}."


def take_out_to_microscope(container: str) -> str:
    return f"Remove {_the(container)} from the incubator and place it in the microscopic observation area."


def to_microscope(container: str) -> str:
    return f"Move {_the(container)} to the microscopic observation area."


def observe(container: str) -> str:
    return f"Observe the cells in {_the(container)} under a microscope."


def back_to_workspace(container: str) -> str:
    return f"Move {_the(container)} back to the workspace."


def to_workspace(container: str, source: str | None = None) -> str:
    src = f" from {_the(source)}" if source else ""
    return f"Move {_the(container)}{src} to the workspace."


def install_filter(tool: str, container: str) -> str:
    return f"Install {_the(tool)} on {_the(container)}."


def aspirate_suspension(source: str) -> str:
    return f"Use a pipette to aspirate the cell suspension from {_the(source)}."


def filter_dropwise(tool: str) -> str:
    return f"Move the pipette above {_the(tool)} and slowly dispense the cell suspension dropwise onto it for filtration."


def rinse_filter(tool: str) -> str:
    return f"Move the pipette above {_the(tool)} and slowly press the plunger to rinse the inner surface of {_the(tool)}."


COUNTING = (
    "Use a pipette to aspirate 10 μL of the cell suspension from {source} and dispense it into an empty tube.",
    "Use a pipette to aspirate 10 μL of trypan blue solution and dispense it into the same tube.",
    "Use a pipette to aspirate 10 μL of the mixture and dispense it into the counting chamber of a hemocytometer.",
    "Place the hemocytometer under a microscope, count the viable and dead cells and calculate the viable-cell percentage.",
)


def counting(source: str) -> list[str]:
    return [COUNTING[0].format(source=_the(source)), *COUNTING[1:]]


def dilute(medium: str, container: str, density: str | None) -> str:
    to = f" to {density.replace('cell/', 'cells/')}" if density else " to the target density"
    return f"Use a pipette to aspirate V mL of {medium} and dispense it into {_the(container)} to dilute the cell suspension{to}."


def seed(volume: str, source: str, plate: str, per_well: bool) -> str:
    where = f"each well of {_the(plate)}" if per_well else _the(plate)
    return f"Use a pipette to seed {human_volume(volume)} of the cell suspension from {_the(source)} into {where}."


def add_to_wells(volume: str, liquid: str, plate: str) -> str:
    return f"Use a pipette to add {human_volume(volume)} of {liquid} to each well of {_the(plate)}."


def measure(wavelength: str, plate: str) -> str:
    return f"Read the absorbance of {_the(plate)} at {wavelength.replace('nm', ' nm')} on a microplate reader and calculate cell viability."


def cut(obj: str, size: str) -> str:
    return f"Use surgical scissors to cut {_the(obj)} into pieces of approximately {size.replace('mm', ' mm')}."


def take_off(container: str, holder: str) -> str:
    return f"Take {_the(container)} off {_the(holder)} and move {'them' if container.endswith('s') else 'it'} to the workspace."


def set_down(obj: str, preposition: str, place: str) -> str:
    return f"Pick up {_the(obj)} and set {'them' if obj.endswith('s') else 'it'} down {preposition} {_the(place)}."


def transfer_solid(obj: str, source: str | None, target: str) -> str:
    src = f" from {_the(source)}" if source else ""
    return f"Use forceps to transfer {_the(obj)}{src} into {_the(target)}."


def store(volume: str, source: str, container: str) -> str:
    return f"Use a pipette to dispense {human_volume(volume)} of the cell suspension from {_the(source)} into each {container}."


def gradient(solute: str, diluent: str) -> str:
    return f"Serially dilute {_the(solute)} with {diluent} to prepare a concentration gradient."


def repeat(first: int, last: int, total: int) -> str:
    word = {2: "two", 3: "three", 4: "four", 5: "five"}.get(total, str(total))
    return f"Repeat Subtasks {first}–{last} for a total of {word} times."


# ------------------------------------------------------------------------------ monitors

def waited(subject: str, time: str, device: str | None) -> str:
    t = human_time(time)
    has = "have" if subject.endswith("s") else "has"
    if device == "centrifuge":
        return f"The centrifuge has completed the {t} centrifugation."
    if device == "incubator":
        return f"The {subject} {has} been cultured for {t}."
    if device:
        return f"The {device} has completed the {t} operation."
    return f"The {subject} {has} been allowed to stand for {t}."


_WAITED = re.compile(r"has completed the .+ (?:centrifugation|operation)\.$|been cultured for |been allowed to stand for ")


def is_wait(condition: str) -> bool:
    """Is this condition one `waited` wrote (a wait the protocol states)?"""
    return _WAITED.search(condition) is not None


def removed(liquid: str, container: str) -> str:
    return f"Most of the {liquid} has been removed from {_the(container)}."


def available(items: list[str]) -> str:
    items = [i for i in items if i]
    if not items:
        return ""
    if len(items) == 1:
        joined = items[0]
    else:
        joined = ", ".join(items[:-1]) + " and " + items[-1]
    verb = "is" if len(items) == 1 and not items[0].endswith("s") else "are"
    return f"{joined[0].upper()}{joined[1:]} {verb} available."
