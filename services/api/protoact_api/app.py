"""The FastAPI application. One settings object per process (`create_app(settings)`); one exception
handler renders every error as RFC 9457 problem details."""

from __future__ import annotations

import threading
from contextlib import asynccontextmanager
from typing import Any

from fastapi import FastAPI
from fastapi.exceptions import RequestValidationError
from protoact.errors import ProtoActError
from protoact.store.db import Database
from starlette.exceptions import HTTPException as StarletteHTTPException

from protoact_api.deps import KeyCache
from protoact_api.errors import problem_handler
from protoact_api.middleware import MetricsMiddleware, RequestGuardMiddleware
from protoact_api.queue import TaskQueue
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
    from protoact.store.auth.models import ApiKey
    from protoact.store.auth.repository import AuthRepository
    from protoact.store.auth.service import hash_key

    with db.unit_of_work() as uow:
        repo = AuthRepository(uow.session)
        digest = hash_key(settings.bootstrap_admin_key)
        if repo.key_by_hash(digest) is None:
            repo.add(ApiKey(name="bootstrap-admin", prefix=settings.bootstrap_admin_key[:10], key_hash=digest,
                            scopes=["admin", "lims", "reviewer"]))
            uow.commit()


def create_app(settings: ApiSettings | None = None) -> FastAPI:
    settings = settings or get_settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        _bootstrap(settings, app.state.database)
        yield
        app.state.database.dispose()
        app.state.queue.close()

    app = FastAPI(title="ProtoAct", version="0.1.0", lifespan=lifespan,
                  description="Turn wet-lab protocols into schema-checked robot action programs. "
                              "Authenticate with `Authorization: Bearer <API key>`; errors are RFC 9457 "
                              "problem details.")
    app.state.settings = settings
    app.state.database = Database.from_settings(settings)
    app.state.queue = TaskQueue(settings.broker_url, settings.effective_result_backend,
                                settings.broker_visibility_timeout_s)
    app.state.key_cache = KeyCache(settings.api_key_cache_s)
    app.state.kb = _kb_factory(settings)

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

    app.add_middleware(RequestGuardMiddleware, max_request_bytes=settings.max_request_bytes)
    app.add_middleware(MetricsMiddleware)
    return app


def app_factory() -> FastAPI:
    """For `uvicorn --factory protoact_api.app:app_factory`."""
    return create_app()
