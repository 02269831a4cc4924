from __future__ import annotations

import uuid
from datetime import datetime
from typing import Any

from sqlalchemy import ForeignKey, Integer, String
from sqlalchemy.orm import Mapped, mapped_column

from protoact.store.db import Base, IdMixin, utcnow


class SimEvaluation(IdMixin, Base):
    """A policy evaluation handed to sim_runner; the row mirrors the remote job's state."""

    __tablename__ = "sim_evaluations"

    tenant_id: Mapped[uuid.UUID] = mapped_column(ForeignKey("tenants.id", ondelete="CASCADE"), index=True)
    policy_server_url: Mapped[str] = mapped_column(String(2000))
    tasks: Mapped[list[Any]]
    episodes: Mapped[int] = mapped_column(Integer)
    seed: Mapped[int] = mapped_column(Integer)
    status: Mapped[str] = mapped_column(String(20), default="queued")
    remote_id: Mapped[str | None] = mapped_column(String(200))
    progress: Mapped[dict[str, Any] | None]
    table: Mapped[dict[str, Any] | None] = mapped_column("result_table")
    error: Mapped[dict[str, Any] | None]
    # Episode videos recorded by sim_runner (file names under its job; the API streams them)
    videos: Mapped[list[Any] | None]
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
    updated_at: Mapped[datetime] = mapped_column(default=utcnow, onupdate=utcnow)
    finished_at: Mapped[datetime | None]
