from __future__ import annotations

import uuid
from datetime import datetime

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from protoact.store.sim.models import SimEvaluation


class SimRepository:
    def __init__(self, session: Session):
        self.session = session

    def add(self, row: SimEvaluation) -> None:
        self.session.add(row)
        self.session.flush()

    def get(self, sim_id: uuid.UUID) -> SimEvaluation | None:
        return self.session.get(SimEvaluation, sim_id)

    def stale_active(self, before: datetime, limit: int = 200) -> list[SimEvaluation]:
        return list(self.session.scalars(select(SimEvaluation).where(SimEvaluation.status.in_(("queued", "running")),
                                                                     SimEvaluation.updated_at < before).limit(limit)))

    def list(self, *, tenant_id: uuid.UUID | None, limit: int = 50, offset: int = 0) -> tuple[list[SimEvaluation], int]:
        q = select(SimEvaluation)
        if tenant_id is not None:
            q = q.where(SimEvaluation.tenant_id == tenant_id)
        total = self.session.scalar(select(func.count()).select_from(q.subquery())) or 0
        rows = self.session.scalars(q.order_by(SimEvaluation.created_at.desc(), SimEvaluation.id)
                                    .limit(limit).offset(offset))
        return list(rows), total
