"""Dependencies, as `Annotated` aliases. The request (the edge) owns the transaction: endpoints call
`uow.commit()` themselves; tasks queued by services go out only after that commit."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from typing import Annotated

from fastapi import Depends, Header, Request
from protoact.store.auth.service import AuthService, Principal, hash_key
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


Settings = Annotated[ApiSettings, Depends(get_settings_dep)]
DB = Annotated[Database, Depends(get_database)]
Queue = Annotated[TaskQueue, Depends(get_queue)]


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

    def get(self, digest: str) -> Principal | None:
        hit = self._d.get(digest)
        if hit and hit[1] > time.monotonic():
            return hit[0]
        return None

    def put(self, digest: str, p: Principal) -> None:
        with self._lock:
            if len(self._d) > 10_000:
                self._d.clear()
            self._d[digest] = (p, time.monotonic() + self.ttl)

    def clear(self) -> None:
        with self._lock:
            self._d.clear()


async def get_principal(request: Request, db: DB, authorization: Annotated[str | None, Header()] = None,
                        x_api_key: Annotated[str | None, Header()] = None) -> Principal:
    from starlette.concurrency import run_in_threadpool

    key = x_api_key
    if not key and authorization and authorization.lower().startswith("bearer "):
        key = authorization[7:].strip()
    cache: KeyCache = request.app.state.key_cache
    if key:
        hit = cache.get(hash_key(key))
        if hit is not None:
            return hit

    def lookup() -> Principal:
        with db.unit_of_work() as uow:
            return AuthService(uow.session).authenticate(key)

    principal = await run_in_threadpool(lookup)
    cache.put(hash_key(key), principal)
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
