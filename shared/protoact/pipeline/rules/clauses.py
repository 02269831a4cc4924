"""Reading a protocol into a clause structure: initial state, numbered steps, sentences, clauses.

Linear in the length of the text: every pass is a regular-expression scan or a split.
"""

from __future__ import annotations

import re
import unicodedata
from dataclasses import dataclass, field

from protoact.pipeline.rules import quantities as q

_STEP_MARK = re.compile(
    r"^\s*(?:step\s*)?(?:\(\s*(\d{1,2}|[a-zA-Z])\s*\)|(\d{1,2}|[a-zA-Z])\s*[.)](?=\s)|(\d{1,2})\s*[:：])\s*", re.I)
_INITIAL = re.compile(r"^\s*(?:initial (?:state|condition)s?|starting (?:material|state)|materials?|prerequisites?)\s*[:：]\s*", re.I)
_SENTENCE_END = re.compile(r"(?<=[.;!?])\s+(?=[A-Z(])")
# Clause boundaries inside a sentence: ", and", ", then", "and then", "; ", ", followed by".
_CLAUSE_SPLIT = re.compile(
    r",?\s+and then\s+|,\s*then\s+|;\s+|,\s*followed by\s+|\s+then\s+|,\s+and\s+(?=[a-z]+\b)|,\s+(?=(?:add|centrifuge|discard|remove|"
    r"resuspend|transfer|wash|rinse|incubate|culture|seed|filter|aspirate|collect|place|shake|swirl|digest|count|"
    r"dilute|observe|measure|return|replace|cut|mince|allow|leave|let|stand|adjust|layer|stop)\b)|\s+and\s+(?=(?:add|centrifuge|discard|adjust|"
    r"remove|resuspend|transfer|wash|rinse|incubate|culture|seed|filter|aspirate|collect|place|shake|gently|swirl|"
    r"digest|count|dilute|observe|measure|read|return|replace|calculate|continue|cut|mince|allow|leave|perform|layer)\b)"
    # rule adverb_then_verb: "... and slowly layer the blood on top" is a new clause
    r"|\s+and\s+(?=(?:slowly|carefully|gently)\s+(?:layer|overlay|add|transfer|pipette|dispense|pour|collect)\b)", re.I)


@dataclass(frozen=True)
class Clause:
    """One instruction-sized piece of a step, with the quantities found in it."""

    step: str  # the step label ("1", "a", "" when unnumbered)
    text: str
    condition: str | None = None  # "when the cells become rounded" -> the condition text
    volume: str | None = None
    volumes: tuple[str, ...] = ()
    force: str | None = None
    speed: str | None = None
    duration: str | None = None
    temperature: str | None = None
    co2: str | None = None
    density: str | None = None
    wavelength: str | None = None
    mesh: str | None = None
    size: str | None = None
    times: int | None = None

    @property
    def low(self) -> str:
        return self.text.lower()


@dataclass
class ProtocolText:
    initial_state: str | None
    steps: list[tuple[str, str]] = field(default_factory=list)  # (label, text)


def normalise(text: str) -> str:
    text = unicodedata.normalize("NFC", text).replace("\r\n", "\n").replace("\r", "\n")
    text = text.replace("\u00a0", " ").replace("\t", " ")
    text = text.replace("\\times", "×").replace("\\", "")
    text = re.sub(r"\((\d[\d.\s]*[×x*]\s*10\^?\d+)\)", r"\1", text)  # "(5 × 10^5) cells/mL"
    text = re.sub(r"(?<=\d),(?=\d{3}\b)", "", text)  # "1,000 rpm" -> "1000 rpm"
    # rule number_word_duration: "for three days" is "for 3 days"
    text = _NUMBER_WORD_TIME.sub(lambda m: str(_NUMBER_WORDS[m.group(1).lower()]) + " ", text)
    text = re.sub(r"[ ]{2,}", " ", text)
    return text


_NUMBER_WORDS = {w: i for i, w in enumerate("zero one two three four five six seven eight nine ten eleven twelve".split())}
_NUMBER_WORD_TIME = re.compile(r"\b(" + "|".join(list(_NUMBER_WORDS)[1:]) + r")\s+(?=(?:h|hours?|days?|min|minutes?|weeks?|seconds?)\b)", re.I)


def split_protocol(text: str) -> ProtocolText:
    """Initial-state line and numbered steps. Unnumbered paragraphs are steps too."""
    initial: str | None = None
    steps: list[tuple[str, str]] = []
    current_label: str | None = None
    current = None
    current_lines: list[str] = []
    auto = 0

    def flush() -> None:
        nonlocal current_lines, current_label
        if current_lines:
            steps.append((current_label or "", " ".join(current_lines).strip()))
        current_lines = []

    for raw in text.split("\n"):
        line = raw.strip()
        if not line:
            continue
        if initial is None and not steps and not current_lines and (m := _INITIAL.match(line)):
            initial = line[m.end():].strip()
            continue
        m = _STEP_MARK.match(line)
        if m:
            flush()
            current_label = m.group(1) or m.group(2) or m.group(3)
            current_lines = [line[m.end():]]
        else:
            if current_lines and not line[:1].isupper():
                current_lines.append(line)
            else:
                flush()
                auto += 1
                current_label = current_label if current_lines else str(auto)
                current_lines = [line]
    flush()
    del current
    return ProtocolText(initial_state=initial, steps=[(lab, s) for lab, s in steps if s])


_WHEN = re.compile(r"^(?:when|once|after|until|as soon as|if)\s+(.+?),\s*(.+)$", re.I)
# rule observable_state_condition: only a condition about the state of the cells or tissue ("when the
# cells become rounded") is a checkpoint; "after washing", "after the final rinse", "after filtration"
# merely sequence the steps and must not become a microscope check.
_STATE_SUBJECT = re.compile(r"\b(?:cells?|tissues?|fragments?|particles?|pieces?|monolayer|halo|confluen\w*|clump\w*|cluster\w*|colon(?:y|ies)|sphere\w*|outgrowth)\b", re.I)


_STATE_VERB = re.compile(r"\b(?:become|becomes|became|detach\w*|round\w*|reach\w*|adher\w*|attach\w*|grow\w*|grown|appear\w*|float\w*|observed|visible|spread\w*)\b", re.I)


def is_state_condition(text: str) -> bool:
    return bool(_STATE_SUBJECT.search(text) or _STATE_VERB.search(text)) and not re.search(r"\b(?:cultured|incubat\w*|frozen|freezing|thaw\w*)\b.*\bfor\b", text, re.I)


_CYCLE_HEADER = re.compile(r"^(?:wash|rinse)\w*(?:\s+(?:the|them|it|cells?|pellet|cell pellet|[\w-]+\s+cells))*\s*[:：]\s*", re.I)


_PROCEED_IF = re.compile(r"(?:^|,\s*)(?:then\s+)?(?:proceed|continue|go on)\b[^,]*?\bif\s+(.+)$", re.I)


def make_clause(step: str, text: str, condition: str | None = None) -> Clause:
    text = text.strip(" ,.;")
    return Clause(step=step, text=text, condition=condition, volume=q.find_volume(text),
                  volumes=tuple(q.find_volumes(text)), force=q.find_force(text), speed=q.find_speed(text),
                  duration=q.find_duration(text), temperature=q.find_temperature(text), co2=q.find_co2(text),
                  density=q.find_density(text), wavelength=q.find_wavelength(text), mesh=q.find_mesh(text),
                  size=q.find_size(text), times=q.repeat_total(text))


def split_clauses(step: str, text: str) -> list[Clause]:
    out: list[Clause] = []
    for sentence in _SENTENCE_END.split(text):
        sentence = sentence.strip()
        if not sentence:
            continue
        condition = None
        m = _WHEN.match(sentence)
        if m and q.find_duration(m.group(1)) and _WHEN.match(m.group(2)):
            # rule time_then_state: "After 5 days, when the cells ..., replace ..." is a wait clause
            # ("After 5 days") followed by a state condition on the rest
            out.append(make_clause(step, sentence[:m.start(2)]))
            sentence = m.group(2)
            m = _WHEN.match(sentence)
        if m and not q.find_duration(m.group(1)):
            condition, sentence = m.group(1), m.group(2)
            if not is_state_condition(condition):
                condition = None
        # rule cycle_header: "Wash the cells: add 10 mL of PBS, resuspend, centrifuge ..." -- the words
        # before the colon name the cycle the following clauses spell out; they are no step of their own
        hm = _CYCLE_HEADER.match(sentence)
        header = None
        if hm and _CLAUSE_SPLIT.search(sentence[hm.end():]):
            header, sentence = sentence[:hm.end()].strip(" :"), sentence[hm.end():]
            out.append(make_clause(step, "cycle start: " + header))
        parts = [p for p in _CLAUSE_SPLIT.split(sentence) if p and p.strip(" ,.;")]
        # rule proceed_if_state: "..., proceed with the following steps if the cells are observed to be
        # suspended" makes the stated cell state the checkpoint of an observation
        for i, part in enumerate(parts):
            pm = _PROCEED_IF.search(part.strip(" ,.;:"))
            if pm and is_state_condition(pm.group(1)):
                head = part.strip(" ,.;:")[: pm.start()].strip(" ,")
                before = parts[:i] + ([head] if head else [])
                out.extend(make_clause(step, x, condition if j == 0 else None) for j, x in enumerate(before))
                parts, condition = ["observe the cells"] + parts[i + 1:], pm.group(1)
                break
        for i, part in enumerate(parts):
            out.append(make_clause(step, part, condition if i == 0 else None))
    return out


def read_protocol(text: str) -> tuple[str | None, list[Clause]]:
    parsed = split_protocol(normalise(text))
    clauses: list[Clause] = []
    for label, body in parsed.steps:
        clauses.extend(split_clauses(label, body))
    return parsed.initial_state, clauses
