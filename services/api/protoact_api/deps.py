"""Dependencies, as `Annotated` aliases. The request (the edge) owns the transaction: endpoints call
`uow.commit()` themselves; tasks queued by services go out only after that commit.

Authentication happens in `GateMiddleware` before the body is read; `Principal` here only picks up
what it verified (and declares the security schemes for the OpenAPI document). Every store call an
endpoint makes is scoped to `principal.tenant_id`."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from typing import Annotated

from fastapi import Depends, Request
from fastapi.security import APIKeyHeader, HTTPAuthorizationCredentials, HTTPBearer
from protoact.errors import Unauthorized
from protoact.outbound import OutboundPolicy
from protoact.store.auth.service import Principal, hash_key
from protoact.store.db import Database, UnitOfWork

from protoact_api.queue import TaskQueue
from protoact_api.settings import ApiSettings


# Trivial dependencies are `async` so that FastAPI does not hop to the thread pool for them.
async def get_settings_dep(request: Request) -> ApiSettings:
    return request.app.state.settings


async def get_database(request: Request) -> Database:
    return request.app.state.database


async def get_queue(request: Request) -> TaskQueue:
    return request.app.state.queue


async def get_outbound(request: Request) -> OutboundPolicy:
    return request.app.state.outbound


Settings = Annotated[ApiSettings, Depends(get_settings_dep)]
DB = Annotated[Database, Depends(get_database)]
Queue = Annotated[TaskQueue, Depends(get_queue)]
Outbound = Annotated[OutboundPolicy, Depends(get_outbound)]


def get_uow(db: DB, queue: Queue) -> Iterator[UnitOfWork]:
    uow = db.unit_of_work(dispatch=queue.dispatch)
    try:
        yield uow
    finally:
        uow.close()


UoW = Annotated[UnitOfWork, Depends(get_uow)]


class KeyCache:
    """Short-lived cache of verified keys (revocation takes effect within `ttl` seconds)."""

    def __init__(self, ttl: float):
        self.ttl = ttl
        self._d: dict[str, tuple[Principal, float]] = {}
        self._lock = threading.Lock()

    def get(self, key: str) -> Principal | None:
        hit = self._d.get(hash_key(key))
        if hit and hit[1] > time.monotonic():
            return hit[0]
        return None

    def put(self, key: str, p: Principal) -> None:
        with self._lock:
            if len(self._d) > 10_000:
                self._d.clear()
            self._d[hash_key(key)] = (p, time.monotonic() + self.ttl)

    def clear(self) -> None:
        with self._lock:
            self._d.clear()


bearer = HTTPBearer(auto_error=False, description="`Authorization: Bearer <API key>`")
api_key_header = APIKeyHeader(name="X-API-Key", auto_error=False, description="The API key, as a header")


async def get_principal(request: Request,
                        _bearer: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer)],
                        _header: Annotated[str | None, Depends(api_key_header)]) -> Principal:
    principal = getattr(request.state, "principal", None)
    if principal is None:  # only reachable if the gate was bypassed; never serve without a key
        raise Unauthorized("missing API key")
    return principal


def scoped(*scopes: str):
    async def dependency(principal: Annotated[Principal, Depends(get_principal)]) -> Principal:
        principal.require(*scopes)
        return principal

    dependency.__name__ = f"require_{'_or_'.join(scopes)}"
    return dependency


Lims = Annotated[Principal, Depends(scoped("lims"))]
Reviewer = Annotated[Principal, Depends(scoped("reviewer"))]
Reader = Annotated[Principal, Depends(scoped("lims", "reviewer"))]
Admin = Annotated[Principal, Depends(scoped("admin"))]
