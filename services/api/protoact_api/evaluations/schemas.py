from __future__ import annotations

import uuid
from datetime import datetime
from typing import Any

from pydantic import BaseModel, Field

from protoact_api.body import Body


class EvaluationCreate(Body):
    parse_id: str
    ground_truth: dict[str, Any] = Field(description="The ground-truth action program ({stages: [...]})")
    revision: int | None = Field(default=None, ge=1, le=2**31 - 1, description="Default: the parse's current revision")


class EvaluationOut(BaseModel):
    id: uuid.UUID
    parse_id: uuid.UUID
    revision: int
    metrics: dict[str, Any] = Field(description="Flat summary: action_f1, monitor_f1, action_param_f1, "
                                                "monitor_param_f1, action_bleu, monitor_bleu, ldn (+ SciBERT)")
    details: dict[str, Any]
    created_at: datetime

    @classmethod
    def of(cls, row: Any) -> EvaluationOut:
        return cls(id=row.id, parse_id=row.parse_id, revision=row.revision_number, metrics=row.summary,
                   details=row.details, created_at=row.created_at)
