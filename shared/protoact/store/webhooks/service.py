"""Reviewer webhooks (Standard Webhooks): the headers and the timestamp window are checked first,
then the integration's secrets (current and, during a rotation, previous) before anything is read
or stored. The signature covers `id.timestamp.body`, and (integration, webhook-id) is unique, so a
replayed request is acknowledged with the revision it produced the first time, never run again."""

from __future__ import annotations

import uuid
from collections.abc import Mapping
from dataclasses import dataclass

from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from protoact.errors import Unauthorized
from protoact.store.auth.models import Integration
from protoact.store.auth.repository import AuthRepository
from protoact.store.db import utcnow
from protoact.store.parses.models import Revision
from protoact.store.parses.service import ParseService
from protoact.store.webhooks.models import WebhookDelivery
from protoact.store.webhooks.repository import WebhookRepository
from protoact.store.webhooks.signing import verify_headers, verify_signature

REFUSED = "webhook signature verification failed"


@dataclass
class Accepted:
    delivery: WebhookDelivery
    revision: Revision | None
    duplicate: bool


class WebhookService:
    def __init__(self, session: Session, *, tolerance_s: float, stale_after_s: float = 20.0):
        self.session = session
        self.repo = WebhookRepository(session)
        self.auth = AuthRepository(session)
        self.tolerance_s = tolerance_s
        self.stale_after_s = stale_after_s

    def verify(self, integration_id: str, headers: Mapping[str, str], body: bytes) -> tuple[Integration, str]:
        """The integration that signed the request, and the message id. Unknown, revoked and wrongly
        signed all answer the same."""
        msg_id, _ = verify_headers(headers, tolerance_s=self.tolerance_s)
        try:
            integration = self.auth.get_integration(uuid.UUID(integration_id))
        except ValueError:
            integration = None
        if integration is None or integration.revoked_at is not None:
            raise Unauthorized(REFUSED)
        secrets = [integration.secret]
        if integration.previous_secret and integration.previous_expires_at and integration.previous_expires_at > utcnow():
            secrets.append(integration.previous_secret)
        verify_signature(secrets, headers, body, tolerance_s=self.tolerance_s)
        return integration, msg_id

    def accept_review_notes(self, integration: Integration, delivery_id: str, *, parse_id: str,
                            notes: str, author: str | None) -> Accepted:
        existing = self.repo.find(integration.id, delivery_id)
        if existing is not None:
            return self._duplicate(existing)
        parses = ParseService(self.session, stale_after_s=self.stale_after_s, tenant_id=integration.tenant_id)
        parse = parses.get(parse_id)
        try:
            with self.session.begin_nested():
                delivery = WebhookDelivery(integration_id=integration.id, delivery_id=delivery_id, parse_id=parse.id)
                self.repo.add(delivery)
                rev = parses.add_review_notes(parse, notes=notes, author=author or integration.name)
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
