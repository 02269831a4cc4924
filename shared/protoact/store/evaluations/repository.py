from __future__ import annotations

import uuid

from sqlalchemy import select
from sqlalchemy.orm import Session

from protoact.store.evaluations.models import Evaluation


class EvaluationRepository:
    def __init__(self, session: Session):
        self.session = session

    def add(self, row: Evaluation) -> None:
        self.session.add(row)
        self.session.flush()

    def get(self, evaluation_id: uuid.UUID) -> Evaluation | None:
        return self.session.get(Evaluation, evaluation_id)

    def for_parse(self, parse_id: uuid.UUID) -> list[Evaluation]:
        return list(self.session.scalars(select(Evaluation).where(Evaluation.parse_id == parse_id)
                                         .order_by(Evaluation.created_at)))
