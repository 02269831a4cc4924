"""Shared HTTP pieces: one exception handler rendering RFC 9457 problem details, and a request
body size limit."""

from __future__ import annotations

import json
import time

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse

from .errors import SimError

PROBLEM = "application/problem+json"


def problem_response(status: int, title: str, detail: str, slug: str, instance: str | None = None) -> JSONResponse:
    body = {"type": f"https://protoact.dev/problems/{slug}", "title": title, "status": status, "detail": detail,
            "code": slug.replace("-", "_")}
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


class BodySizeLimit:
    """ASGI middleware: an HTTP request body over `max_bytes` is answered 413 (problem details)
    before the application sees it, whether or not it declared a Content-Length."""

    def __init__(self, app, max_bytes: int):
        self.app = app
        self.max_bytes = max_bytes

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        declared = dict(scope.get("headers") or []).get(b"content-length")
        if declared is not None and declared.isdigit() and int(declared) > self.max_bytes:
            return await self._too_large(scope, send, int(declared))
        chunks, size = [], 0
        while True:
            msg = await receive()
            if msg["type"] == "http.disconnect":
                return None
            chunk = msg.get("body", b"")
            size += len(chunk)
            if size > self.max_bytes:
                return await self._too_large(scope, send, size)
            chunks.append(chunk)
            if not msg.get("more_body", False):
                break
        body = b"".join(chunks)
        replayed = False

        async def replay():
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        return await self.app(scope, replay, send)

    async def _too_large(self, scope, send, size: int) -> None:
        body = json.dumps({"type": "https://protoact.dev/problems/payload-too-large", "title": "Request body too large",
                           "status": 413, "code": "payload_too_large", "instance": scope.get("path"),
                           "detail": f"request body of {size} bytes or more is over the limit of {self.max_bytes} bytes"}).encode()
        await send({"type": "http.response.start", "status": 413,
                    "headers": [(b"content-type", PROBLEM.encode()), (b"content-length", str(len(body)).encode()),
                                (b"connection", b"close")]})
        await send({"type": "http.response.body", "body": body})
