from __future__ import annotations

import uuid

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from protoact.store.batches.models import Batch


class BatchRepository:
    def __init__(self, session: Session):
        self.session = session

    def add(self, row: Batch) -> None:
        self.session.add(row)
        self.session.flush()

    def get(self, batch_id: uuid.UUID) -> Batch | None:
        return self.session.get(Batch, batch_id)

    def list(self, *, tenant_id: uuid.UUID | None, limit: int = 50, offset: int = 0) -> tuple[list[Batch], int]:
        q = select(Batch) if tenant_id is None else select(Batch).where(Batch.tenant_id == tenant_id)
        total = self.session.scalar(select(func.count()).select_from(q.subquery())) or 0
        rows = self.session.scalars(q.order_by(Batch.created_at.desc(), Batch.id).limit(limit).offset(offset))
        return list(rows), total
