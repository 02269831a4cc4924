from __future__ import annotations

import uuid
from datetime import datetime

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from protoact.store.protocols.models import Protocol


class ProtocolRepository:
    def __init__(self, session: Session):
        self.session = session

    def get(self, protocol_id: uuid.UUID) -> Protocol | None:
        return self.session.get(Protocol, protocol_id)

    def get_many(self, ids: list[uuid.UUID]) -> dict[uuid.UUID, Protocol]:
        if not ids:
            return {}
        return {p.id: p for p in self.session.scalars(select(Protocol).where(Protocol.id.in_(ids)))}

    def by_identity(self, external_id: str, text_sha256: str) -> Protocol | None:
        return self.session.scalars(select(Protocol).where(Protocol.external_id == external_id,
                                                           Protocol.text_sha256 == text_sha256)).first()

    def add(self, row: Protocol) -> None:
        self.session.add(row)
        self.session.flush()

    def insert_if_absent(self, values: dict) -> uuid.UUID | None:
        """INSERT ... ON CONFLICT (external_id, text_sha256) DO NOTHING RETURNING id: one round trip;
        None when that identity exists already."""
        dialect = self.session.get_bind().dialect.name
        if dialect == "postgresql":
            from sqlalchemy.dialects.postgresql import insert
        elif dialect == "sqlite":
            from sqlalchemy.dialects.sqlite import insert
        else:  # pragma: no cover - other databases take the portable path in the service
            raise NotImplementedError(dialect)
        stmt = (insert(Protocol).values(**values)
                .on_conflict_do_nothing(index_elements=["external_id", "text_sha256"]).returning(Protocol.id))
        return self.session.execute(stmt).scalar()

    def list(self, *, external_id: str | None = None, title_contains: str | None = None,
             created_after: datetime | None = None, created_before: datetime | None = None,
             limit: int = 50, offset: int = 0) -> tuple[list[Protocol], int]:
        q = select(Protocol)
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
