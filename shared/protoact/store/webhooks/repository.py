from __future__ import annotations

import uuid

from sqlalchemy import select
from sqlalchemy.orm import Session

from protoact.store.webhooks.models import WebhookDelivery


class WebhookRepository:
    def __init__(self, session: Session):
        self.session = session

    def add(self, row: WebhookDelivery) -> None:
        self.session.add(row)
        self.session.flush()

    def find(self, integration_id: uuid.UUID, delivery_id: str) -> WebhookDelivery | None:
        return self.session.scalars(select(WebhookDelivery).where(WebhookDelivery.integration_id == integration_id,
                                                                  WebhookDelivery.delivery_id == delivery_id)).first()
