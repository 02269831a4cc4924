from __future__ import annotations

import uuid
from datetime import datetime

from sqlalchemy import select
from sqlalchemy.orm import Session

from protoact.store.callbacks.models import CallbackDelivery


class CallbackRepository:
    def __init__(self, session: Session):
        self.session = session

    def add(self, row: CallbackDelivery) -> None:
        self.session.add(row)
        self.session.flush()

    def get(self, delivery_id: uuid.UUID) -> CallbackDelivery | None:
        return self.session.get(CallbackDelivery, delivery_id)

    def get_for_update(self, delivery_id: uuid.UUID) -> CallbackDelivery | None:
        return self.session.scalars(select(CallbackDelivery).where(CallbackDelivery.id == delivery_id)
                                    .with_for_update()).first()

    def for_protocol(self, protocol_id: uuid.UUID) -> list[CallbackDelivery]:
        return list(self.session.scalars(select(CallbackDelivery).where(CallbackDelivery.protocol_id == protocol_id)
                                         .order_by(CallbackDelivery.created_at)))

    def stale_pending(self, before: datetime, limit: int = 500) -> list[CallbackDelivery]:
        return list(self.session.scalars(select(CallbackDelivery).where(CallbackDelivery.status == "pending",
                                                                        CallbackDelivery.updated_at < before)
                                         .limit(limit)))
