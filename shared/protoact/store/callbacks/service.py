"""Signed POSTs (Standard Webhooks) to a protocol's callback URL when one of its parses or revisions
finishes. The row is written in the same transaction as the state change (outbox); the worker
delivers it."""

from __future__ import annotations

import uuid
from typing import Any

from sqlalchemy.orm import Session

from protoact.store import outbox, tasknames
from protoact.store.callbacks.models import CallbackDelivery
from protoact.store.callbacks.repository import CallbackRepository
from protoact.store.db import utcnow
from protoact.store.protocols.models import Protocol


class CallbackService:
    def __init__(self, session: Session):
        self.session = session
        self.repo = CallbackRepository(session)

    def schedule(self, protocol: Protocol, event: str, payload: dict[str, Any]) -> CallbackDelivery | None:
        if not protocol.callback_url:
            return None
        row = CallbackDelivery(protocol_id=protocol.id, url=protocol.callback_url, event=event,
                               payload={"event": event, **payload})
        self.repo.add(row)
        row.payload = {**row.payload, "delivery_id": str(row.id)}
        outbox.enqueue(self.session, tasknames.CALLBACK_DELIVER, delivery_id=row.id)
        return row

    def load_pending(self, delivery_id: str | uuid.UUID) -> CallbackDelivery | None:
        row = self.repo.get_for_update(uuid.UUID(str(delivery_id)))
        return row if row is not None and row.status == "pending" else None

    def record_attempt(self, row: CallbackDelivery, *, ok: bool, status_code: int | None, error: str | None,
                       max_attempts: int) -> bool:
        """Returns True when another attempt should follow."""
        row.attempts += 1
        row.last_status_code = status_code
        row.last_error = error
        if ok:
            row.status = "delivered"
            row.delivered_at = utcnow()
        elif row.attempts >= max_attempts:
            row.status = "failed"
        self.session.flush()
        return row.status == "pending"

    def resend_stale(self, before: Any) -> int:
        rows = self.repo.stale_pending(before)
        for row in rows:
            row.updated_at = utcnow()
            outbox.enqueue(self.session, tasknames.CALLBACK_DELIVER, delivery_id=row.id)
        self.session.flush()
        return len(rows)

    def for_protocol(self, protocol_id: uuid.UUID) -> list[CallbackDelivery]:
        return self.repo.for_protocol(protocol_id)
