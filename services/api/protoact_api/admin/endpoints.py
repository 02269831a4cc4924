"""API keys and reviewer integrations of the caller's tenant (admin scope). Secrets are shown once,
on creation (and on rotation). Tenants themselves are created by the operator CLI."""

from __future__ import annotations

import uuid
from datetime import datetime

from fastapi import APIRouter, Request, status
from protoact.store.auth.service import AuthService
from pydantic import BaseModel, Field

from protoact_api.body import Body
from protoact_api.deps import Admin, Settings, UoW

router = APIRouter(prefix="/v1/admin", tags=["admin"])


class KeyCreate(Body):
    name: str = Field(min_length=1, max_length=200)
    scopes: list[str] = Field(min_length=1, max_length=3)


class KeyOut(BaseModel):
    id: uuid.UUID
    tenant_id: uuid.UUID
    name: str
    prefix: str
    scopes: list[str]
    created_at: datetime
    revoked_at: datetime | None
    key: str | None = Field(default=None, description="Only in the creation response")


class IntegrationCreate(Body):
    name: str = Field(min_length=1, max_length=200, pattern=r"^[A-Za-z0-9._-]+$")


class IntegrationOut(BaseModel):
    id: uuid.UUID
    tenant_id: uuid.UUID
    name: str
    created_at: datetime
    webhook_path: str = Field(description="Where the integration POSTs its signed reviewer notes")
    secret: str | None = Field(default=None, description="Only in the creation and rotation responses "
                                                         "(Standard Webhooks, whsec_...)")
    previous_secret_expires_at: datetime | None = None


def _key_out(row, key: str | None = None) -> KeyOut:
    return KeyOut(id=row.id, tenant_id=row.tenant_id, name=row.name, prefix=row.prefix, scopes=row.scopes,
                  created_at=row.created_at, revoked_at=row.revoked_at, key=key)


def _integration_out(row, secret: str | None = None) -> IntegrationOut:
    return IntegrationOut(id=row.id, tenant_id=row.tenant_id, name=row.name, created_at=row.created_at,
                          webhook_path=f"/v1/webhooks/{row.id}/review-notes", secret=secret,
                          previous_secret_expires_at=row.previous_expires_at)


@router.post("/api-keys", status_code=status.HTTP_201_CREATED, response_model=KeyOut)
def create_key(body: KeyCreate, uow: UoW, principal: Admin) -> KeyOut:
    row, key = AuthService(uow.session).create_api_key(body.name, body.scopes, tenant_id=principal.tenant_id)
    uow.commit()
    return _key_out(row, key)


@router.get("/api-keys", response_model=list[KeyOut])
def list_keys(uow: UoW, principal: Admin) -> list[KeyOut]:
    return [_key_out(r) for r in AuthService(uow.session).list_api_keys(principal.tenant_id)]


@router.delete("/api-keys/{key_id}", response_model=KeyOut,
               responses={409: {"description": "The tenant's last active admin key"}})
def revoke_key(key_id: str, uow: UoW, principal: Admin, request: Request) -> KeyOut:
    svc = AuthService(uow.session)
    row = svc.revoke_api_key(svc.get_api_key(principal.tenant_id, key_id))
    uow.commit()
    request.app.state.key_cache.clear()
    return _key_out(row)


@router.post("/integrations", status_code=status.HTTP_201_CREATED, response_model=IntegrationOut)
def create_integration(body: IntegrationCreate, uow: UoW, principal: Admin) -> IntegrationOut:
    row, secret = AuthService(uow.session).create_integration(body.name, tenant_id=principal.tenant_id)
    uow.commit()
    return _integration_out(row, secret)


@router.get("/integrations", response_model=list[IntegrationOut])
def list_integrations(uow: UoW, principal: Admin) -> list[IntegrationOut]:
    return [_integration_out(r) for r in AuthService(uow.session).list_integrations(principal.tenant_id)]


@router.post("/integrations/{integration_id}/rotate-secret", response_model=IntegrationOut)
def rotate_integration_secret(integration_id: str, uow: UoW, settings: Settings, principal: Admin) -> IntegrationOut:
    """A new secret; the previous one keeps verifying for PROTOACT_WEBHOOK_ROTATION_GRACE_S."""
    svc = AuthService(uow.session)
    row = svc.get_integration(principal.tenant_id, integration_id)
    secret = svc.rotate_integration_secret(row, grace_s=settings.webhook_rotation_grace_s)
    uow.commit()
    return _integration_out(row, secret)
