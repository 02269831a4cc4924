"""Pure ASGI middleware: request size and content type checks (before a byte of the body is
buffered) and Prometheus request metrics."""

from __future__ import annotations

import time
from typing import Any

from prometheus_client import Counter, Histogram
from protoact.errors import PayloadTooLarge
from starlette.exceptions import HTTPException

from protoact_api.errors import UnsupportedMediaType, problem_response

REQUESTS = Counter("protoact_http_requests_total", "HTTP requests", ["method", "route", "status"])
LATENCY = Histogram("protoact_http_request_duration_seconds", "HTTP request latency", ["method", "route"],
                    buckets=(0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10))
BODY_METHODS = {"POST", "PUT", "PATCH"}


def _is_json(content_type: str) -> bool:
    media = content_type.split(";", 1)[0].strip().lower()
    return media == "application/json" or (media.startswith("application/") and media.endswith("+json"))


def _is_form(content_type: str) -> bool:
    return content_type.split(";", 1)[0].strip().lower() == "application/x-www-form-urlencoded"


def _is_page(path: str) -> bool:
    """The reviewer pages post HTML forms; everything else takes JSON only."""
    return path == "/ui" or path.startswith("/ui/")


class RequestGuardMiddleware:
    def __init__(self, app: Any, *, max_request_bytes: int):
        self.app = app
        self.max = max_request_bytes

    async def __call__(self, scope: dict[str, Any], receive: Any, send: Any) -> None:
        if scope["type"] != "http" or scope["method"] not in BODY_METHODS:
            await self.app(scope, receive, send)
            return
        headers = {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope["headers"]}
        path = scope.get("path", "")
        length = headers.get("content-length")
        if length is not None and length.isdigit() and int(length) > self.max:
            await problem_response(PayloadTooLarge(f"request body is {length} bytes; the limit is {self.max}"),
                                   instance=path)(scope, receive, send)
            return
        has_body = (length is not None and length != "0") or "transfer-encoding" in headers
        content_type = headers.get("content-type", "")
        if has_body and not (_is_json(content_type) or (_is_form(content_type) and _is_page(path))):
            err = UnsupportedMediaType(f"send the body as application/json, not {headers.get('content-type') or 'no content type'!r}")
            await problem_response(err, instance=path)(scope, receive, send)
            return
        seen = 0
        limit = self.max

        async def limited_receive() -> dict[str, Any]:
            nonlocal seen
            message = await receive()
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > limit:  # FastAPI passes HTTPException through body parsing; the handler maps it
                    raise HTTPException(413, f"request body exceeds the limit of {limit} bytes")
            return message

        await self.app(scope, limited_receive, send)


class MetricsMiddleware:
    def __init__(self, app: Any):
        self.app = app

    async def __call__(self, scope: dict[str, Any], receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        started = time.perf_counter()
        status = [500]

        async def send_wrapper(message: dict[str, Any]) -> None:
            if message["type"] == "http.response.start":
                status[0] = message["status"]
            await send(message)

        try:
            await self.app(scope, receive, send_wrapper)
        finally:
            route = scope.get("route")
            name = getattr(route, "path", None) or "unmatched"
            REQUESTS.labels(scope["method"], name, str(status[0])).inc()
            LATENCY.labels(scope["method"], name).observe(time.perf_counter() - started)
