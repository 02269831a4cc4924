"""Per-process resources of a worker: the database, the pipeline backends, the retriever. Built
lazily after the prefork fork (a connection pool must never cross a fork)."""

from __future__ import annotations

import logging
import os
import threading
from typing import Any

from protoact.store.db import Database, UnitOfWork
from protoact.store.outbox import Dispatcher

from protoact_worker.settings import get_settings

log = logging.getLogger("protoact.worker")
# Separate locks: building a backend can take long (imports, model loading), and the heartbeat
# thread must reach the database meanwhile.
_db_lock = threading.Lock()
_lock = threading.Lock()
_state: dict[str, Any] = {}


def _fresh() -> dict[str, Any]:
    pid = os.getpid()
    if _state.get("pid") != pid:
        _state.clear()
        _state["pid"] = pid
    return _state


def database() -> Database:
    with _db_lock:
        st = _fresh()
        if "db" not in st:
            st["db"] = Database.from_settings(get_settings())
        return st["db"]


def _send(task: Any) -> None:
    from protoact_worker.celery_app import app

    app.send_task(task.name, kwargs=task.kwargs, retry=False, **task.options)


# Chained stages sent while the broker is down wait in pending_tasks (the sweep relays them).
dispatch = Dispatcher(_send, backoff_s=get_settings().broker_unavailable_backoff_s)


def unit_of_work() -> UnitOfWork:
    return database().unit_of_work(dispatch=dispatch)


def backend(name: str, conventions: str | None = None) -> Any:
    """The backend `name` (one instance per name and conventions set, see protoact.conventions)."""
    from protoact.conventions import apply as apply_conventions
    from protoact.pipeline.backends import get_backend

    with _lock:
        st = _fresh()
        cache = st.setdefault("backends", {})
        key = f"{name}:{conventions or ''}"
        if key not in cache:
            engine = get_backend(name, get_settings())
            cache[key] = apply_conventions(engine, conventions) if conventions else engine
        return cache[key]


def retriever(tenant_id: Any = None) -> Any | None:
    """The tenant's view of the knowledge base when it has entries (an empty one retrieves nothing,
    so skip opening the embedding model for it); None when disabled. Asked again for every job: with
    a Chroma server (PROTOACT_KB_URL) an example added through the API is used by the next parse."""
    settings = get_settings()
    if not settings.kb_enabled:
        return None
    from protoact.kb.store import KnowledgeBase

    with _lock:
        st = _fresh()
        if "kb" not in st:
            st["kb"] = KnowledgeBase.from_settings(settings)
        kb = st["kb"]
    tenant = str(tenant_id) if tenant_id else None
    return None if kb.is_empty(tenant) else kb.for_tenant(tenant)
