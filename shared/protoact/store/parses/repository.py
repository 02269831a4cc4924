from __future__ import annotations

import uuid
from datetime import datetime
from typing import Any

from sqlalchemy import Text, cast, func, or_, select, update
from sqlalchemy.orm import Session

from protoact.store.db import utcnow
from protoact.store.parses.models import ACTIVE, Approval, JobEvent, JobStatus, Parse, Revision


class ParseRepository:
    def __init__(self, session: Session):
        self.session = session

    # -- parses --------------------------------------------------------------------------------
    def get(self, parse_id: uuid.UUID) -> Parse | None:
        return self.session.get(Parse, parse_id)

    def get_with_current(self, parse_id: uuid.UUID, tenant_id: uuid.UUID | None = None
                         ) -> tuple[Parse, Revision | None, Approval | None] | None:
        """The parse, its latest succeeded revision and its latest approval, in one statement."""
        latest = (select(func.max(Revision.number)).where(Revision.parse_id == Parse.id,
                                                         Revision.status == JobStatus.SUCCEEDED.value)
                  .correlate(Parse).scalar_subquery())
        approved = (select(Approval.id).where(Approval.parse_id == Parse.id)
                    .order_by(Approval.approved_at.desc(), Approval.revision_number.desc()).limit(1)
                    .correlate(Parse).scalar_subquery())
        q = (select(Parse, Revision, Approval)
             .outerjoin(Revision, (Revision.parse_id == Parse.id) & (Revision.number == latest))
             .outerjoin(Approval, Approval.id == approved)
             .where(Parse.id == parse_id))
        if tenant_id is not None:
            q = q.where(Parse.tenant_id == tenant_id)
        row = self.session.execute(q).first()
        return (row[0], row[1], row[2]) if row else None

    def current_view(self, parse_id: uuid.UUID, tenant_id: uuid.UUID | None = None) -> Any | None:
        """What GET /v1/parses/{id} shows, in one statement: scalar columns, the two texts pulled out of
        the stage results by the database (not the whole results), and the JSON columns as their
        stored text, to be passed on without decoding."""
        latest = (select(func.max(Revision.number)).where(Revision.parse_id == Parse.id,
                                                         Revision.status == JobStatus.SUCCEEDED.value)
                  .correlate(Parse).scalar_subquery())
        approved = (select(Approval.id).where(Approval.parse_id == Parse.id)
                    .order_by(Approval.approved_at.desc(), Approval.revision_number.desc()).limit(1)
                    .correlate(Parse).scalar_subquery())
        raw = lambda column: cast(column, Text)  # noqa: E731
        q = (select(Parse.id, Parse.protocol_id, Parse.batch_id, Parse.status, Parse.stage, raw(Parse.error),
                    Parse.backend, Parse.model, raw(Parse.options), Parse.notes,
                    Parse.rag_result["y0"].as_string(), Parse.refine_result["y1"].as_string(),
                    raw(Parse.timings), Parse.attempts, Parse.created_at, Parse.started_at, Parse.finished_at,
                    Revision.number, Revision.y1, raw(Revision.program), raw(Revision.validation),
                    raw(Revision.trace), raw(Revision.sentences), Approval.revision_number, Approval.approved_by,
                    Approval.approved_by_key_id, Approval.approved_at)
             .outerjoin(Revision, (Revision.parse_id == Parse.id) & (Revision.number == latest))
             .outerjoin(Approval, Approval.id == approved)
             .where(Parse.id == parse_id))
        if tenant_id is not None:
            q = q.where(Parse.tenant_id == tenant_id)
        return self.session.execute(q).first()

    def add(self, row: Parse | Revision | JobEvent) -> None:
        self.session.add(row)
        self.session.flush()

    def claim(self, parse_id: uuid.UUID, stage: str, token: str, stale_before: datetime) -> Any | None:
        """Atomically take the parse's `stage` if nobody holds it (or its holder went stale).
        Returns the columns a worker needs (UPDATE ... RETURNING: one round trip), or None."""
        now = utcnow()
        res = self.session.execute(
            update(Parse)
            .where(Parse.id == parse_id, Parse.stage == stage, Parse.status.in_(ACTIVE),
                   or_(Parse.claim_token.is_(None), Parse.heartbeat_at < stale_before))
            .values(status=JobStatus.RUNNING.value, claim_token=token, heartbeat_at=now, attempts=Parse.attempts + 1,
                    started_at=func.coalesce(Parse.started_at, now))
            .returning(Parse.backend, Parse.options, Parse.notes, Parse.rag_result, Parse.refine_result,
                       Parse.attempts, Parse.timings, Parse.protocol_id, Parse.created_at, Parse.started_at,
                       Parse.tenant_id)
            .execution_options(synchronize_session=False))
        return res.first()

    def protocol_text(self, protocol_id: uuid.UUID) -> tuple[str, str | None]:
        """(text, callback_url) of a protocol."""
        from protoact.store.protocols.models import Protocol

        row = self.session.execute(select(Protocol.text, Protocol.callback_url).where(Protocol.id == protocol_id)).one()
        return row[0], row[1]

    def update_claimed(self, parse_id: uuid.UUID, token: str, **values: Any) -> bool:
        """Write `values` only while we still hold the claim (a swept, re-claimed stage loses it)."""
        res = self.session.execute(
            update(Parse).where(Parse.id == parse_id, Parse.claim_token == token)
            .values(heartbeat_at=utcnow(), **values).execution_options(synchronize_session=False))
        return res.rowcount == 1

    def refresh(self, row: Parse) -> Parse:
        self.session.refresh(row)
        return row

    def stale_parses(self, stale_before: datetime, limit: int = 500) -> list[Parse]:
        return list(self.session.scalars(
            select(Parse).where(Parse.status.in_(ACTIVE), Parse.heartbeat_at < stale_before)
            .order_by(Parse.heartbeat_at).limit(limit)))

    def touch_if_stale(self, parse_id: uuid.UUID, stale_before: datetime) -> bool:
        """Release a dead worker's claim so the re-enqueued task can take it; false if it moved on."""
        res = self.session.execute(
            update(Parse).where(Parse.id == parse_id, Parse.status.in_(ACTIVE), Parse.heartbeat_at < stale_before)
            .values(claim_token=None, heartbeat_at=utcnow()).execution_options(synchronize_session=False))
        return res.rowcount == 1

    def list_for_batch(self, batch_id: uuid.UUID) -> list[Parse]:
        return list(self.session.scalars(select(Parse).where(Parse.batch_id == batch_id)))

    def count_by_status(self, batch_id: uuid.UUID) -> dict[str, int]:
        rows = self.session.execute(select(Parse.status, func.count()).where(Parse.batch_id == batch_id)
                                    .group_by(Parse.status))
        return {status: n for status, n in rows}

    def list_for_protocol(self, protocol_id: uuid.UUID) -> list[Parse]:
        return list(self.session.scalars(select(Parse).where(Parse.protocol_id == protocol_id)
                                         .order_by(Parse.created_at)))

    def search(self, *, tenant_id: uuid.UUID | None, status: str | None = None, text: str | None = None,
               batch_id: uuid.UUID | None = None, protocol_id: uuid.UUID | None = None, limit: int = 50,
               offset: int = 0) -> tuple[list[Parse], int]:
        """Newest first; `text` matches the protocol's title or external id (case-insensitive)."""
        from protoact.store.protocols.models import Protocol

        q = select(Parse).join(Protocol, Protocol.id == Parse.protocol_id)
        if tenant_id is not None:
            q = q.where(Parse.tenant_id == tenant_id)
        if status:
            q = q.where(Parse.status == status)
        if batch_id is not None:
            q = q.where(Parse.batch_id == batch_id)
        if protocol_id is not None:
            q = q.where(Parse.protocol_id == protocol_id)
        if text:
            needle = text.lower()
            q = q.where(or_(func.lower(Protocol.title).contains(needle, autoescape=True),
                            func.lower(Protocol.external_id).contains(needle, autoescape=True)))
        total = self.session.scalar(select(func.count()).select_from(q.subquery())) or 0
        rows = self.session.scalars(q.order_by(Parse.created_at.desc(), Parse.id).limit(limit).offset(offset))
        return list(rows), total

    # -- revisions -----------------------------------------------------------------------------
    def get_revision(self, revision_id: uuid.UUID) -> Revision | None:
        return self.session.get(Revision, revision_id)

    def revisions(self, parse_id: uuid.UUID) -> list[Revision]:
        return list(self.session.scalars(select(Revision).where(Revision.parse_id == parse_id)
                                         .order_by(Revision.number)))

    def revision_by_number(self, parse_id: uuid.UUID, number: int) -> Revision | None:
        return self.session.scalars(select(Revision).where(Revision.parse_id == parse_id,
                                                           Revision.number == number)).first()

    def latest_succeeded(self, parse_id: uuid.UUID, before_number: int | None = None) -> Revision | None:
        q = select(Revision).where(Revision.parse_id == parse_id, Revision.status == JobStatus.SUCCEEDED.value)
        if before_number is not None:
            q = q.where(Revision.number < before_number)
        return self.session.scalars(q.order_by(Revision.number.desc()).limit(1)).first()

    def latest_succeeded_many(self, parse_ids: list[uuid.UUID]) -> dict[uuid.UUID, Revision]:
        if not parse_ids:
            return {}
        sub = (select(Revision.parse_id, func.max(Revision.number).label("n"))
               .where(Revision.parse_id.in_(parse_ids), Revision.status == JobStatus.SUCCEEDED.value)
               .group_by(Revision.parse_id).subquery())
        q = select(Revision).join(sub, (Revision.parse_id == sub.c.parse_id) & (Revision.number == sub.c.n))
        return {r.parse_id: r for r in self.session.scalars(q)}

    def next_revision_number(self, parse_id: uuid.UUID) -> int:
        return (self.session.scalar(select(func.max(Revision.number)).where(Revision.parse_id == parse_id)) or 0) + 1

    def claim_revision(self, revision_id: uuid.UUID, stage: str, token: str, stale_before: datetime) -> bool:
        res = self.session.execute(
            update(Revision)
            .where(Revision.id == revision_id, Revision.stage == stage, Revision.status.in_(ACTIVE),
                   or_(Revision.claim_token.is_(None), Revision.heartbeat_at < stale_before))
            .values(status=JobStatus.RUNNING.value, claim_token=token, heartbeat_at=utcnow())
            .execution_options(synchronize_session=False))
        return res.rowcount == 1

    def update_claimed_revision(self, revision_id: uuid.UUID, token: str, **values: Any) -> bool:
        res = self.session.execute(
            update(Revision).where(Revision.id == revision_id, Revision.claim_token == token)
            .values(heartbeat_at=utcnow(), **values).execution_options(synchronize_session=False))
        return res.rowcount == 1

    def stale_revisions(self, stale_before: datetime, limit: int = 500) -> list[Revision]:
        return list(self.session.scalars(
            select(Revision).where(Revision.status.in_(ACTIVE), Revision.heartbeat_at < stale_before)
            .order_by(Revision.heartbeat_at).limit(limit)))

    def touch_revision_if_stale(self, revision_id: uuid.UUID, stale_before: datetime) -> bool:
        res = self.session.execute(
            update(Revision).where(Revision.id == revision_id, Revision.status.in_(ACTIVE),
                                   Revision.heartbeat_at < stale_before)
            .values(claim_token=None, heartbeat_at=utcnow()).execution_options(synchronize_session=False))
        return res.rowcount == 1

    # -- approvals -----------------------------------------------------------------------------
    def approval_of(self, revision_id: uuid.UUID) -> Approval | None:
        return self.session.scalars(select(Approval).where(Approval.revision_id == revision_id)).first()

    def approvals(self, parse_id: uuid.UUID) -> list[Approval]:
        return list(self.session.scalars(select(Approval).where(Approval.parse_id == parse_id)
                                         .order_by(Approval.approved_at, Approval.revision_number)))

    def latest_approval(self, parse_id: uuid.UUID) -> Approval | None:
        return self.session.scalars(select(Approval).where(Approval.parse_id == parse_id)
                                    .order_by(Approval.approved_at.desc(), Approval.revision_number.desc())
                                    .limit(1)).first()

    def latest_approvals(self, parse_ids: list[uuid.UUID]) -> dict[uuid.UUID, Approval]:
        out: dict[uuid.UUID, Approval] = {}
        if parse_ids:
            for a in self.session.scalars(select(Approval).where(Approval.parse_id.in_(parse_ids))
                                          .order_by(Approval.approved_at)):
                out[a.parse_id] = a
        return out

    # -- events --------------------------------------------------------------------------------
    def event(self, parse_id: uuid.UUID, kind: str, *, stage: str | None = None,
              revision_id: uuid.UUID | None = None, detail: dict[str, Any] | None = None) -> None:
        self.session.add(JobEvent(parse_id=parse_id, kind=kind, stage=stage, revision_id=revision_id, detail=detail))

    def events(self, parse_id: uuid.UUID) -> list[JobEvent]:
        return list(self.session.scalars(select(JobEvent).where(JobEvent.parse_id == parse_id).order_by(JobEvent.id)))

    def count_events(self, kind: str, parse_ids: list[uuid.UUID] | None = None) -> dict[uuid.UUID, int]:
        q = select(JobEvent.parse_id, func.count()).where(JobEvent.kind == kind)
        if parse_ids is not None:
            q = q.where(JobEvent.parse_id.in_(parse_ids))
        return {pid: n for pid, n in self.session.execute(q.group_by(JobEvent.parse_id))}
