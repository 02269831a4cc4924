from __future__ import annotations

import uuid
from datetime import datetime

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from protoact.store.protocols.models import Protocol


class ProtocolRepository:
    """Every read is scoped to a tenant when one is given (None: internal callers, the worker)."""

    def __init__(self, session: Session, tenant_id: uuid.UUID | None = None):
        self.session = session
        self.tenant_id = tenant_id

    def _scoped(self, q):
        return q if self.tenant_id is None else q.where(Protocol.tenant_id == self.tenant_id)

    def get(self, protocol_id: uuid.UUID) -> Protocol | None:
        row = self.session.get(Protocol, protocol_id)
        return row if row is not None and (self.tenant_id is None or row.tenant_id == self.tenant_id) else None

    def by_identity(self, tenant_id: uuid.UUID, external_id: str, text_sha256: str) -> Protocol | None:
        return self.session.scalars(select(Protocol).where(Protocol.tenant_id == tenant_id,
                                                           Protocol.external_id == external_id,
                                                           Protocol.text_sha256 == text_sha256)).first()

    def add(self, row: Protocol) -> None:
        self.session.add(row)
        self.session.flush()

    def insert_if_absent(self, values: dict) -> uuid.UUID | None:
        """INSERT ... ON CONFLICT (tenant_id, external_id, text_sha256) DO NOTHING RETURNING id: one
        round trip; None when that identity exists already."""
        dialect = self.session.get_bind().dialect.name
        if dialect == "postgresql":
            from sqlalchemy.dialects.postgresql import insert
        elif dialect == "sqlite":
            from sqlalchemy.dialects.sqlite import insert
        else:  # pragma: no cover - other databases take the portable path in the service
            raise NotImplementedError(dialect)
        stmt = (insert(Protocol).values(**values)
                .on_conflict_do_nothing(index_elements=["tenant_id", "external_id", "text_sha256"])
                .returning(Protocol.id))
        return self.session.execute(stmt).scalar()

    def list(self, *, external_id: str | None = None, title_contains: str | None = None,
             created_after: datetime | None = None, created_before: datetime | None = None,
             limit: int = 50, offset: int = 0) -> tuple[list[Protocol], int]:
        q = self._scoped(select(Protocol))
        if external_id is not None:
            q = q.where(Protocol.external_id == external_id)
        if title_contains:
            q = q.where(func.lower(Protocol.title).contains(title_contains.lower(), autoescape=True))
        if created_after is not None:
            q = q.where(Protocol.created_at >= created_after)
        if created_before is not None:
            q = q.where(Protocol.created_at < created_before)
        total = self.session.scalar(select(func.count()).select_from(q.subquery())) or 0
        rows = self.session.scalars(q.order_by(Protocol.created_at.desc(), Protocol.id).limit(limit).offset(offset))
        return list(rows), total
