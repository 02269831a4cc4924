"""Reviewer webhooks: verify (integration, timestamp, HMAC) before anything is read or stored; a
repeated delivery id is acknowledged with the revision it produced the first time."""

from __future__ import annotations

from dataclasses import dataclass

from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from protoact.errors import InputError, Unauthorized
from protoact.store.auth.models import Integration
from protoact.store.auth.repository import AuthRepository
from protoact.store.auth.service import verify_signature
from protoact.store.parses.models import Revision
from protoact.store.parses.service import ParseService
from protoact.store.webhooks.models import WebhookDelivery
from protoact.store.webhooks.repository import WebhookRepository


@dataclass
class Accepted:
    delivery: WebhookDelivery
    revision: Revision | None
    duplicate: bool


class WebhookService:
    def __init__(self, session: Session, *, tolerance_s: float, stale_after_s: float = 180.0):
        self.session = session
        self.repo = WebhookRepository(session)
        self.auth = AuthRepository(session)
        self.tolerance_s = tolerance_s
        self.parses = ParseService(session, stale_after_s=stale_after_s)

    def verify(self, integration_name: str | None, timestamp: str | None, signature: str | None,
               body: bytes) -> Integration:
        if not integration_name:
            raise Unauthorized("missing X-ProtoAct-Integration header")
        integration = self.auth.integration_by_name(integration_name)
        if integration is None or integration.revoked_at is not None:
            raise Unauthorized(f"unknown integration {integration_name!r}")
        verify_signature(integration.secret, timestamp, signature, body, tolerance_s=self.tolerance_s)
        return integration

    def accept_review_notes(self, integration: Integration, delivery_id: str | None, *, parse_id: str,
                            notes: str, author: str | None) -> Accepted:
        if not delivery_id or not delivery_id.strip():
            raise InputError("missing X-ProtoAct-Delivery header (a unique id per delivery)")
        existing = self.repo.find(integration.id, delivery_id)
        if existing is not None:
            return self._duplicate(existing)
        parse = self.parses.get(parse_id)
        try:
            with self.session.begin_nested():
                delivery = WebhookDelivery(integration_id=integration.id, delivery_id=delivery_id, parse_id=parse.id)
                self.repo.add(delivery)
                rev = self.parses.add_review_notes(parse, notes=notes, author=author or integration.name)
                delivery.revision_id = rev.id
                self.session.flush()
        except IntegrityError:  # the same delivery raced in on another connection
            from protoact.store import outbox

            outbox.discard(self.session)
            existing = self.repo.find(integration.id, delivery_id)
            if existing is None:
                raise
            return self._duplicate(existing)
        return Accepted(delivery, rev, duplicate=False)

    def _duplicate(self, delivery: WebhookDelivery) -> Accepted:
        rev = self.session.get(Revision, delivery.revision_id) if delivery.revision_id else None
        return Accepted(delivery, rev, duplicate=True)
