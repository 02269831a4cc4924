from __future__ import annotations

import uuid
from datetime import datetime
from enum import StrEnum
from typing import Any

from sqlalchemy import ForeignKey, Index, Integer, String, Text, UniqueConstraint
from sqlalchemy.orm import Mapped, mapped_column, relationship

from protoact.store.db import Base, IdMixin, utcnow


class JobStatus(StrEnum):
    QUEUED = "queued"
    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"


ACTIVE = (JobStatus.QUEUED.value, JobStatus.RUNNING.value)


class Stage(StrEnum):
    PROTO_RAG = "proto_rag"
    REFINE_CHECKER = "refine_checker"
    ACT_SCHEMA = "act_schema"


class Parse(IdMixin, Base):
    """One run of the pipeline over a protocol. The row is the source of truth for the job: `stage`
    is the next stage to run, `claim_token` marks the worker that runs it now."""

    __tablename__ = "parses"
    __table_args__ = (Index("ix_parses_status_heartbeat", "status", "heartbeat_at"),)

    tenant_id: Mapped[uuid.UUID] = mapped_column(ForeignKey("tenants.id", ondelete="CASCADE"), index=True)
    protocol_id: Mapped[uuid.UUID] = mapped_column(ForeignKey("protocols.id", ondelete="CASCADE"), index=True)
    batch_id: Mapped[uuid.UUID | None] = mapped_column(ForeignKey("batches.id", ondelete="SET NULL"), index=True)
    backend: Mapped[str] = mapped_column(String(50))
    model: Mapped[str | None] = mapped_column(String(200))
    options: Mapped[dict[str, Any]]
    notes: Mapped[str | None] = mapped_column(Text)
    status: Mapped[str] = mapped_column(String(20), default=JobStatus.QUEUED.value)
    stage: Mapped[str | None] = mapped_column(String(30), default=Stage.PROTO_RAG.value)
    error: Mapped[dict[str, Any] | None]
    rag_result: Mapped[dict[str, Any] | None]
    refine_result: Mapped[dict[str, Any] | None]
    schema_result: Mapped[dict[str, Any] | None]
    timings: Mapped[dict[str, Any]] = mapped_column(default=dict)
    claim_token: Mapped[str | None] = mapped_column(String(64))
    attempts: Mapped[int] = mapped_column(Integer, default=0)
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
    started_at: Mapped[datetime | None]
    finished_at: Mapped[datetime | None]
    heartbeat_at: Mapped[datetime] = mapped_column(default=utcnow)

    protocol = relationship("Protocol", lazy="select")


class RevisionKind(StrEnum):
    PIPELINE = "pipeline"  # revision 1, produced by the parse itself
    REVIEW_NOTES = "review_notes"  # reviewer notes -> RefineChecker -> ActSchema
    EDITED_Y1 = "edited_y1"  # a reviewer's Y1 -> ActSchema
    EDITED_PROGRAM = "edited_program"  # a reviewer's program, validated
    REVERT = "revert"  # a copy of an earlier revision (`base_number`); nothing is deleted


class Revision(IdMixin, Base):
    __tablename__ = "revisions"
    __table_args__ = (UniqueConstraint("parse_id", "number"), Index("ix_revisions_status_heartbeat", "status", "heartbeat_at"))

    parse_id: Mapped[uuid.UUID] = mapped_column(ForeignKey("parses.id", ondelete="CASCADE"), index=True)
    number: Mapped[int] = mapped_column(Integer)
    kind: Mapped[str] = mapped_column(String(30))
    author: Mapped[str | None] = mapped_column(String(200))
    notes: Mapped[str | None] = mapped_column(Text)
    status: Mapped[str] = mapped_column(String(20), default=JobStatus.QUEUED.value)
    stage: Mapped[str | None] = mapped_column(String(30))
    error: Mapped[dict[str, Any] | None]
    base_number: Mapped[int | None] = mapped_column(Integer)
    y1: Mapped[str | None] = mapped_column(Text)
    # The provenance items of Y1's lines (`IntermediateParse.items_to_dict`), so that a later
    # revision's edits and ActSchema keep them; None where unknown (a reviewer's own Y1 text).
    y1_items: Mapped[list[Any] | None]
    note_outcomes: Mapped[list[Any] | None]
    history: Mapped[list[Any] | None]
    program: Mapped[dict[str, Any] | None]
    validation: Mapped[dict[str, Any] | None]
    # Provenance from ActSchema (`protoact.provenance`): one trace entry per program item, and the
    # sentence records of the protocol; empty where the backend records none or a reviewer edited
    # the program directly.
    trace: Mapped[list[Any] | None]
    sentences: Mapped[list[Any] | None]
    stage_info: Mapped[dict[str, Any]] = mapped_column(default=dict)
    claim_token: Mapped[str | None] = mapped_column(String(64))
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
    finished_at: Mapped[datetime | None]
    heartbeat_at: Mapped[datetime] = mapped_column(default=utcnow)


class Approval(IdMixin, Base):
    """A reviewer's approval of one revision, who and when (append-only). The approved program of
    a parse is the program of its most recently approved revision."""

    __tablename__ = "approvals"
    __table_args__ = (UniqueConstraint("revision_id"),)

    parse_id: Mapped[uuid.UUID] = mapped_column(ForeignKey("parses.id", ondelete="CASCADE"), index=True)
    revision_id: Mapped[uuid.UUID] = mapped_column(ForeignKey("revisions.id", ondelete="CASCADE"))
    revision_number: Mapped[int] = mapped_column(Integer)
    approved_by: Mapped[str] = mapped_column(String(200))
    approved_by_key_id: Mapped[uuid.UUID | None]
    approved_at: Mapped[datetime] = mapped_column(default=utcnow)


class JobEvent(Base):
    """Append-only log of state changes, written in the same transaction as the change."""

    __tablename__ = "job_events"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    parse_id: Mapped[uuid.UUID] = mapped_column(ForeignKey("parses.id", ondelete="CASCADE"), index=True)
    revision_id: Mapped[uuid.UUID | None]
    kind: Mapped[str] = mapped_column(String(40))
    stage: Mapped[str | None] = mapped_column(String(30))
    detail: Mapped[dict[str, Any] | None]
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
