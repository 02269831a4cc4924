"""Parse records: `{"program", "trace", "sentences", "notes", "warnings"}` (issue 9).

`program` is the action program exactly as the metrics read it; `trace` has one entry per program
item (`protoact.provenance.trace_entry`); `sentences` accounts for every sentence of every non-blank
line of the protocol; `notes` are the reviewer-note accounts; `warnings` every stage's warnings.
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from typing import Any

from protoact.provenance import SentenceStatus

REFUSED = "an item was not emitted: "  # the reason prefix of a sentence one of whose items was refused


def _overlap(unit: tuple[int, int], spans: list[tuple[int, int]]) -> bool:
    return any(a < unit[1] and b > unit[0] for a, b in spans)


def _overlapping_entries(units: list[tuple[int, int]], entries: list[list[tuple[int, int]]]) -> list[list[int]]:
    """For each unit, the indices (in order) of the entries one of whose spans overlaps it. Sentence
    units come in text order without overlaps, so each span finds its units by bisection instead of
    every unit being tested against every span; units in any other order are tested one by one."""
    starts = [u[0] for u in units]
    ends = [u[1] for u in units]
    ordered = all(starts[i] <= starts[i + 1] and ends[i] <= ends[i + 1] for i in range(len(units) - 1))
    if not ordered:
        return [[i for i, spans in enumerate(entries) if _overlap(u, spans)] for u in units]
    found: list[set[int]] = [set() for _ in units]
    for i, spans in enumerate(entries):
        for a, b in spans:
            # units with end > a (ends ascend) and start < b (starts ascend)
            for k in range(bisect_right(ends, a), bisect_left(starts, b)):
                found[k].add(i)
    return [sorted(f) for f in found]


def _resource_check_paths(program: dict[str, Any] | None) -> set[str]:
    if not program:
        return set()
    return {f"/stages/{s}/monitor/{i}" for s, stage in enumerate(program.get("stages", []))
            for i, m in enumerate(stage.get("monitor", [])) if m.get("type") == "resource_ready"}


def _carried_spans(trace: list[dict[str, Any]]) -> list[tuple[int, int]]:
    return [(v["span"][0], v["span"][1]) for t in trace for v in t.get("values", {}).values()
            if v.get("origin") == "text" and v.get("span")]


def values_left_out(text: str, unit: tuple[int, int], carried: list[tuple[int, int]]) -> list[dict[str, Any]]:
    """The volumes, times, temperatures, forces and speeds a sentence states that no program value comes
    from (`{"text", "span"}` each): a mapped sentence says what of it the robot will not do. A value span
    that covers the whole sentence (an unnamed role placed on it) carries none of its quantities."""
    from protoact.quantities import Kind, find_quantities

    kinds = (Kind.VOLUME, Kind.DURATION, Kind.TEMPERATURE, Kind.FORCE, Kind.SPEED)
    inside = [(a, b) for a, b in carried if a < unit[1] and unit[0] < b and not (a <= unit[0] and b >= unit[1])]
    out = []
    for q in find_quantities(text[unit[0]:unit[1]]):
        if q.kind not in kinds or q.attributive:
            continue  # (an attributive quantity is a container's size: "a 15 ml tube")
        start, end = unit[0] + q.span[0], unit[0] + q.span[1]
        if not any(a < end and start < b for a, b in inside):
            out.append({"text": q.text, "span": [start, end]})
    return out


def link_sentences(sentences: list[dict[str, Any]], trace: list[dict[str, Any]], dropped: list[dict[str, Any]],
                   program: dict[str, Any] | None = None, text: str | None = None) -> list[dict[str, Any]]:
    """The sentence records with the program pointers of the trace; a sentence whose items were all
    removed (a reviewer note, the audit, invalid) says so. A sentence whose only items are resource
    checks of the program keeps the status it was given (its operation is not in the program). With the
    protocol `text`, a mapped sentence lists the values it states that no item carries (`values_left_out`)."""
    resource_checks = _resource_check_paths(program)
    carried = _carried_spans(trace) if text is not None else []
    out = []
    units = [(rec["span"][0], rec["span"][1]) for rec in sentences]
    overlapping = _overlapping_entries(units, [[(s[0], s[1]) for s in t["source"]] for t in trace])
    dropped_spans = [(d, [(s[0], s[1]) for s in d["source"]]) for d in dropped]
    for k, rec in enumerate(sentences):
        unit = units[k]
        paths = [trace[i]["path"] for i in overlapping[k]]
        new = dict(rec)
        if paths and str(rec.get("reason") or "").startswith(REFUSED):
            new["items"] = paths  # a refused item: not understood, the items that remain listed
        elif paths and rec["status"] != SentenceStatus.MAPPED and all(p in resource_checks for p in paths):
            new["items"] = paths  # only the materials it names: its status and reason stand
        elif paths:
            new.update(status=str(SentenceStatus.MAPPED), items=paths)
            if not rec.get("unread"):
                new.pop("reason", None)  # (a partly mapped sentence keeps the reason that names its unread parts)
            if text is not None and (left := values_left_out(text, unit, carried)):
                new["values_left_out"] = left
        elif rec["status"] == SentenceStatus.MAPPED:
            why = next((d["reason"] for d, spans in dropped_spans if _overlap(unit, spans)), None)  # type: ignore[arg-type]
            new.update(status=str(SentenceStatus.NOT_UNDERSTOOD), items=[],
                       reason=why or "its program items were removed (by a reviewer note or as invalid)")
        out.append(new)
    return out



def build_record(result: Any) -> dict[str, Any]:
    """The parse record of a `protoact.pipeline.stages.PipelineResult`."""
    warnings = [*result.rag.info.warnings, *(result.refine.info.warnings if result.refine else []), *result.schema.info.warnings]
    return {"program": result.schema.program, "trace": result.schema.trace,
            "sentences": result.schema.sentences or result.rag.sentences,
            "notes": [n.to_dict() for n in result.refine.notes] if result.refine else [],
            "warnings": warnings}
