"""Pure ASGI middleware. The gate decides before a byte of the body is read: per-address rate
limit, body size and content type, then the API key (cached, else one database lookup), then the
per-key rate limit. The endpoint's dependencies find the verified principal in the request state.
Also Prometheus request metrics."""

from __future__ import annotations

import time
from typing import Any

from prometheus_client import Counter, Histogram
from protoact.errors import InputError, PayloadTooLarge, ProtoActError, RateLimited, Unauthorized
from starlette.concurrency import run_in_threadpool
from starlette.exceptions import HTTPException

from protoact_api.errors import UnsupportedMediaType, problem_response

REQUESTS = Counter("protoact_http_requests_total", "HTTP requests", ["method", "route", "status"])
LATENCY = Histogram("protoact_http_request_duration_seconds", "HTTP request latency", ["method", "route"],
                    buckets=(0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10))
BODY_METHODS = {"POST", "PUT", "PATCH"}
API_PREFIX = "/v1/"
SIGNED_PREFIX = "/v1/webhooks/"  # authenticated by the sender's signature, not an API key


def _is_json(content_type: str) -> bool:
    media = content_type.split(";", 1)[0].strip().lower()
    return media == "application/json" or (media.startswith("application/") and media.endswith("+json"))


def api_key_of(headers: dict[str, str]) -> str | None:
    key = headers.get("x-api-key")
    auth = headers.get("authorization")
    if not key and auth and auth[:7].lower() == "bearer ":
        key = auth[7:].strip()
    return key or None


class GateMiddleware:
    def __init__(self, app: Any, *, max_request_bytes: int, state: Any):
        self.app = app
        self.max = max_request_bytes
        self.state = state  # the app's state: limiter, key cache, authenticate()

    async def _refuse(self, err: ProtoActError, scope: dict[str, Any], receive: Any, send: Any) -> None:
        await problem_response(err, instance=scope.get("path", ""))(scope, receive, send)

    async def __call__(self, scope: dict[str, Any], receive: Any, send: Any) -> None:
        path = scope.get("path", "")
        if scope["type"] != "http" or not path.startswith(API_PREFIX):
            await self.app(scope, receive, send)
            return
        client = (scope.get("client") or ("unknown", 0))[0]
        query = scope.get("query_string", b"")
        if b"%00" in query.lower() or b"\x00" in query:
            await self._refuse(InputError("the query string contains a NUL character",
                                          details=[{"pointer": "#query:", "message": "NUL character"}]),
                               scope, receive, send)
            return
        headers = {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope["headers"]}
        has_body = scope["method"] in BODY_METHODS
        if has_body:
            length = headers.get("content-length")
            if length is not None and length.isdigit() and int(length) > self.max:
                await self._refuse(PayloadTooLarge(f"request body is {length} bytes; the limit is {self.max}"),
                                   scope, receive, send)
                return
            sent = (length is not None and length != "0") or "transfer-encoding" in headers
            if sent and not _is_json(headers.get("content-type", "")):
                err = UnsupportedMediaType("send the body as application/json, not "
                                           f"{headers.get('content-type') or 'no content type'!r}")
                await self._refuse(err, scope, receive, send)
                return
        if path.startswith(SIGNED_PREFIX):
            verdict = await self.state.limiter.client(client)
            if not verdict.allowed:
                await self._refuse(self._limited_by(verdict, "this address"), scope, receive, send)
                return
        else:
            principal = await self._authenticate(client, api_key_of(headers), scope, receive, send)
            if principal is None:
                return
            scope.setdefault("state", {})["principal"] = principal
        if has_body:
            receive = self._limited(receive)
        await self.app(scope, receive, send)

    async def _authenticate(self, client: str, key: str | None, scope: dict[str, Any], receive: Any,
                            send: Any) -> Any:
        limiter = self.state.limiter
        principal = self.state.key_cache.get(key) if key else None
        if principal is None:
            verdict = await limiter.client(client)  # counted before any lookup
            if not verdict.allowed:
                await self._refuse(self._limited_by(verdict, "this address"), scope, receive, send)
                return None
            if not key:
                await self._refuse(Unauthorized("missing API key: send `Authorization: Bearer <key>` or "
                                                "`X-API-Key: <key>`"), scope, receive, send)
                return None
            verdict = await limiter.failures_exhausted(client)
            if not verdict.allowed:
                await self._refuse(RateLimited("too many failed authentications from this address",
                                               retry_after_s=verdict.retry_after_s), scope, receive, send)
                return None
            try:
                principal = await run_in_threadpool(self.state.authenticate, key)
            except Unauthorized as exc:
                await limiter.failed(client)
                await self._refuse(exc, scope, receive, send)
                return None
            except ProtoActError as exc:
                await self._refuse(exc, scope, receive, send)
                return None
            self.state.key_cache.put(key, principal)
            verdict = await limiter.hit((limiter.per_key, "key", principal.key_id))
        else:  # the hot path: address and key counted in one round trip
            verdict = await limiter.client_and_key(client, principal.key_id)
        if not verdict.allowed:
            await self._refuse(self._limited_by(verdict, "this address or API key"), scope, receive, send)
            return None
        return principal

    @staticmethod
    def _limited_by(verdict: Any, what: str) -> RateLimited:
        return RateLimited(f"too many requests from {what} (limit {verdict.limit})", retry_after_s=verdict.retry_after_s)

    def _limited(self, receive: Any) -> Any:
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

        return limited_receive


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
