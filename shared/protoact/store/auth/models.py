from __future__ import annotations

import uuid
from datetime import datetime
from typing import Any

from sqlalchemy import ForeignKey, String, UniqueConstraint
from sqlalchemy.orm import Mapped, mapped_column

from protoact.store.db import Base, IdMixin, utcnow

SCOPES = ("lims", "reviewer", "admin")
# The tenant that rows written before tenancy existed belong to (migration 0002), and the one the
# bootstrap admin key and the operator CLI use unless told otherwise.
DEFAULT_TENANT_ID = uuid.UUID("00000000-0000-4000-8000-000000000001")
DEFAULT_TENANT_NAME = "default"


class Tenant(IdMixin, Base):
    """An organisation. Every API key, integration, protocol, parse, batch, evaluation and
    knowledge-base entry belongs to exactly one; nothing of one tenant is visible to another."""

    __tablename__ = "tenants"

    name: Mapped[str] = mapped_column(String(200), unique=True)
    created_at: Mapped[datetime] = mapped_column(default=utcnow)


class ApiKey(IdMixin, Base):
    """An API key. Only the SHA-256 of the key is stored; the key itself is shown once."""

    __tablename__ = "api_keys"

    tenant_id: Mapped[uuid.UUID] = mapped_column(ForeignKey("tenants.id", ondelete="CASCADE"), index=True)
    name: Mapped[str] = mapped_column(String(200))
    prefix: Mapped[str] = mapped_column(String(16))
    key_hash: Mapped[str] = mapped_column(String(64), unique=True)
    scopes: Mapped[list[Any]]
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
    revoked_at: Mapped[datetime | None]


class Integration(IdMixin, Base):
    """A reviewer tool that sends signed webhooks (Standard Webhooks). HMAC needs the secret itself
    at verification time, so it is stored as given (keep the database private); it is shown once on
    creation. After a rotation the previous secret stays valid until `previous_expires_at`."""

    __tablename__ = "integrations"
    __table_args__ = (UniqueConstraint("tenant_id", "name"),)

    tenant_id: Mapped[uuid.UUID] = mapped_column(ForeignKey("tenants.id", ondelete="CASCADE"), index=True)
    name: Mapped[str] = mapped_column(String(200))
    secret: Mapped[str] = mapped_column(String(200))
    previous_secret: Mapped[str | None] = mapped_column(String(200))
    previous_expires_at: Mapped[datetime | None]
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
    revoked_at: Mapped[datetime | None]
