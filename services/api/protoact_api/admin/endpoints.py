"""API keys and reviewer integrations (admin scope). Secrets are shown once, on creation."""

from __future__ import annotations

import uuid
from datetime import datetime

from fastapi import APIRouter, Request, status
from protoact.errors import NotFound
from protoact.store.auth.repository import AuthRepository
from protoact.store.auth.service import AuthService
from protoact.store.ids import parse_id
from pydantic import BaseModel, ConfigDict, Field

from protoact_api.deps import Admin, UoW

router = APIRouter(prefix="/v1/admin", tags=["admin"])


class KeyCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str = Field(min_length=1, max_length=200)
    scopes: list[str] = Field(min_length=1)


class KeyOut(BaseModel):
    id: uuid.UUID
    name: str
    prefix: str
    scopes: list[str]
    created_at: datetime
    revoked_at: datetime | None
    key: str | None = Field(default=None, description="Only in the creation response")


class IntegrationCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str = Field(min_length=1, max_length=200, pattern=r"^[A-Za-z0-9._-]+$")


class IntegrationOut(BaseModel):
    id: uuid.UUID
    name: str
    created_at: datetime
    secret: str | None = Field(default=None, description="Only in the creation response")


def _key_out(row, key: str | None = None) -> KeyOut:
    return KeyOut(id=row.id, name=row.name, prefix=row.prefix, scopes=row.scopes, created_at=row.created_at,
                  revoked_at=row.revoked_at, key=key)


@router.post("/api-keys", status_code=status.HTTP_201_CREATED, response_model=KeyOut)
def create_key(body: KeyCreate, uow: UoW, principal: Admin) -> KeyOut:
    row, key = AuthService(uow.session).create_api_key(body.name, body.scopes)
    uow.commit()
    return _key_out(row, key)


@router.get("/api-keys", response_model=list[KeyOut])
def list_keys(uow: UoW, principal: Admin) -> list[KeyOut]:
    return [_key_out(r) for r in AuthService(uow.session).list_api_keys()]


@router.delete("/api-keys/{key_id}", response_model=KeyOut)
def revoke_key(key_id: str, uow: UoW, principal: Admin, request: Request) -> KeyOut:
    row = AuthRepository(uow.session).get_key(parse_id(key_id, "API key"))
    if row is None:
        raise NotFound(f"no API key {key_id!r}")
    AuthService(uow.session).revoke_api_key(row)
    uow.commit()
    request.app.state.key_cache.clear()
    return _key_out(row)


@router.post("/integrations", status_code=status.HTTP_201_CREATED, response_model=IntegrationOut)
def create_integration(body: IntegrationCreate, uow: UoW, principal: Admin) -> IntegrationOut:
    row, secret = AuthService(uow.session).create_integration(body.name)
    uow.commit()
    return IntegrationOut(id=row.id, name=row.name, created_at=row.created_at, secret=secret)


@router.get("/integrations", response_model=list[IntegrationOut])
def list_integrations(uow: UoW, principal: Admin) -> list[IntegrationOut]:
    return [IntegrationOut(id=r.id, name=r.name, created_at=r.created_at)
            for r in AuthService(uow.session).list_integrations()]
