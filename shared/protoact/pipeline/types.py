"""Data passed between the three stages. Everything here is JSON-serialisable (`to_dict` /
`from_dict`), because the service stores each stage's result in SQL and a later task resumes
from it."""

from __future__ import annotations

import re
from dataclasses import asdict, dataclass, field
from enum import StrEnum
from typing import Any, Protocol

from protoact.ir import IntermediateParse, parse_ir, write_ir

Message = dict[str, str]  # {"role": "system"|"user"|"assistant", "content": "..."}


@dataclass
class StageInfo:
    """What ran a stage and what it cost."""

    stage: str
    backend: str
    model: str | None = None
    duration_ms: float = 0.0
    prompt_tokens: int | None = None
    completion_tokens: int | None = None
    warnings: list[str] = field(default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> StageInfo:
        return cls(**d)


@dataclass
class Reference:
    """One knowledge-base chunk retrieved for a protocol."""

    id: str
    source: str
    text: str
    distance: float | None = None
    metadata: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Reference:
        return cls(**d)


@dataclass
class Note:
    number: int
    text: str


class NoteOutcome(StrEnum):
    APPLIED = "applied"
    PARTIALLY_APPLIED = "partially_applied"
    ALREADY_SATISFIED = "already_satisfied"
    NOT_APPLIED = "not_applied"


@dataclass
class NoteAccount:
    """What RefineChecker did with one reviewer note."""

    number: int
    text: str
    outcome: NoteOutcome
    subtasks: list[int] = field(default_factory=list)  # subtask numbers (in Y1) it touched
    reason: str | None = None
    # What shows the outcome: one entry per requirement the note states that holds in Y1,
    # {"check": what was required, "holds": what was found, "subtasks": [Y1 numbers]}.
    evidence: list[dict[str, Any]] = field(default_factory=list)
    # The edits made for this note (`protoact.refine.edits`, as dicts: {"edit": "insert", ...}).
    edits: list[dict[str, Any]] = field(default_factory=list)
    # What the note asks that was not done (partially_applied / not_applied), one line each.
    left: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["outcome"] = str(self.outcome)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> NoteAccount:
        """Reads the dicts of every version (older ones have no evidence/edits/left; unknown keys
        from newer ones are ignored)."""
        known = {f: d[f] for f in ("number", "text", "subtasks", "reason", "evidence", "edits", "left") if f in d}
        return cls(**known, outcome=NoteOutcome(d["outcome"]))


_NOTE_START = re.compile(r"^\s*(?:note\s*)?(\d+)[.)、:]\s*", re.I)


def parse_notes(text: str) -> list[Note]:
    """Split numbered reviewer notes ("1. ...", "2) ..."); unnumbered text becomes one note each
    paragraph, so nothing a reviewer wrote is dropped."""
    notes: list[Note] = []
    for line in text.replace("\r\n", "\n").split("\n"):
        if not line.strip():
            continue
        m = _NOTE_START.match(line)
        if m:
            notes.append(Note(number=int(m.group(1)), text=line[m.end():].strip()))
        elif notes:
            notes[-1].text = f"{notes[-1].text} {line.strip()}"
        else:
            notes.append(Note(number=1, text=line.strip()))
    return notes


@dataclass
class ProtoRAGResult:
    y0: IntermediateParse
    references: list[Reference]
    info: StageInfo
    history: list[Message] = field(default_factory=list)

    # Every step and sentence of the protocol with its status (`protoact.provenance.SentenceRecord`
    # dicts); their `items` name the Y0 item ids until ActSchema turns them into program pointers.
    sentences: list[dict[str, Any]] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return {"y0": write_ir(self.y0), "y0_items": self.y0.items_to_dict(),
                "references": [r.to_dict() for r in self.references],
                "info": self.info.to_dict(), "history": self.history, "sentences": self.sentences}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ProtoRAGResult:
        y0 = parse_ir(d["y0"], strict=False).with_items(d.get("y0_items"))
        return cls(y0=y0, references=[Reference.from_dict(r) for r in d["references"]],
                   info=StageInfo.from_dict(d["info"]), history=list(d.get("history") or []),
                   sentences=list(d.get("sentences") or []))


@dataclass
class RefineResult:
    y1: IntermediateParse
    notes: list[NoteAccount]
    info: StageInfo
    history: list[Message] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return {"y1": write_ir(self.y1), "y1_items": self.y1.items_to_dict(), "notes": [n.to_dict() for n in self.notes],
                "info": self.info.to_dict(), "history": self.history}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> RefineResult:
        y1 = parse_ir(d["y1"], strict=False).with_items(d.get("y1_items"))
        return cls(y1=y1, notes=[NoteAccount.from_dict(n) for n in d["notes"]],
                   info=StageInfo.from_dict(d["info"]), history=list(d.get("history") or []))


@dataclass
class ActSchemaResult:
    program: dict[str, Any]
    info: StageInfo
    violations: list[dict[str, str]] = field(default_factory=list)  # empty when valid
    repair_rounds: int = 0
    # One `protoact.provenance.trace_entry` per program item (monitors and actions), and the
    # sentence records with program pointers; empty where the backend records no provenance.
    trace: list[dict[str, Any]] = field(default_factory=list)
    sentences: list[dict[str, Any]] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return {"program": self.program, "info": self.info.to_dict(), "violations": self.violations,
                "repair_rounds": self.repair_rounds, "trace": self.trace, "sentences": self.sentences}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ActSchemaResult:
        return cls(program=d["program"], info=StageInfo.from_dict(d["info"]),
                   violations=list(d.get("violations") or []), repair_rounds=d.get("repair_rounds", 0),
                   trace=list(d.get("trace") or []), sentences=list(d.get("sentences") or []))


class Retriever(Protocol):
    def search(self, text: str, k: int) -> list[Reference]: ...


class Backend(Protocol):
    """What a backend implements. Each method is a pure function of its inputs (plus the backend's
    configuration); the stage functions in `protoact.pipeline.stages` add timing and validation."""

    name: str
    model: str | None

    def parse(self, protocol: str, references: list[Reference]) -> tuple[IntermediateParse, StageInfo, list[Message]]: ...

    def refine(self, y0: IntermediateParse, notes: list[Note], history: list[Message],
               protocol: str) -> tuple[IntermediateParse, list[NoteAccount], StageInfo, list[Message]]: ...

    def to_program(self, y1: IntermediateParse) -> tuple[dict[str, Any], StageInfo]: ...
