from __future__ import annotations

import uuid
from datetime import datetime
from typing import Any

from sqlalchemy import ForeignKey, Integer, String
from sqlalchemy.orm import Mapped, mapped_column

from protoact.store.db import Base, IdMixin, utcnow


class Batch(IdMixin, Base):
    __tablename__ = "batches"

    tenant_id: Mapped[uuid.UUID] = mapped_column(ForeignKey("tenants.id", ondelete="CASCADE"), index=True)
    name: Mapped[str | None] = mapped_column(String(200))
    backend: Mapped[str] = mapped_column(String(50))
    options: Mapped[dict[str, Any]]
    item_count: Mapped[int] = mapped_column(Integer)
    # Items refused at submission (index, problem); the others run regardless.
    rejected: Mapped[list[Any]] = mapped_column(default=list)
    # index -> parse id, in submission order
    items: Mapped[list[Any]] = mapped_column(default=list)
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
    created_by: Mapped[uuid.UUID | None]
