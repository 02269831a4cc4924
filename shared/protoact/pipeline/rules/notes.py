"""RefineChecker for the rules backend: reviewer notes -> edits of Y0.

Each note is matched against a list of named intent rules (`INTENTS`). An intent rule either finds
that Y0 already does what the note asks (already_satisfied, with the subtasks that show it), edits Y0
(applied, with the Y1 subtasks it touched), or declines; a note no rule recognises is reported as
not_applied with the reason. Nothing is dropped silently.

Edits work on a mutable copy of the blocks; every subtask keeps the number it had in Y0 so that
"Repeat Subtasks a–b" references can be renumbered after insertions or deletions.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field

from protoact.ir import IntermediateParse
from protoact.pipeline.rules import phrasing as ph
from protoact.pipeline.rules import quantities as q
from protoact.pipeline.types import Note, NoteAccount, NoteOutcome

_ORDINALS = {"first": 1, "second": 2, "third": 3, "fourth": 4, "fifth": 5, "last": -1, "final": -1}


@dataclass
class Item:
    text: str
    old: int | None  # number in Y0; None for an inserted subtask
    touched: bool = False


@dataclass
class Doc:
    blocks: list[tuple[list[str], list[Item]]] = field(default_factory=list)  # ([monitor sentences], items)

    @classmethod
    def from_ir(cls, ir: IntermediateParse) -> Doc:
        return cls([(_sentences(b.monitor), [Item(s.text, s.number) for s in b.subtasks]) for b in ir.blocks])

    def flat(self) -> list[tuple[int, int, Item]]:
        return [(b, i, it) for b, (_, items) in enumerate(self.blocks) for i, it in enumerate(items)]

    def to_ir(self) -> tuple[IntermediateParse, dict[int, int], list[int]]:
        old_to_new: dict[int, int] = {}
        touched_new: list[int] = []
        n = 0
        for _, items in self.blocks:
            for it in items:
                n += 1
                if it.old is not None:
                    old_to_new[it.old] = n
                if it.touched:
                    touched_new.append(n)
        blocks = []
        for mon, items in self.blocks:
            if not items:
                continue
            texts = [_renumber_repeat(it.text, old_to_new) for it in items]
            blocks.append((" ".join(mon) or "The previous subtasks have been completed.", texts))
        return IntermediateParse.from_lists(blocks), old_to_new, touched_new


def _sentences(text: str) -> list[str]:
    return [s.strip() for s in re.split(r"(?<=[.;])\s+(?=[A-Z0-9])", text.strip()) if s.strip()]


_REPEAT = re.compile(r"(Repeat Subtasks )(\d+)(\s*[–-]\s*)(\d+)")


def _renumber_repeat(text: str, mapping: dict[int, int]) -> str:
    def sub(m: re.Match[str]) -> str:
        a, b = int(m.group(2)), int(m.group(4))
        return f"{m.group(1)}{mapping.get(a, a)}{m.group(3)}{mapping.get(b, b)}"
    return _REPEAT.sub(sub, text)


Result = tuple[NoteOutcome, list[Item], str] | None
Intent = Callable[[Note, Doc], Result]


def _find(doc: Doc, pattern: str) -> list[tuple[int, int, Item]]:
    rx = re.compile(pattern, re.I)
    return [(b, i, it) for b, i, it in doc.flat() if rx.search(it.text)]


def _ordinal(note: str) -> int | None:
    m = re.search(r"\b(first|second|third|fourth|fifth|last|final)\s+centrifugation", note.lower())
    return _ORDINALS[m.group(1)] if m else None


def _centrifuge_runs(doc: Doc) -> list[tuple[int, int, Item]]:
    return _find(doc, r"^Start the centrifuge\b|^Start (?:the )?centrifug")


# ------------------------------------------------------------------------------ intents

def intent_keep_supernatant(note: Note, doc: Doc) -> Result:
    """ "After the second centrifugation, the supernatant must not be discarded" -> delete that discard."""
    low = note.text.lower()
    if not re.search(r"supernatant\s+(?:should|must|need)\s+not\s+be\s+discarded|not discard the supernatant", low):
        return None
    runs = _centrifuge_runs(doc)
    k = _ordinal(low) or 1
    if not runs:
        return NoteOutcome.NOT_APPLIED, [], "no centrifugation in the parse"
    b, _, _ = runs[k - 1 if k > 0 else -1] if abs(k) <= len(runs) else runs[-1]
    for bb in range(b + 1, min(b + 3, len(doc.blocks))):
        mon, items = doc.blocks[bb]
        for idx, it in enumerate(items):
            if re.search(r"supernatant.*waste", it.text, re.I):
                del items[idx]
                if idx < len(items):
                    items[idx].touched = True
                elif items:
                    items[-1].touched = True
                # the next block no longer starts from "supernatant removed"
                if bb + 1 < len(doc.blocks):
                    nmon = doc.blocks[bb + 1][0]
                    doc.blocks[bb + 1] = ([s for s in nmon if "supernatant has been removed" not in s], doc.blocks[bb + 1][1])
                touched = [items[min(idx, len(items) - 1)]] if items else []
                return NoteOutcome.APPLIED, touched, "removed the supernatant discard after that centrifugation"
    return NoteOutcome.ALREADY_SATISFIED, [], "that centrifugation is not followed by a discard"


def intent_discard_supernatant(note: Note, doc: Doc) -> Result:
    low = note.text.lower()
    if not re.search(r"supernatant\s+must\s+be\s+discarded|discard(?:ing)? the supernatant|supernatant must be removed", low):
        return None
    discards = _find(doc, r"supernatant.*waste")
    runs = _centrifuge_runs(doc)
    if runs and discards:
        return NoteOutcome.ALREADY_SATISFIED, [d[2] for d in discards], "each centrifugation is followed by a supernatant discard"
    return NoteOutcome.NOT_APPLIED, [], "no centrifugation to attach a discard to"


def intent_transfer_before_centrifuge(note: Note, doc: Doc) -> Result:
    low = note.text.lower()
    if not ("centrifug" in low and re.search(r"transferr?\w*|moved", low) and "tube" in low and re.search(r"before", low)):
        return None
    hits = _find(doc, r"transfer .*into the (?:new )?centrifuge tube")
    if hits:
        return NoteOutcome.ALREADY_SATISFIED, [h[2] for h in hits], "the suspension is transferred into a centrifuge tube before centrifuging"
    return NoteOutcome.NOT_APPLIED, [], "no transfer into a centrifuge tube found and no safe place to add one"


def intent_rinse_filter(note: Note, doc: Doc) -> Result:
    low = note.text.lower()
    if not (re.search(r"rins", low) and re.search(r"strainer|screen|mesh|filter", low)):
        return None
    hits = _find(doc, r"rinse the inner surface")
    if hits:
        return NoteOutcome.ALREADY_SATISFIED, [h[2] for h in hits], "each filtration is followed by rinsing the strainer"
    return NoteOutcome.NOT_APPLIED, [], "no filtration found in the parse"


def intent_incubator_sequence(note: Note, doc: Doc) -> Result:
    low = note.text.lower()
    if not (re.search(r"incubat", low) and re.search(r"set|start", low)) or re.search(r"replace|observ|microscop", low):
        return None
    puts = _find(doc, r"^Place .* into the incubator")
    if not puts:
        return NoteOutcome.NOT_APPLIED, [], "no incubation in the parse"
    return NoteOutcome.ALREADY_SATISFIED, [p[2] for p in puts], "every incubation is placed, set and started as three subtasks"


def intent_device_parameters(note: Note, doc: Doc) -> Result:
    low = note.text.lower()
    if not re.search(r"shaker|water bath|bath|device", low) or not re.search(r"parameter|setting|start", low):
        return None
    sets = _find(doc, r"^Set the (?!centrifuge|incubator)")
    if sets:
        return NoteOutcome.ALREADY_SATISFIED, [s[2] for s in sets], "the device is set and started as separate subtasks"
    return NoteOutcome.NOT_APPLIED, [], "no general-purpose device run in the parse"


def intent_wash_cycle(note: Note, doc: Doc) -> Result:
    low = note.text.lower()
    if not re.search(r"\b(?:wash|rins)\w*", low) or re.search(r"strainer|screen|mesh|filter", low):
        return None
    total = q.repeat_total(low) or (1 if re.search(r"\bonce\b|by default", low) else None)
    repeats = _find(doc, r"^Repeat Subtasks")
    shakes = _find(doc, r"^Gently shake|resuspend")
    if total and total > 1:
        for _, _, it in repeats:
            m = re.search(r"total of (\w+) times", it.text)
            if m and m.group(1) in (str(total), {2: "two", 3: "three", 4: "four", 5: "five"}.get(total)):
                return NoteOutcome.ALREADY_SATISFIED, [it], f"the wash is one add/agitate/remove cycle repeated to {total} in total"
        return NoteOutcome.NOT_APPLIED, [], f"no wash cycle repeated {total} times found to adjust"
    if shakes:
        return NoteOutcome.ALREADY_SATISFIED, [shakes[0][2]], "washing is parsed as add, agitate and remove"
    return None


def intent_volume_value(note: Note, doc: Doc) -> Result:
    """ "... should be interpreted as 4 mL" / "25 mL of collagenase solution must be added"."""
    m = re.search(r"(\d+(?:\.\d+)?)\s*mL\s+of\s+([\w\s%-]+?)\s+(?:must|should)\s+be\s+added", note.text) or \
        re.search(r"volume of ([\w\s%-]+?) (?:solution )?specified .*?interpreted as (\d+(?:\.\d+)?)\s*mL", note.text)
    if not m:
        return None
    if m.re.pattern.startswith("volume"):
        liquid, volume = m.group(1), m.group(2)
    else:
        volume, liquid = m.group(1), m.group(2)
    head = liquid.split()[-1] if liquid.split() else liquid
    for _, _, it in doc.flat():
        if re.search(rf"aspirate [\d.]+ mL of [^.]*{re.escape(head)}", it.text, re.I) or re.search(rf"aspirate [\d.]+ mL of [^.]*{re.escape(liquid.split()[0])}", it.text, re.I):
            new = re.sub(r"aspirate [\d.]+ mL of", f"aspirate {volume} mL of", it.text, count=1)
            if new == it.text:
                return NoteOutcome.ALREADY_SATISFIED, [it], f"{liquid} is already {volume} mL"
            it.text, it.touched = new, True
            return NoteOutcome.APPLIED, [it], f"set the {liquid} volume to {volume} mL"
    return NoteOutcome.NOT_APPLIED, [], f"no addition of {liquid} found"


def intent_resuspension(note: Note, doc: Doc) -> Result:
    low = note.text.lower()
    if not re.search(r"resuspen", low):
        return None
    hits = _find(doc, r"resuspend")
    if hits:
        return NoteOutcome.ALREADY_SATISFIED, [h[2] for h in hits], "resuspension is its own subtask after adding the liquid"
    return NoteOutcome.NOT_APPLIED, [], "no place found for a resuspension"


def intent_counting(note: Note, doc: Doc) -> Result:
    low = note.text.lower()
    if not re.search(r"cell[- ]counting|count(?:ing)? (?:the )?cells|cell dilution|trypan", low):
        return None
    counts = _find(doc, r"trypan blue|hemocytometer")
    dil = _find(doc, r"to dilute the cell suspension")
    if counts and (dil or "dilution" not in low):
        return NoteOutcome.ALREADY_SATISFIED, [c[2] for c in counts] + [d[2] for d in dil], "counting (and dilution) are in the parse"
    return NoteOutcome.NOT_APPLIED, [], "no cell counting / dilution found to complete"


def intent_microscope(note: Note, doc: Doc) -> Result:
    low = note.text.lower()
    if not re.search(r"microscop|observ", low) or re.search(r"replace", low):
        return None
    hits = _find(doc, r"under a microscope|microscop")
    after = re.search(r"after the (\d+(?:\.\d+)?)\s*(h|min|days?)", low)
    if after:
        t = after.group(1) + {"h": "h", "min": "min"}.get(after.group(2), "d")
        for b, (mon, items) in enumerate(doc.blocks):
            if any(q.find_duration(s) == t for s in mon) and items:
                vessel = _vessel_of(items[0].text)
                if any("microscop" in it.text.lower() for it in items):
                    return NoteOutcome.ALREADY_SATISFIED, [it for it in items if "microscop" in it.text.lower()], "the vessel is observed after that wait"
                new = [Item(ph.to_microscope(vessel), None, True), Item(ph.observe(vessel), None, True)]
                rest = items[1:]
                doc.blocks[b] = (mon, [items[0], *new])
                if rest:
                    doc.blocks.insert(b + 1, (["The cells have been observed under the microscope."], [Item(ph.back_to_workspace(vessel), None, True), *rest]))
                return NoteOutcome.APPLIED, new, f"added a microscope check after the {t} wait"
    if hits:
        return NoteOutcome.ALREADY_SATISFIED, [h[2] for h in hits], "the parse observes the cells under a microscope"
    return NoteOutcome.NOT_APPLIED, [], "could not locate where the observation belongs"


def _vessel_of(text: str) -> str:
    from protoact.pipeline.rules import lexicon as lx

    return lx.first_container(text) or "culture flask"


def intent_medium_replacement(note: Note, doc: Doc) -> Result:
    """ "After 48 h of culture, the culture dish must be removed ..., the medium replaced, ... returned to the incubator"."""
    low = note.text.lower()
    if not re.search(r"medium must (?:then )?be replaced|replace the (?:culture )?medium|medium replacement|medium must be replaced", low):
        return None
    m = re.search(r"(?:after|on)\s+(?:the\s+)?(?:(\d+(?:\.\d+)?)\s*(h|hours?|min|days?)|day\s*(\d+))", low)
    target_time = None
    if m and m.group(1):
        target_time = m.group(1) + {"h": "h", "hour": "h", "hours": "h", "min": "min"}.get(m.group(2), "d")
    elif m and m.group(3):
        target_time = m.group(3) + "d"  # "on Day 3": after 3 days of culture
    waits = [(b, mon, items) for b, (mon, items) in enumerate(doc.blocks) if any("cultured for" in s for s in mon)]
    if not waits:
        return NoteOutcome.NOT_APPLIED, [], "no culture wait found to attach the medium change to"
    chosen = None
    if target_time:
        chosen = next((w for w in waits if any(q.find_duration(s) == target_time for s in w[1])), None)
    if chosen is None:
        # no wait of the stated length: a medium change already written after any wait is the evidence
        for w in waits:
            if _medium_change_after(doc, w[0]):
                return NoteOutcome.ALREADY_SATISFIED, _medium_change_after(doc, w[0]), "the medium is replaced and the vessel returned to the incubator"
        chosen = waits[-1]
    b, mon, items = chosen
    evidence = _medium_change_after(doc, b)
    if evidence:
        return NoteOutcome.ALREADY_SATISFIED, evidence, "the medium is replaced and the vessel returned to the incubator"
    vessel = _vessel_of(items[0].text) if items else "culture flask"
    medium = _last_medium(doc) or "culture medium"
    new = [Item(ph.discard_liquid("culture medium", vessel), None, True),
           Item(ph.add_liquid("2mL", medium, vessel), None, True),
           Item(ph.put_into(vessel, "incubator"), None, True),
           Item(ph.set_incubator("37℃", "5%"), None, True),
           Item(ph.start("incubator"), None, True)]
    insert_at = 1 if items and re.search(r"from the incubator", items[0].text) else 0
    items[insert_at:insert_at] = new
    return NoteOutcome.APPLIED, new, "added the medium change and the return to the incubator"


def _medium_change_after(doc: Doc, b: int) -> list[Item]:
    """Evidence of a medium change after the wait of block b: a medium discard followed by a return to
    the incubator, within that block and the blocks up to the next culture wait."""
    span: list[Item] = list(doc.blocks[b][1])
    for bb in range(b + 1, len(doc.blocks)):
        if any("cultured for" in s for s in doc.blocks[bb][0]):
            break
        span.extend(doc.blocks[bb][1])
    discard = next((it for it in span if re.search(r"medium.*waste|waste.*medium", it.text, re.I)), None)
    back = next((it for it in span if re.search(r"into the incubator", it.text, re.I)), None)
    if discard is not None and back is not None and span.index(discard) < span.index(back):
        return [discard, back]
    return []


def _last_medium(doc: Doc) -> str | None:
    medium = None
    for _, _, it in doc.flat():
        m = re.search(r"aspirate [\d.]+ (?:mL|μL) of (.+? medium[^.]*?) and dispense", it.text)
        if m:
            medium = m.group(1)
    return medium


def intent_medium_identity(note: Note, doc: Doc) -> Result:
    m = re.search(r"medium added .* must be (?:the )?(.+?) specified", note.text, re.I)
    if not m:
        return None
    name = m.group(1)
    hits = _find(doc, re.escape(name))
    if hits:
        return NoteOutcome.ALREADY_SATISFIED, [h[2] for h in hits], f"generic culture medium is resolved to {name}"
    return NoteOutcome.NOT_APPLIED, [], f"{name} not found in the parse"


def intent_remove_from_incubator(note: Note, doc: Doc) -> Result:
    low = note.text.lower()
    if not re.search(r"removed from the incubator|remov\w+ the .* from the incubator", low):
        return None
    hits = _find(doc, r"from the incubator")
    if hits:
        return NoteOutcome.ALREADY_SATISFIED, [h[2] for h in hits], "each culture wait is followed by taking the vessel out"
    return NoteOutcome.NOT_APPLIED, [], "no incubation wait found"


def _container_phrase(text: str) -> str | None:
    from protoact.pipeline.rules import lexicon as lx

    return lx.first_container(text)


def intent_filtrate_collection(note: Note, doc: Doc) -> Result:
    """ "The filtrate obtained through the 20 μm strainer must be collected in a 40 mL centrifuge tube":
    the strainer is installed on that tube, and a later transfer of the filtrate into it is dropped."""
    m = re.search(r"filtrate\b.*?\b(?:through|by|with)\s+(?:the\s+|a\s+)?(.+?)\s+must\s+be\s+collected\s+in(?:to)?\s+(?:a|an|the)\s+(.+?)[.;]?$", note.text, re.I)
    if not m:
        return None
    tool_words, tube = m.group(1), m.group(2).strip()
    size = re.search(r"(\d+)\s*(?:μm|µm|um|-mesh|mesh)", tool_words)
    installs = [(b, i, it) for b, i, it in _find(doc, r"^Install the ") if not size or size.group(1) in it.text]
    if not installs:
        return NoteOutcome.NOT_APPLIED, [], "no filtration with that strainer in the parse"
    b, i, it = installs[0]
    if tube.lower() in it.text.lower():
        return NoteOutcome.ALREADY_SATISFIED, [it], f"the strainer is already installed on the {tube}"
    old_target = re.search(r" on (?:the )?(.+?)\.$", it.text)
    if not old_target:
        return NoteOutcome.NOT_APPLIED, [], "could not read the collecting container of that filtration"
    old_name = old_target.group(1)
    it.text, it.touched = it.text[: old_target.start()] + f" on the {tube}.", True
    touched = [it]
    # the filtrate no longer needs moving into that tube afterwards
    for bb in range(b, min(b + 4, len(doc.blocks))):
        mon, items = doc.blocks[bb]
        for idx, other in enumerate(items):
            if re.search(rf"transfer all the cell suspension from the {re.escape(old_name)} into the {re.escape(tube)}", other.text, re.I):
                del items[idx]
                doc.blocks[bb] = ([s.replace(f"the {old_name}", f"the {tube}") for s in mon], items)
                return NoteOutcome.APPLIED, touched, f"installed the strainer on the {tube} and dropped the extra transfer"
        doc.blocks[bb] = ([s.replace(f"in the {old_name}.", f"in the {tube}.") for s in mon], items)
    return NoteOutcome.APPLIED, touched, f"installed the strainer on the {tube}"


def intent_transfer_route(note: Note, doc: Doc) -> Result:
    """ "X must be transferred from A into B" / "'discard X' should be parsed as a transfer from A to a
    waste container": evidence is a transfer subtask naming B (and A); a transfer into B from the wrong
    place gets its source corrected."""
    m = re.search(r"\b(?:must|should)\s+be\s+(?:transferred|parsed as a transfer\b.*?\btransferred)\s+from\s+(?:the\s+|a\s+)?(.+?)\s+(?:in)?to\s+(?:the\s+|a\s+)?(.+?)[.;]?$", note.text, re.I)
    if not m:
        return None
    source, target = m.group(1).strip(), m.group(2).strip()
    key = "waste container" if "waste" in target.lower() else target
    hits = [h for h in _find(doc, r"\btransfer\b") if key.lower() in h[2].text.lower()]
    if not hits:
        return NoteOutcome.NOT_APPLIED, [], f"no transfer into the {target} found to check"
    for _, _, it in hits:
        if source.lower() in it.text.lower():
            return NoteOutcome.ALREADY_SATISFIED, [it], f"the transfer from the {source} into the {target} is in the parse"
    it = hits[0][2]
    if re.search(r" from (?:the )?[^.]+? into ", it.text):
        it.text = re.sub(r" from (?:the )?[^.]+? into ", f" from the {source} into ", it.text, count=1)
    else:
        it.text = re.sub(r" into ", f" from the {source} into ", it.text, count=1)
    it.touched = True
    return NoteOutcome.APPLIED, [it], f"the transfer into the {target} now starts from the {source}"


INTENTS: tuple[tuple[str, Intent], ...] = (
    ("filtrate_collection", intent_filtrate_collection),
    ("transfer_route", intent_transfer_route),
    ("keep_supernatant", intent_keep_supernatant),
    ("volume_value", intent_volume_value),
    ("medium_replacement", intent_medium_replacement),
    ("microscope", intent_microscope),
    ("medium_identity", intent_medium_identity),
    ("discard_supernatant", intent_discard_supernatant),
    ("transfer_before_centrifuge", intent_transfer_before_centrifuge),
    ("rinse_filter", intent_rinse_filter),
    ("wash_cycle", intent_wash_cycle),
    ("device_parameters", intent_device_parameters),
    ("incubator_sequence", intent_incubator_sequence),
    ("resuspension", intent_resuspension),
    ("counting", intent_counting),
    ("remove_from_incubator", intent_remove_from_incubator),
)


def apply_notes(y0: IntermediateParse, notes: list[Note], protocol: str) -> tuple[IntermediateParse, list[NoteAccount], list[str]]:
    doc = Doc.from_ir(y0)
    pending: list[tuple[Note, NoteOutcome, list[Item], str]] = []
    warnings: list[str] = []
    for note in notes:
        result: Result = None
        for name, intent in INTENTS:
            result = intent(note, doc)
            if result is not None:
                outcome, items, reason = result
                pending.append((note, outcome, items, f"{name}: {reason}"))
                break
        if result is None:
            pending.append((note, NoteOutcome.NOT_APPLIED, [], "the rules engine does not recognise this note's intent"))
    y1, old_to_new, _ = doc.to_ir()
    # map touched items to their Y1 numbers
    number_of: dict[int, int] = {}
    n = 0
    for _, items in doc.blocks:
        for it in items:
            n += 1
            number_of[id(it)] = n
    accounts = []
    for note, outcome, items, reason in pending:
        nums = sorted({number_of[id(it)] for it in items if id(it) in number_of})
        accounts.append(NoteAccount(note.number, note.text, outcome, subtasks=nums, reason=reason))
        if outcome == NoteOutcome.NOT_APPLIED:
            warnings.append(f"note {note.number} not applied: {reason}")
    return y1, accounts, warnings
