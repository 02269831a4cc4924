"""Parses whose stored results carry provenance (trace and sentence records), built through the
store's own stage-recording code in the real database: the service tests use them until the parser
records provenance itself, and for the cases it never produces (a deliberately vague sentence)."""

from __future__ import annotations

import re
from typing import Any

# Our own wording (no development protocol). Sentences 1-4 are procedural, 5 is a safety remark,
# 6 is deliberately vague.
PROTOCOL = ("Aspirate the spent medium from the flask. Rinse the cells with 4 mL PBS. "
            "Add 1 mL trypsin and incubate at 37°C for 4 min. Spin the tube at 250 g for 6 min. "
            "Work near a flame at all times. Vortex gently until it looks right.")
NOT_UNDERSTOOD_REASON = "no quantity or end point that a robot could check"


def sentence_spans(text: str) -> list[tuple[int, int]]:
    return [(m.start(), m.end()) for m in re.finditer(r"[^.]+\.", text) if m.group().strip()]


def _strip(span: tuple[int, int], text: str) -> tuple[int, int]:
    a, b = span
    while a < b and text[a].isspace():
        a += 1
    return a, b


def _words(text: str) -> set[str]:
    return {w for w in re.findall(r"[a-z0-9]+", text.lower()) if len(w) > 2 or w.isdigit()}


def _find_value(text: str, value: str, a: int, b: int) -> tuple[int, int] | None:
    """`value` inside text[a:b], allowing a space between a number and its unit ("4mL" ~ "4 mL")."""
    pattern = re.sub(r"(?<=\d)(?=[^\d\s.,])", r"\\s?", re.escape(value))
    m = re.compile(pattern, re.I).search(text, a, b)
    return (m.start(), m.end()) if m else None


def constructed_provenance(text: str, program: dict[str, Any]) -> tuple[list[dict], list[dict]]:
    """Trace and sentence records for `program` over `text`, built by the test (the core parser
    fills them itself once it records provenance): each action is read from the first of the four
    procedural sentences, at or after the previous action's, that shares the most words with its
    values; a value found in its sentence gets a text origin, others the convention
    `test-defaults`; monitors come from the convention; the last action's first value is
    attributed to reviewer note 1."""
    spans = [_strip(s, text) for s in sentence_spans(text)]
    procedural = spans[:4]
    actions = [(si, ii, body) for si, st in enumerate(program["stages"]) for ii, body in enumerate(st["subtasks"])]
    trace: list[dict] = []
    items_of: dict[int, list[str]] = {i: [] for i in range(len(procedural))}
    sentence = 0
    for k, (si, ii, body) in enumerate(actions):
        words = _words(" ".join(str(v) for key, v in body.items() if key != "action"))
        overlap = [len(words & _words(text[a:b])) for a, b in procedural]
        best = max(range(sentence, len(procedural)), key=lambda j: (overlap[j], -j))
        sentence = best if overlap[best] else sentence
        a, b = procedural[sentence]
        values = {}
        for key, value in body.items():
            if key == "action":
                continue
            found = _find_value(text, str(value), a, b)
            values[key] = ({"origin": "text", "span": list(found)} if found
                           else {"origin": "convention", "convention": "test-defaults"})
        path = f"/stages/{si}/subtasks/{ii}"
        if k == len(actions) - 1 and values:
            values[next(iter(values))] = {"origin": "note", "note": 1}
        trace.append({"path": path, "source": [[a, b]], "values": values})
        items_of[sentence].append(path)
    for si, st in enumerate(program["stages"]):
        for mi, body in enumerate(st["monitor"]):
            trace.append({"path": f"/stages/{si}/monitor/{mi}", "source": [],
                          "values": {k: {"origin": "convention", "convention": "test-defaults"}
                                     for k in body if k != "type"},
                          "added_by": {"origin": "convention", "convention": "test-defaults"}})
    sentences = [{"span": list(procedural[i]), "status": "mapped", "items": items_of[i]} for i in range(len(procedural))]
    if len(spans) > 4:
        sentences.append({"span": list(spans[4]), "status": "not_procedural", "items": [],
                          "reason": "a safety remark"})
    if len(spans) > 5:
        sentences.append({"span": list(spans[5]), "status": "not_understood", "items": [],
                          "reason": NOT_UNDERSTOOD_REASON})
    return trace, sentences


def parse_with_provenance(stack: Any, text: str = PROTOCOL, *, provenance: bool = True,
                          y0_items: list[dict] | None = None) -> dict[str, Any]:
    """A succeeded rules parse of `text` recorded by `ParseService` (claim -> record, the worker's
    code path) with the stage functions run here, so that its ActSchema result can carry the
    provenance built above. Returns {"parse_id", "protocol_id", "trace", "sentences", "program"}."""
    from protoact.pipeline import act_schema, proto_rag
    from protoact.store import outbox
    from protoact.store.parses.models import Stage
    from protoact.store.parses.service import ParseService
    from protoact.store.protocols.service import ProtocolService
    from protoact_worker import runtime

    protocol = stack.create_protocol(text)
    backend = runtime.backend("rules")
    with stack.app.state.database.unit_of_work() as uow:
        svc = ParseService(uow.session)
        row = svc.create(ProtocolService(uow.session).get(protocol["id"]), backend="rules",
                         options={"use_rag": False}, enqueue=False)
        job = svc.claim(row.id, Stage.PROTO_RAG.value)
        rag = proto_rag(job.protocol_text, backend=backend, retriever=None, top_k=0)
        if y0_items is not None:
            rag.y0 = rag.y0.with_items(y0_items)
        assert svc.record_rag(job, rag.to_dict(), backend.model)
        job = svc.claim(row.id, Stage.ACT_SCHEMA.value)
        result = act_schema(rag.y0, backend=backend)
        if provenance:  # the constructed records: every status, and values of every origin, on purpose
            result.trace, result.sentences = constructed_provenance(text, result.program)
        elif not provenance:
            result.trace, result.sentences = [], []
        from protoact.ir import write_ir

        assert svc.record_schema(job, result.to_dict(), write_ir(rag.y0)) is not None
        outbox.discard(uow.session)  # the stages ran here; nothing for the worker to do
        uow.commit()
        parse_id = str(row.id)
    return {"parse_id": parse_id, "protocol_id": protocol["id"], "trace": result.trace,
            "sentences": result.sentences, "program": result.program, "y0_items": rag.y0.items_to_dict()}
