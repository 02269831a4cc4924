"""Tenants, API keys (hashed at rest, with scopes, owned by a tenant) and reviewer integrations
(Standard Webhooks secrets, owned by a tenant)."""

from __future__ import annotations

import base64
import hashlib
import secrets
import uuid
from dataclasses import dataclass
from datetime import timedelta

from sqlalchemy.orm import Session

from protoact.errors import Conflict, Forbidden, InputError, NotFound, Unauthorized
from protoact.store.auth.models import DEFAULT_TENANT_ID, SCOPES, ApiKey, Integration, Tenant
from protoact.store.auth.repository import AuthRepository
from protoact.store.db import utcnow
from protoact.store.ids import parse_id

KEY_PREFIX = "pak_"


def hash_key(key: str) -> str:
    # Keys are 256-bit random tokens, so a plain SHA-256 is enough (no password stretching needed).
    # surrogatepass: a header can carry any text; it must hash (and fail to match), not raise.
    return hashlib.sha256(key.encode("utf-8", "surrogatepass")).hexdigest()


def new_webhook_secret() -> str:
    """A Standard Webhooks secret: `whsec_` + base64 of 32 random bytes."""
    return "whsec_" + base64.b64encode(secrets.token_bytes(32)).decode("ascii")


@dataclass(frozen=True)
class Principal:
    key_id: str
    name: str
    scopes: frozenset[str]
    tenant_id: uuid.UUID

    def require(self, *any_of: str) -> None:
        if "admin" in self.scopes or not any_of or self.scopes.intersection(any_of):
            return
        raise Forbidden(f"this API key lacks the scope {' or '.join(any_of)!s} (it has: {', '.join(sorted(self.scopes))})")


class AuthService:
    def __init__(self, session: Session):
        self.session = session
        self.repo = AuthRepository(session)

    # -- tenants -------------------------------------------------------------------------------
    def create_tenant(self, name: str) -> Tenant:
        if self.repo.tenant_by_name(name) is not None:
            raise Conflict(f"a tenant named {name!r} exists already")
        row = Tenant(name=name)
        self.repo.add(row)
        return row

    def tenant(self, name_or_id: str | uuid.UUID) -> Tenant:
        row = self.repo.tenant_by_name(str(name_or_id))
        if row is None:
            try:
                row = self.repo.get_tenant(parse_id(name_or_id, "tenant"))
            except NotFound:
                row = None
        if row is None:
            raise NotFound(f"no tenant {str(name_or_id)!r}")
        return row

    def ensure_default_tenant(self) -> Tenant:
        row = self.repo.get_tenant(DEFAULT_TENANT_ID)
        if row is None:
            row = Tenant(id=DEFAULT_TENANT_ID, name="default")
            self.repo.add(row)
        return row

    # -- API keys ------------------------------------------------------------------------------
    def create_api_key(self, name: str, scopes: list[str], *, tenant_id: uuid.UUID = DEFAULT_TENANT_ID,
                       key: str | None = None) -> tuple[ApiKey, str]:
        unknown = sorted(set(scopes) - set(SCOPES))
        if unknown or not scopes:
            raise InputError(f"scopes must be a non-empty subset of {', '.join(SCOPES)}; unknown: {unknown}",
                             details=[{"pointer": "/scopes", "message": "unknown or empty scopes"}])
        key = key or KEY_PREFIX + secrets.token_urlsafe(32)
        row = ApiKey(tenant_id=tenant_id, name=name, prefix=key[: len(KEY_PREFIX) + 6], key_hash=hash_key(key),
                     scopes=sorted(set(scopes)))
        self.repo.add(row)
        return row, key

    def authenticate(self, key: str | None) -> Principal:
        if not key:
            raise Unauthorized("missing API key: send `Authorization: Bearer <key>` or `X-API-Key: <key>`")
        return self._principal(self.repo.key_by_hash(hash_key(key.strip())))

    def principal_for_key_id(self, key_id: uuid.UUID) -> Principal:
        """The principal of a stored key (a reviewer web session holds the key's id, not the key)."""
        return self._principal(self.repo.get_key(key_id))

    @staticmethod
    def _principal(row: ApiKey | None) -> Principal:
        if row is None or row.revoked_at is not None:
            raise Unauthorized("invalid or revoked API key")
        return Principal(key_id=str(row.id), name=row.name, scopes=frozenset(row.scopes), tenant_id=row.tenant_id)

    def get_api_key(self, tenant_id: uuid.UUID, key_id: str) -> ApiKey:
        row = self.repo.get_key(parse_id(key_id, "API key"))
        if row is None or row.tenant_id != tenant_id:
            raise NotFound(f"no API key {key_id!r}")
        return row

    def revoke_api_key(self, row: ApiKey) -> ApiKey:
        if row.revoked_at is None:
            if "admin" in row.scopes and self.repo.count_active_admin_keys(row.tenant_id) <= 1:
                raise Conflict("this is the tenant's last active admin key; create another admin key first")
            row.revoked_at = utcnow()
            self.repo.session.flush()
        return row

    def list_api_keys(self, tenant_id: uuid.UUID) -> list[ApiKey]:
        return self.repo.list_keys(tenant_id)

    # -- integrations --------------------------------------------------------------------------
    def create_integration(self, name: str, *, tenant_id: uuid.UUID = DEFAULT_TENANT_ID) -> tuple[Integration, str]:
        if self.repo.integration_by_name(tenant_id, name) is not None:
            raise Conflict(f"an integration named {name!r} exists already")
        secret = new_webhook_secret()
        row = Integration(tenant_id=tenant_id, name=name, secret=secret)
        self.repo.add(row)
        return row, secret

    def get_integration(self, tenant_id: uuid.UUID, integration_id: str) -> Integration:
        row = self.repo.get_integration(parse_id(integration_id, "integration"))
        if row is None or row.tenant_id != tenant_id:
            raise NotFound(f"no integration {integration_id!r}")
        return row

    def rotate_integration_secret(self, row: Integration, *, grace_s: float) -> str:
        """A new secret; the old one keeps verifying for `grace_s` seconds (both are tried)."""
        row.previous_secret, row.previous_expires_at = row.secret, utcnow() + timedelta(seconds=grace_s)
        row.secret = new_webhook_secret()
        self.session.flush()
        return row.secret

    def list_integrations(self, tenant_id: uuid.UUID) -> list[Integration]:
        return self.repo.list_integrations(tenant_id)
