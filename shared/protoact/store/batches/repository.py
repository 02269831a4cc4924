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

    def list(self, *, limit: int = 50, offset: int = 0) -> tuple[list[Batch], int]:
        total = self.session.scalar(select(func.count()).select_from(Batch)) or 0
        rows = self.session.scalars(select(Batch).order_by(Batch.created_at.desc(), Batch.id).limit(limit).offset(offset))
        return list(rows), total
