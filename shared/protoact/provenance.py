"""Where every item of an action program, and every value in it, came from.

The action program itself stays in the paper's format (no extra keys, so the metrics are
unchanged). Provenance travels beside it:

- an `Item` is one program entry (a monitor or an action) together with the spans of the protocol
  text it was read from and one `ValueOrigin` per parameter;
- the intermediate representation carries the items of each subtask and monitor line
  (`protoact.ir.IRSubtask.items`, `IRBlock.monitor_items`), so RefineChecker's edits move them with
  the text and ActSchema assembles the program without re-reading English;
- `SentenceRecord`s account for every step and sentence of the input, mapped or not.

Offsets are character offsets into the protocol text exactly as given (end exclusive).
A parse record (`protoact parse --format record`) is `{"program", "trace", "sentences", "notes",
"warnings"}`; `build_trace` turns the items of a final IR into the `trace` list.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

Span = tuple[int, int]


class Origin(StrEnum):
    TEXT = "text"  # read from the protocol text (span)
    CONVENTION = "convention"  # added by a named annotation convention (`--conventions biop2e`)
    NOTE = "note"  # asked for by reviewer note N (or by a reviewer's direct edit: note is None)
    REFERENCE = "reference"  # taken from a retrieved knowledge-base example


@dataclass(frozen=True)
class ValueOrigin:
    origin: Origin
    span: Span | None = None
    convention: str | None = None
    note: int | None = None
    reference: str | None = None

    def __post_init__(self) -> None:
        required = {Origin.TEXT: self.span, Origin.CONVENTION: self.convention, Origin.REFERENCE: self.reference}
        if self.origin in required and required[self.origin] is None:
            raise ValueError(f"a value of origin {self.origin!s} needs its {_KEY[self.origin]}")
        if self.span is not None and not (0 <= self.span[0] <= self.span[1]):
            raise ValueError(f"bad span {self.span}")

    @classmethod
    def text(cls, start: int, end: int) -> ValueOrigin:
        return cls(Origin.TEXT, span=(start, end))

    @classmethod
    def by_convention(cls, name: str) -> ValueOrigin:
        return cls(Origin.CONVENTION, convention=name)

    @classmethod
    def by_note(cls, number: int | None) -> ValueOrigin:
        return cls(Origin.NOTE, note=number)

    @classmethod
    def by_reference(cls, kb_id: str) -> ValueOrigin:
        return cls(Origin.REFERENCE, reference=kb_id)

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"origin": str(self.origin)}
        if self.origin is Origin.TEXT:
            d["span"] = list(self.span)  # type: ignore[arg-type]
        elif self.origin is Origin.CONVENTION:
            d["convention"] = self.convention
        elif self.origin is Origin.NOTE:
            d["note"] = self.note
        else:
            d["reference"] = self.reference
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> ValueOrigin:
        span = d.get("span")
        return cls(Origin(d["origin"]), span=tuple(span) if span is not None else None,  # type: ignore[arg-type]
                   convention=d.get("convention"), note=d.get("note"), reference=d.get("reference"))


_KEY = {Origin.TEXT: "span", Origin.CONVENTION: "convention", Origin.REFERENCE: "reference"}


@dataclass(frozen=True)
class Item:
    """One program entry (`body` is exactly what goes into the program: `{"action": ..., ...}` for an
    action, `{"type": ..., ...}` for a monitor) and where it came from. `added_by` is set when the
    entry itself (not only a value) exists because of a convention, a note or a reference."""

    body: Mapping[str, Any]
    source: tuple[Span, ...] = ()
    values: Mapping[str, ValueOrigin] = field(default_factory=dict)
    added_by: ValueOrigin | None = None

    @property
    def is_monitor(self) -> bool:
        return "type" in self.body and "action" not in self.body

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"body": dict(self.body), "source": [list(s) for s in self.source],
                             "values": {k: v.to_dict() for k, v in self.values.items()}}
        if self.added_by is not None:
            d["added_by"] = self.added_by.to_dict()
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Item:
        return cls(body=dict(d["body"]), source=tuple(tuple(s) for s in d.get("source") or ()),  # type: ignore[misc]
                   values={k: ValueOrigin.from_dict(v) for k, v in (d.get("values") or {}).items()},
                   added_by=ValueOrigin.from_dict(d["added_by"]) if d.get("added_by") else None)

    def unaccounted_values(self) -> list[str]:
        """Parameter keys of the body that have no recorded origin (must be empty in a faithful parse)."""
        keys = [k for k in self.body if k not in ("action", "type")]
        return [k for k in keys if k not in self.values]


class SentenceStatus(StrEnum):
    MAPPED = "mapped"  # gave one or more program items
    NOT_PROCEDURAL = "not_procedural"  # title, heading, material list, recipe, rationale, warning, option...
    UNSUPPORTED = "unsupported"  # a lab operation no primitive covers (the reason names it)
    NOT_UNDERSTOOD = "not_understood"  # procedural, but not read safely (the reason says why)


@dataclass
class SentenceRecord:
    span: Span
    status: SentenceStatus
    items: list[str] = field(default_factory=list)  # JSON pointers into the program, e.g. /stages/0/subtasks/3
    reason: str | None = None
    # a mapped sentence's clauses that no operation was read from ("take 1 mL of the culture" before
    # "and centrifuge"): the rest of the sentence runs, these parts do not
    unread: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"span": list(self.span), "status": str(self.status), "items": list(self.items)}
        if self.reason is not None:
            d["reason"] = self.reason
        if self.unread:
            d["unread"] = list(self.unread)
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> SentenceRecord:
        return cls(span=tuple(d["span"]), status=SentenceStatus(d["status"]),  # type: ignore[arg-type]
                   items=list(d.get("items") or []), reason=d.get("reason"), unread=list(d.get("unread") or []))


def trace_entry(path: str, item: Item) -> dict[str, Any]:
    """One entry of a parse record's `trace`."""
    entry: dict[str, Any] = {"path": path, "source": [list(s) for s in item.source],
                             "values": {k: v.to_dict() for k, v in item.values.items()}}
    if item.added_by is not None:
        entry["added_by"] = item.added_by.to_dict()
    return entry


def uncovered_lines(text: str, spans: Iterable[Span]) -> list[Span]:
    """Spans of non-blank lines of `text` that no span touches: a complete `sentences` list leaves none."""
    covered = sorted(spans)
    missing: list[Span] = []
    pos = 0
    for line in text.splitlines(keepends=True):
        start, end = pos, pos + len(line.rstrip("\r\n"))
        pos += len(line)
        stripped = line.strip()
        if not stripped:
            continue
        lo = start + (len(line) - len(line.lstrip()))
        hi = start + len(line.rstrip())
        if not any(s < hi and e > lo for s, e in covered):
            missing.append((lo, min(hi, end)))
    return missing
