"""What the parse page shows, computed from stored rows: the protocol text cut into segments (each
knowing its sentence and the program items read from it), the program as an outline with the
origin of every value, and validation problems placed at the item they concern. Pure functions."""

from __future__ import annotations

from collections import Counter, defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from itertools import pairwise
from typing import Any

STATUS_LABELS = {"mapped": "mapped", "not_procedural": "not procedural", "unsupported": "unsupported",
                 "not_understood": "not understood"}
QUOTE_CHARS = 160


@dataclass
class Segment:
    text: str
    items: list[str]  # program pointers whose recorded source covers this piece of text
    values: list[str] = field(default_factory=list)  # program pointers with a value read from this text


@dataclass
class TextBlock:
    """A run of the protocol text: one sentence record (`status` set) or text outside every record."""

    segments: list[Segment]
    status: str | None = None
    reason: str | None = None
    items: list[str] = field(default_factory=list)
    number: int | None = None  # 1-based, in text order

    @property
    def label(self) -> str | None:
        return STATUS_LABELS.get(self.status or "", self.status)

    @property
    def text(self) -> str:
        return "".join(s.text for s in self.segments)


def _span(raw: Any, size: int) -> tuple[int, int] | None:
    try:
        a, b = int(raw[0]), int(raw[1])
    except (TypeError, ValueError, IndexError):
        return None
    a, b = max(0, min(a, size)), max(0, min(b, size))
    return (a, b) if a < b else None


def text_blocks(text: str, sentences: Sequence[Mapping[str, Any]], trace: Sequence[Mapping[str, Any]]) -> list[TextBlock]:
    """Cut `text` at every sentence and source boundary (one sweep). Spans are clipped to the text;
    a piece that two sentence records cover belongs to the one that starts first."""
    size = len(text)
    records = sorted(((span, rec) for rec in sentences if (span := _span(rec.get("span"), size))),
                     key=lambda r: r[0])
    opens: dict[int, list[tuple[str, Any]]] = defaultdict(list)
    closes: dict[int, list[tuple[str, Any]]] = defaultdict(list)
    for i, ((a, b), _) in enumerate(records):
        opens[a].append(("sentence", i))
        closes[b].append(("sentence", i))
    for entry in trace:
        for raw in entry.get("source") or ():
            span = _span(raw, size)
            if span and entry.get("path"):
                opens[span[0]].append(("item", str(entry["path"])))
                closes[span[1]].append(("item", str(entry["path"])))
        for origin in (entry.get("values") or {}).values():
            for part in origin.get("parts") or (origin,):  # a composite value: each part read
                span = _span(part.get("span"), size) if part.get("origin") == "text" else None
                if span and entry.get("path"):
                    opens[span[0]].append(("value", str(entry["path"])))
                    closes[span[1]].append(("value", str(entry["path"])))
    cuts = sorted({0, size, *opens, *closes})
    active: Counter[tuple[str, Any]] = Counter()
    blocks: list[TextBlock] = []
    owner_of_last: int | None = None
    for a, b in pairwise(cuts):
        for key in closes.get(a, ()):
            active[key] -= 1
        for key in opens.get(a, ()):
            active[key] += 1
        live = [k for k, n in active.items() if n > 0]
        owner = min((i for kind, i in live if kind == "sentence"), default=None)
        seg = Segment(text[a:b], sorted(p for kind, p in live if kind == "item"),
                      sorted({p for kind, p in live if kind == "value"}))
        if blocks and owner == owner_of_last:
            blocks[-1].segments.append(seg)
            continue
        if owner is None:
            blocks.append(TextBlock([seg]))
        else:
            rec = records[owner][1]
            blocks.append(TextBlock([seg], status=str(rec.get("status") or "not_understood"), reason=rec.get("reason"),
                                    items=[str(x) for x in rec.get("items") or []]))
        owner_of_last = owner
    for n, block in enumerate((b for b in blocks if b.status is not None), start=1):
        block.number = n
    return blocks


def status_counts(sentences: Iterable[Mapping[str, Any]]) -> dict[str, int]:
    counts = dict.fromkeys(STATUS_LABELS, 0)
    for rec in sentences:
        status = str(rec.get("status"))
        counts[status] = counts.get(status, 0) + 1
    return counts


@dataclass
class Param:
    key: str
    value: str
    origin: str  # "text", "convention", "note", "reference" or "unrecorded"
    origin_label: str


@dataclass
class OutlineItem:
    path: str
    kind: str  # "monitor" or "action"
    name: str
    params: list[Param]
    quotes: list[str]
    added_by: str | None
    problems: list[str]
    traced: bool

    @property
    def dom_id(self) -> str:
        return "item" + self.path.replace("/", "-")


@dataclass
class OutlineStage:
    number: int
    monitors: list[OutlineItem]
    subtasks: list[OutlineItem]
    problems: list[str]


def _quote(text: str, span: tuple[int, int]) -> str:
    q = " ".join(text[span[0]:span[1]].split())
    return q if len(q) <= QUOTE_CHARS else q[: QUOTE_CHARS - 1] + "…"


def describe_origin(origin: Mapping[str, Any] | None, text: str) -> tuple[str, str]:
    """(kind, human-readable description) of one `ValueOrigin` dict; a composite value (`parts`)
    lists the origin of each part, and its kind is "mixed" when the parts differ."""
    if not origin:
        return "unrecorded", "origin not recorded"
    if origin.get("parts"):
        described = [describe_origin(part, text) for part in origin["parts"]]
        kinds = {k for k, _ in described}
        return (kinds.pop() if len(kinds) == 1 else "mixed"), "; ".join(label for _, label in described)
    kind = str(origin.get("origin"))
    if kind == "text":
        span = _span(origin.get("span"), len(text))
        return kind, f"protocol text: “{_quote(text, span)}”" if span else "protocol text (span outside the text)"
    if kind == "convention":
        return kind, f"convention: {origin.get('convention')}"
    if kind == "note":
        n = origin.get("note")
        return kind, f"reviewer note {n}" if n is not None else "a reviewer's direct edit"
    if kind == "reference":
        return kind, f"knowledge-base reference: {origin.get('reference')}"
    return kind, kind


def _value(v: Any) -> str:
    if isinstance(v, str):
        return v
    import json

    return json.dumps(v, ensure_ascii=False)


def outline(program: Mapping[str, Any] | None, trace: Sequence[Mapping[str, Any]], text: str,
            violations: Sequence[Mapping[str, Any]]) -> tuple[list[OutlineStage], list[str]]:
    """The program as stages -> monitor conditions -> subtasks; returns it and the validation
    problems that concern no item (e.g. the program's top level)."""
    by_path = {str(t.get("path")): t for t in trace if t.get("path")}
    stages: list[OutlineStage] = []
    item_paths: list[str] = []
    for si, stage in enumerate((program or {}).get("stages") or []):
        if not isinstance(stage, Mapping):
            stage = {}
        built: dict[str, list[OutlineItem]] = {"monitor": [], "subtasks": []}
        for key, kind, name_key in (("monitor", "monitor", "type"), ("subtasks", "action", "action")):
            entries = stage.get(key) or []
            for ii, body in enumerate(entries if isinstance(entries, list) else []):
                body = body if isinstance(body, Mapping) else {}
                path = f"/stages/{si}/{key}/{ii}"
                entry = by_path.get(path)
                values = (entry or {}).get("values") or {}
                params = []
                for k, v in body.items():
                    if k == name_key:
                        continue
                    origin, label = describe_origin(values.get(k), text) if entry else ("unrecorded", "no trace")
                    params.append(Param(str(k), _value(v), origin, label))
                quotes = [_quote(text, s) for s in (_span(raw, len(text)) for raw in (entry or {}).get("source") or ())
                          if s]
                added = (entry or {}).get("added_by")
                built[key].append(OutlineItem(path=path, kind=kind, name=str(body.get(name_key, "?")), params=params,
                                              quotes=quotes, added_by=describe_origin(added, text)[1] if added else None,
                                              problems=[], traced=entry is not None))
                item_paths.append(path)
        stages.append(OutlineStage(si + 1, built["monitor"], built["subtasks"], []))
    loose = place_problems(stages, violations)
    return stages, loose


def place_problems(stages: list[OutlineStage], violations: Sequence[Mapping[str, Any]]) -> list[str]:
    items = {it.path: it for st in stages for it in (*st.monitors, *st.subtasks)}
    loose: list[str] = []
    for v in violations:
        pointer = str(v.get("pointer") or "")
        message = str(v.get("message") or v.get("code") or "invalid")
        parts = pointer.split("/")
        item = items.get("/".join(parts[:5])) if len(parts) >= 5 else None
        if item is not None:
            item.problems.append(f"{'/'.join(parts[5:]) or 'item'}: {message}")
            continue
        if len(parts) >= 3 and parts[1] == "stages" and parts[2].isdigit() and int(parts[2]) < len(stages):
            stages[int(parts[2])].problems.append(f"{'/'.join(parts[3:]) or 'stage'}: {message}")
            continue
        loose.append(f"{pointer or '/'}: {message}")
    return loose


@dataclass
class DiffLine:
    kind: str  # "add", "del", "hunk", "file", "same"
    text: str


def diff_lines(unified: str | None) -> list[DiffLine]:
    out = []
    for line in (unified or "").splitlines():
        if line.startswith(("+++", "---")):
            kind = "file"
        elif line.startswith("@@"):
            kind = "hunk"
        elif line.startswith("+"):
            kind = "add"
        elif line.startswith("-"):
            kind = "del"
        else:
            kind = "same"
        out.append(DiffLine(kind, line))
    return out
