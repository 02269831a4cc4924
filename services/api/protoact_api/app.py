"""The FastAPI application. One settings object per process (`create_app(settings)`); one exception
handler renders every error as RFC 9457 problem details."""

from __future__ import annotations

import threading
from contextlib import asynccontextmanager
from typing import Any

from fastapi import FastAPI
from fastapi.exceptions import RequestValidationError
from protoact.errors import ProtoActError
from protoact.outbound import OutboundPolicy
from protoact.store import values
from protoact.store.db import Database
from starlette.exceptions import HTTPException as StarletteHTTPException

from protoact_api.deps import KeyCache
from protoact_api.errors import problem_handler
from protoact_api.middleware import GateMiddleware, MetricsMiddleware
from protoact_api.openapi import truthful_openapi
from protoact_api.queue import TaskQueue
from protoact_api.ratelimit import RateLimiter
from protoact_api.settings import ApiSettings, get_settings


def _kb_factory(settings: ApiSettings) -> Any:
    lock = threading.Lock()
    holder: dict[str, Any] = {}

    def kb() -> Any:
        with lock:
            if "kb" not in holder:
                from protoact.kb.store import KnowledgeBase

                holder["kb"] = KnowledgeBase.from_settings(settings)
            return holder["kb"]

    return kb


def _bootstrap(settings: ApiSettings, db: Database) -> None:
    if not settings.bootstrap_admin_key:
        return
    from protoact.store.auth.repository import AuthRepository
    from protoact.store.auth.service import AuthService, hash_key

    key = settings.bootstrap_admin_key.get_secret_value()
    with db.unit_of_work() as uow:
        if AuthRepository(uow.session).key_by_hash(hash_key(key)) is None:
            svc = AuthService(uow.session)
            tenant = svc.ensure_default_tenant()
            svc.create_api_key("bootstrap-admin", ["admin", "lims", "reviewer"], tenant_id=tenant.id, key=key)
            uow.commit()


def _authenticator(db: Database):
    from protoact.store.auth.service import AuthService

    def authenticate(key: str) -> Any:
        with db.read_only() as uow:
            return AuthService(uow.session).authenticate(key)

    return authenticate


def create_app(settings: ApiSettings | None = None) -> FastAPI:
    settings = settings or get_settings()
    settings.require_secrets("the API")
    values.configure(settings)

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        _bootstrap(settings, app.state.database)
        yield
        app.state.database.dispose()
        app.state.queue.close()

    app = FastAPI(title="ProtoAct", version="0.2.0", lifespan=lifespan,
                  description="Turn wet-lab protocols into schema-checked robot action programs. "
                              "Authenticate with `Authorization: Bearer <API key>` (or `X-API-Key`); every "
                              "row belongs to the key's tenant. Errors are RFC 9457 problem details "
                              "(`application/problem+json`). Reviewer webhooks and callbacks follow "
                              "Standard Webhooks.")
    app.state.settings = settings
    app.state.database = Database.from_settings(settings)
    app.state.queue = TaskQueue(settings.broker_url, settings.broker_visibility_timeout_s,
                                settings.broker_connect_timeout_s, settings.broker_unavailable_backoff_s)
    app.state.key_cache = KeyCache(settings.api_key_cache_s)
    app.state.authenticate = _authenticator(app.state.database)
    app.state.limiter = RateLimiter(settings.effective_rate_limit_storage_url, per_ip=settings.rate_limit_per_ip,
                                    per_key=settings.rate_limit_per_key,
                                    auth_failures_per_ip=settings.rate_limit_auth_failures_per_ip)
    app.state.kb = _kb_factory(settings)
    app.state.outbound = OutboundPolicy.from_settings(settings)

    for exc_type in (ProtoActError, RequestValidationError, StarletteHTTPException, Exception):
        app.add_exception_handler(exc_type, problem_handler)

    from protoact_api.admin.endpoints import router as admin
    from protoact_api.batches.endpoints import router as batches
    from protoact_api.evaluations.endpoints import router as evaluations
    from protoact_api.health.endpoints import router as health
    from protoact_api.kb.endpoints import router as kb
    from protoact_api.parses.endpoints import router as parses
    from protoact_api.protocols.endpoints import router as protocols
    from protoact_api.sim.endpoints import router as sim
    from protoact_api.ui.pages import HERE as UI_HERE
    from protoact_api.ui.pages import router as ui
    from protoact_api.webhooks.endpoints import router as webhooks

    for r in (health, protocols, parses, batches, webhooks, kb, evaluations, sim, admin, ui):
        app.include_router(r)
    from starlette.staticfiles import StaticFiles

    app.mount("/ui/static", StaticFiles(directory=str(UI_HERE / "static")), name="ui-static")

    app.add_middleware(GateMiddleware, max_request_bytes=settings.max_request_bytes, state=app.state)
    app.add_middleware(MetricsMiddleware)
    app.openapi = lambda: truthful_openapi(app)  # type: ignore[method-assign]
    return app


def app_factory() -> FastAPI:
    """For `uvicorn --factory protoact_api.app:app_factory`."""
    return create_app()
