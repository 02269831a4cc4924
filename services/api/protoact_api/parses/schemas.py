from __future__ import annotations

import uuid
from datetime import datetime
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from protoact_api.body import Body


class ParseOptions(BaseModel):
    model_config = ConfigDict(extra="forbid")

    use_rag: bool = Field(default=True, description="Retrieve examples from the knowledge base (ProtoRAG)")
    top_k: int = Field(default=5, ge=0, le=50)
    allow_invalid: bool = Field(default=False, description="Keep a program that violates the action space "
                                                           "(reported in `validation`) instead of failing")
    conventions: Literal["biop2e", "none"] = Field(
        default="biop2e", description="Annotation conventions that may supply values the protocol does not state "
                                      "(protoact.conventions), marked `origin: convention` in the trace; `none`: such "
                                      "values are left out or symbolic, never made up (rules and hybrid backends)")


class ParseCreate(Body):
    backend: Literal["rules", "openai", "hybrid"] = "rules"
    options: ParseOptions = Field(default_factory=ParseOptions)
    notes: str | None = Field(default=None, max_length=100_000, description="Reviewer notes U for RefineChecker")


class ParseAccepted(BaseModel):
    id: uuid.UUID
    status: str
    location: str


class ApprovalOut(BaseModel):
    revision: int
    approved_by: str = Field(description="Name of the API key that approved")
    approved_by_key_id: uuid.UUID | None
    approved_at: datetime

    @staticmethod
    def data(a: Any) -> dict[str, Any]:
        return {"revision": a.revision_number, "approved_by": a.approved_by,
                "approved_by_key_id": a.approved_by_key_id, "approved_at": a.approved_at}


_TRACE = ("Where each program item came from: one entry per monitor/action with `path` (JSON pointer "
          "into the program), `source` (character spans of the protocol text), `values` (each parameter's "
          "origin: text / convention / note / reference) and optionally `added_by`. Empty where the "
          "backend records no provenance.")
_SENTENCES = ("Every step and sentence of the protocol: `span`, `status` (mapped, not_procedural, unsupported, "
              "not_understood), `items` (program pointers), `reason`, and on a mapped sentence whose parts were "
              "not all read, `unread` (those parts' text); on a mapped sentence, `values_left_out`: the volumes, "
              "times, temperatures, forces and speeds it states that no program value comes from (`text`, "
              "`span`). Empty where not recorded.")


class ParseOut(BaseModel):
    id: uuid.UUID
    protocol_id: uuid.UUID
    batch_id: uuid.UUID | None
    status: Literal["queued", "running", "succeeded", "failed"]
    stage: str | None = Field(description="While running: the stage running or next to run")
    error: dict[str, Any] | None = Field(description="Why it failed (problem details, with the stage)")
    backend: str
    model: str | None
    options: dict[str, Any]
    notes: str | None
    y0: str | None
    y1: str | None
    program: dict[str, Any] | None
    validation: dict[str, Any] | None
    revision: int | None = Field(description="The revision that y1/program come from")
    trace: list[dict[str, Any]] = Field(default_factory=list, description=_TRACE)
    sentences: list[dict[str, Any]] = Field(default_factory=list, description=_SENTENCES)
    approved: ApprovalOut | None = Field(default=None, description="The latest approval (GET .../program?approved=true)")
    timings: dict[str, Any]
    attempts: int
    created_at: datetime
    started_at: datetime | None
    finished_at: datetime | None

    @staticmethod
    def data(p: Any, rev: Any, approval: Any = None) -> dict[str, Any]:
        """The response as plain data: stored JSON goes out as stored, encoded once (no model round trip)."""
        rag = p.rag_result or {}
        y1 = rev.y1 if rev else ((p.refine_result or {}).get("y1") if p.refine_result else None)
        return {"id": p.id, "protocol_id": p.protocol_id, "batch_id": p.batch_id, "status": p.status,
                "stage": p.stage, "error": p.error, "backend": p.backend, "model": p.model, "options": p.options,
                "notes": p.notes, "y0": rag.get("y0"), "y1": y1, "program": rev.program if rev else None,
                "validation": rev.validation if rev else None, "revision": rev.number if rev else None,
                "trace": (rev.trace or []) if rev else [], "sentences": (rev.sentences or []) if rev else [],
                "approved": ApprovalOut.data(approval) if approval else None, "timings": p.timings or {}, "attempts": p.attempts, "created_at": p.created_at,
                "started_at": p.started_at, "finished_at": p.finished_at}


class ReviewNotesCreate(Body):
    """Numbered reviewer notes for RefineChecker on the latest revision (what the signed webhook and
    the reviewer page send): a new revision with one outcome per note."""

    notes: str = Field(min_length=1, max_length=100_000, description="Numbered notes: '1. ...\n2. ...'")
    author: str | None = Field(default=None, max_length=200, description="Who wrote them (default: the key's name)")


class RevisionCreate(Body):
    """A reviewer's own edit: exactly one of `y1` (re-mapped by ActSchema) or `program` (validated)."""

    author: str = Field(min_length=1, max_length=200)
    notes: str | None = Field(default=None, max_length=100_000)
    y1: str | None = Field(default=None, max_length=1_000_000)
    program: dict[str, Any] | None = None

    @model_validator(mode="after")
    def _one(self) -> RevisionCreate:
        if (self.y1 is None) == (self.program is None):
            raise ValueError("give exactly one of `y1` or `program`")
        return self


class RevisionOut(BaseModel):
    id: uuid.UUID
    parse_id: uuid.UUID
    number: int
    kind: str
    author: str | None
    notes: str | None
    status: str
    stage: str | None
    error: dict[str, Any] | None
    base_number: int | None
    note_outcomes: list[dict[str, Any]] | None
    y1: str | None
    program: dict[str, Any] | None
    validation: dict[str, Any] | None
    trace: list[dict[str, Any]] = Field(default_factory=list, description=_TRACE)
    sentences: list[dict[str, Any]] = Field(default_factory=list, description=_SENTENCES)
    diff: dict[str, Any] | None = Field(default=None, description="Unified diffs of `y1` and `program` against "
                                                                  "the previous succeeded revision (`against`)")
    approval: ApprovalOut | None = None
    created_at: datetime
    finished_at: datetime | None

    @classmethod
    def of(cls, r: Any, diff: dict[str, Any] | None = None, approval: Any = None) -> RevisionOut:
        return cls(id=r.id, parse_id=r.parse_id, number=r.number, kind=r.kind, author=r.author, notes=r.notes,
                   status=r.status, stage=r.stage, error=r.error, base_number=r.base_number,
                   note_outcomes=r.note_outcomes, y1=r.y1, program=r.program, validation=r.validation,
                   trace=r.trace or [], sentences=r.sentences or [], diff=diff,
                   approval=ApprovalOut(**ApprovalOut.data(approval)) if approval else None,
                   created_at=r.created_at, finished_at=r.finished_at)


class RevertCreate(Body):
    """Make a new revision equal to an earlier one; nothing is deleted."""

    author: str | None = Field(default=None, min_length=1, max_length=200,
                               description="Defaults to the API key's name")
    notes: str | None = Field(default=None, max_length=100_000, description="Why (kept with the revision)")


class RevisionDiffOut(BaseModel):
    parse_id: uuid.UUID
    from_revision: int
    to_revision: int
    y1: str
    program: str


class EventOut(BaseModel):
    kind: str
    stage: str | None
    revision_id: uuid.UUID | None
    detail: dict[str, Any] | None
    created_at: datetime
