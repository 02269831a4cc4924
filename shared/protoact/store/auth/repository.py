from __future__ import annotations

import uuid

from sqlalchemy import select
from sqlalchemy.orm import Session

from protoact.store.auth.models import ApiKey, Integration


class AuthRepository:
    def __init__(self, session: Session):
        self.session = session

    def add(self, row: ApiKey | Integration) -> None:
        self.session.add(row)
        self.session.flush()

    def key_by_hash(self, key_hash: str) -> ApiKey | None:
        return self.session.scalars(select(ApiKey).where(ApiKey.key_hash == key_hash)).first()

    def get_key(self, key_id: uuid.UUID) -> ApiKey | None:
        return self.session.get(ApiKey, key_id)

    def list_keys(self) -> list[ApiKey]:
        return list(self.session.scalars(select(ApiKey).order_by(ApiKey.created_at)))

    def integration_by_name(self, name: str) -> Integration | None:
        return self.session.scalars(select(Integration).where(Integration.name == name)).first()

    def list_integrations(self) -> list[Integration]:
        return list(self.session.scalars(select(Integration).order_by(Integration.created_at)))
