"""The three stages as functions of their inputs and a backend.

ProtoRAG(P) -> Y0, RefineChecker(Y0, U, history) -> Y1, ActSchema(Y1) -> A. The service's worker
calls these one task per stage; the CLI and the benchmark call `run_pipeline`.
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass, field
from typing import Any

from protoact.action_space import validate_program
from protoact.errors import InputError, ValidationFailed
from protoact.ir import IntermediateParse
from protoact.pipeline.types import (
    ActSchemaResult,
    Backend,
    Message,
    Note,
    NoteAccount,
    NoteOutcome,
    ProtoRAGResult,
    RefineResult,
    Retriever,
    parse_notes,
)

MAX_PROTOCOL_CHARS = 1_000_000
# control characters other than tab, newline and carriage return, and the replacement character
_BINARY_CHARS = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ufffd]")


def check_protocol_text(protocol: str | bytes) -> str:
    """The one gate every backend's input passes: UTF-8 text, not empty, not binary, not huge."""
    if isinstance(protocol, bytes | bytearray):
        try:
            protocol = bytes(protocol).decode("utf-8")
        except UnicodeDecodeError as exc:
            raise InputError(f"protocol is not UTF-8 text (byte {exc.start})") from exc
    if not isinstance(protocol, str):
        raise InputError("protocol text must be a string")
    if "\x00" in protocol:
        raise InputError("protocol text contains NUL bytes (binary data?)")
    if not protocol.strip():
        raise InputError("protocol text is empty")
    if len(protocol) > MAX_PROTOCOL_CHARS:
        raise InputError(f"protocol text is {len(protocol)} characters; the limit is {MAX_PROTOCOL_CHARS}")
    bad = len(_BINARY_CHARS.findall(protocol, 0, 10000))
    if bad > 20:
        raise InputError("protocol text looks binary (many control or replacement characters)")
    return protocol


def proto_rag(protocol: str, *, backend: Backend, retriever: Retriever | None = None, top_k: int = 5) -> ProtoRAGResult:
    check_protocol_text(protocol)
    started = time.perf_counter()
    references = retriever.search(protocol, top_k) if retriever is not None and top_k > 0 else []
    retrieval_ms = (time.perf_counter() - started) * 1000
    y0, info, history = backend.parse(protocol, references)
    info.duration_ms = (time.perf_counter() - started) * 1000
    info.extra["retrieval_ms"] = retrieval_ms
    info.extra["reference_ids"] = [r.id for r in references]
    sentences = info.extra.pop("sentences", None) or []  # backends that record provenance put them here
    return ProtoRAGResult(y0=y0, references=references, info=info, history=history, sentences=sentences)


def refine_checker(y0: IntermediateParse, notes: list[Note] | str, history: list[Message], *, backend: Backend,
                   protocol: str) -> RefineResult:
    if isinstance(notes, str):
        notes = parse_notes(notes)
    started = time.perf_counter()
    y1, accounts, info, new_history = backend.refine(y0, notes, history, protocol)
    info.duration_ms = (time.perf_counter() - started) * 1000
    numbers = {a.number for a in accounts}
    missing = [n.number for n in notes if n.number not in numbers]
    if missing:
        # A backend must account for every note; treat silence as "not applied", loudly.
        for n in notes:
            if n.number in missing:
                accounts.append(NoteAccount(n.number, n.text, NoteOutcome.NOT_APPLIED, reason="backend gave no account"))
        info.warnings.append(f"backend gave no account of notes {missing}")
    return RefineResult(y1=y1, notes=sorted(accounts, key=lambda a: a.number), info=info, history=new_history)


def act_schema(y1: IntermediateParse, *, backend: Backend, require_valid: bool = True,
               sentences: list[dict[str, Any]] | None = None, protocol: str | None = None) -> ActSchemaResult:
    """`sentences`: ProtoRAG's sentence records; with a backend that records a trace they come back
    with program pointers (`protoact.pipeline.record.link_sentences`) and, given the `protocol` text,
    the values each mapped sentence states that no item carries."""
    started = time.perf_counter()
    program, info = backend.to_program(y1)
    info.duration_ms = (time.perf_counter() - started) * 1000
    violations = [v.to_dict() for v in validate_program(program)]
    if violations and require_valid:
        raise ValidationFailed(f"{backend.name} produced an invalid program: {len(violations)} violation(s)",
                               details=violations)
    trace = info.extra.pop("trace", None) or []
    dropped = info.extra.pop("dropped", None) or []
    linked: list[dict[str, Any]] = []
    if sentences and (trace or dropped):
        from protoact.pipeline.record import link_sentences

        linked = link_sentences(sentences, trace, dropped, program, protocol)
    return ActSchemaResult(program=program, info=info, violations=violations,
                           repair_rounds=int(info.extra.get("repair_rounds", 0)), trace=trace, sentences=linked)


@dataclass
class PipelineResult:
    protocol: str
    rag: ProtoRAGResult
    refine: RefineResult | None
    schema: ActSchemaResult
    config: dict[str, Any] = field(default_factory=dict)

    @property
    def final_ir(self) -> IntermediateParse:
        return self.refine.y1 if self.refine is not None else self.rag.y0

    def to_dict(self) -> dict[str, Any]:
        return {"config": self.config, "rag": self.rag.to_dict(),
                "refine": self.refine.to_dict() if self.refine else None, "schema": self.schema.to_dict()}


def run_pipeline(protocol: str, notes: str | list[Note] | None = None, *, backend: Backend,
                 retriever: Retriever | None = None, top_k: int = 5, use_rag: bool = True,
                 use_refine: bool = True, use_schema: bool = True) -> PipelineResult:
    """Run ProtoRAG -> RefineChecker -> ActSchema. The switches are the paper's ablations; what a
    switch means for a given backend is the backend's business (see `backend.ablation_support`)."""
    rag = proto_rag(protocol, backend=backend, retriever=retriever if use_rag else None, top_k=top_k if use_rag else 0)
    refine = None
    if use_refine and notes:
        refine = refine_checker(rag.y0, notes, rag.history, backend=backend, protocol=protocol)
    final = refine.y1 if refine else rag.y0
    if use_schema:
        schema = act_schema(final, backend=backend, sentences=rag.sentences, protocol=protocol)
    else:
        to_raw = getattr(backend, "to_program_unconstrained", None)
        if to_raw is None:
            schema = act_schema(final, backend=backend)
            schema.info.warnings.append("this backend has no unconstrained mapping; --no-schema has no effect")
        else:
            started = time.perf_counter()
            program, info = to_raw(final)
            info.duration_ms = (time.perf_counter() - started) * 1000
            schema = ActSchemaResult(program=program, info=info,
                                     violations=[v.to_dict() for v in validate_program(program)])
    return PipelineResult(protocol=protocol, rag=rag, refine=refine, schema=schema,
                          config={"backend": backend.name, "model": backend.model, "use_rag": use_rag,
                                  "use_refine": use_refine, "use_schema": use_schema, "top_k": top_k})
