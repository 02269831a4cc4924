from __future__ import annotations

import uuid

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
