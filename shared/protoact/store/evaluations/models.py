from __future__ import annotations

import uuid
from datetime import datetime
from typing import Any

from sqlalchemy import ForeignKey, Integer
from sqlalchemy.orm import Mapped, mapped_column

from protoact.store.db import Base, IdMixin, utcnow


class Evaluation(IdMixin, Base):
    __tablename__ = "evaluations"

    tenant_id: Mapped[uuid.UUID] = mapped_column(ForeignKey("tenants.id", ondelete="CASCADE"), index=True)
    parse_id: Mapped[uuid.UUID] = mapped_column(ForeignKey("parses.id", ondelete="CASCADE"), index=True)
    revision_number: Mapped[int] = mapped_column(Integer)
    ground_truth: Mapped[dict[str, Any]]
    summary: Mapped[dict[str, Any]]
    details: Mapped[dict[str, Any]]
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
