from __future__ import annotations

import hmac
import logging
import time
from typing import Any

from fastapi import APIRouter, Request
from fastapi.responses import JSONResponse, Response
from prometheus_client import CONTENT_TYPE_LATEST, generate_latest
from protoact.errors import NotFound, Unauthorized
from starlette.concurrency import run_in_threadpool

log = logging.getLogger("protoact.api.health")

router = APIRouter(tags=["health"])


@router.get("/healthz")
async def healthz() -> dict[str, str]:
    """The process is up (no dependencies checked)."""
    return {"status": "ok"}


def _check(name: str, fn: Any) -> dict[str, Any]:
    started = time.perf_counter()
    try:
        fn()
        return {"ok": True, "ms": round((time.perf_counter() - started) * 1000, 2)}
    except Exception as exc:  # the reason goes to the log only: it names hosts, paths and versions
        log.warning("readiness check %s failed: %s: %s", name, type(exc).__name__, exc)
        return {"ok": False}


@router.get("/readyz")
async def readyz(request: Request) -> JSONResponse:
    """Database, broker and vector store reachable: 200, else 503 with what failed."""
    state = request.app.state
    checks = {"database": await run_in_threadpool(_check, "database", state.database.ping),
              "broker": await run_in_threadpool(_check, "broker", state.queue.ping)}
    if state.settings.readyz_check_kb:
        checks["vector_store"] = await run_in_threadpool(_check, "vector_store", lambda: state.kb().is_empty())
    ok = all(c["ok"] for c in checks.values())
    return JSONResponse({"status": "ready" if ok else "unavailable", "checks": checks}, status_code=200 if ok else 503)


def _job_gauges(request: Request) -> bytes:
    """Jobs by state, read from SQL (the source of truth) at scrape time."""
    from protoact.store.parses.models import Parse, Revision
    from sqlalchemy import func, select

    lines = ["# HELP protoact_jobs Parses and revisions by status (from the database).", "# TYPE protoact_jobs gauge"]
    try:
        with request.app.state.database.read_only() as uow:
            for kind, model in (("parse", Parse), ("revision", Revision)):
                for status, n in uow.session.execute(select(model.status, func.count()).group_by(model.status)):
                    lines.append(f'protoact_jobs{{kind="{kind}",status="{status}"}} {n}')
    except Exception:  # metrics must not fail because the database does; /readyz reports that
        return b""
    return ("\n".join(lines) + "\n").encode()


@router.get("/metrics", include_in_schema=False)
async def metrics(request: Request) -> Response:
    """Prometheus metrics, for a scraper that sends `Authorization: Bearer <PROTOACT_METRICS_TOKEN>`."""
    settings = request.app.state.settings
    token = settings.metrics_token.get_secret_value() if settings.metrics_token else None
    sent = request.headers.get("authorization", "")
    if token is None and not settings.dev_mode:
        raise NotFound("metrics are off: set PROTOACT_METRICS_TOKEN")
    if token is not None and not hmac.compare_digest(sent.encode("utf-8", "surrogatepass"),
                                                     f"Bearer {token}".encode()):
        raise Unauthorized("metrics need `Authorization: Bearer <PROTOACT_METRICS_TOKEN>`")
    jobs = await run_in_threadpool(_job_gauges, request)
    return Response(generate_latest() + jobs, media_type=CONTENT_TYPE_LATEST)
