from __future__ import annotations

import uuid

from sqlalchemy import select
from sqlalchemy.orm import Session

from protoact.store.auth.models import ApiKey, Integration, Tenant


class AuthRepository:
    def __init__(self, session: Session):
        self.session = session

    def add(self, row: ApiKey | Integration | Tenant) -> None:
        self.session.add(row)
        self.session.flush()

    def get_tenant(self, tenant_id: uuid.UUID) -> Tenant | None:
        return self.session.get(Tenant, tenant_id)

    def tenant_by_name(self, name: str) -> Tenant | None:
        return self.session.scalars(select(Tenant).where(Tenant.name == name)).first()

    def key_by_hash(self, key_hash: str) -> ApiKey | None:
        return self.session.scalars(select(ApiKey).where(ApiKey.key_hash == key_hash)).first()

    def get_key(self, key_id: uuid.UUID) -> ApiKey | None:
        return self.session.get(ApiKey, key_id)

    def list_keys(self, tenant_id: uuid.UUID) -> list[ApiKey]:
        return list(self.session.scalars(select(ApiKey).where(ApiKey.tenant_id == tenant_id)
                                         .order_by(ApiKey.created_at)))

    def count_active_admin_keys(self, tenant_id: uuid.UUID) -> int:
        keys = self.session.scalars(select(ApiKey).where(ApiKey.tenant_id == tenant_id, ApiKey.revoked_at.is_(None)))
        return sum(1 for k in keys if "admin" in (k.scopes or []))

    def get_integration(self, integration_id: uuid.UUID) -> Integration | None:
        return self.session.get(Integration, integration_id)

    def integration_by_name(self, tenant_id: uuid.UUID, name: str) -> Integration | None:
        return self.session.scalars(select(Integration).where(Integration.tenant_id == tenant_id,
                                                              Integration.name == name)).first()

    def list_integrations(self, tenant_id: uuid.UUID) -> list[Integration]:
        return list(self.session.scalars(select(Integration).where(Integration.tenant_id == tenant_id)
                                         .order_by(Integration.created_at)))
