"""Shared HTTP pieces: one exception handler rendering RFC 9457 problem details."""

from __future__ import annotations

import time

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse

from .errors import SimError

PROBLEM = "application/problem+json"


def problem_response(status: int, title: str, detail: str, slug: str, instance: str | None = None) -> JSONResponse:
    body = {"type": f"https://protoact.dev/problems/{slug}", "title": title, "status": status, "detail": detail}
    if instance:
        body["instance"] = instance
    return JSONResponse(body, status_code=status, media_type=PROBLEM)


def install_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(SimError)
    async def _sim_error(request: Request, exc: SimError):
        return JSONResponse(exc.problem(str(request.url.path)), status_code=exc.status, media_type=PROBLEM)

    @app.exception_handler(RequestValidationError)
    async def _validation(request: Request, exc: RequestValidationError):
        errs = "; ".join(f"{'.'.join(str(p) for p in e['loc'])}: {e['msg']}" for e in exc.errors())
        return problem_response(422, "Invalid request body", errs, "invalid-request", str(request.url.path))

    @app.middleware("http")
    async def _timing(request: Request, call_next):
        t0 = time.perf_counter()
        resp = await call_next(request)
        resp.headers["Server-Timing"] = f"total;dur={(time.perf_counter() - t0) * 1000:.3f}"
        return resp
