"""Parse records: `{"program", "trace", "sentences", "notes", "warnings"}` (issue 9).

`program` is the action program exactly as the metrics read it; `trace` has one entry per program
item (`protoact.provenance.trace_entry`); `sentences` accounts for every sentence of every non-blank
line of the protocol; `notes` are the reviewer-note accounts; `warnings` every stage's warnings.
"""

from __future__ import annotations

from typing import Any

from protoact.provenance import SentenceStatus

REFUSED = "an item was not emitted: "  # the reason prefix of a sentence one of whose items was refused


def _overlap(unit: tuple[int, int], spans: list[tuple[int, int]]) -> bool:
    return any(a < unit[1] and b > unit[0] for a, b in spans)


def link_sentences(sentences: list[dict[str, Any]], trace: list[dict[str, Any]], dropped: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The sentence records with the program pointers of the trace; a sentence whose items were all
    removed (a reviewer note, the audit, invalid) says so."""
    out = []
    for rec in sentences:
        unit = tuple(rec["span"])
        paths = [t["path"] for t in trace if _overlap(unit, [tuple(s) for s in t["source"]])]  # type: ignore[arg-type]
        new = dict(rec)
        if paths and str(rec.get("reason") or "").startswith(REFUSED):
            new["items"] = paths  # a refused item: not understood, the items that remain listed
        elif paths:
            new.update(status=str(SentenceStatus.MAPPED), items=paths)
            new.pop("reason", None)
        elif rec["status"] == SentenceStatus.MAPPED:
            why = next((d["reason"] for d in dropped if _overlap(unit, [tuple(s) for s in d["source"]])), None)  # type: ignore[arg-type]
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
