"""What is decided before a byte of the body is read (rate limits kept in the real Redis, body size,
the API key), required secrets, and the truthful OpenAPI document (findings 3, 9 and Low)."""

from __future__ import annotations

import asyncio

import pytest
from fastapi.testclient import TestClient
from protoact.errors import ConfigurationError
from protoact_api.app import create_app


def _limited_client(stack, **limits) -> TestClient:
    return TestClient(create_app(stack.api_settings(**limits)), raise_server_exceptions=False)


def test_wrong_keys_from_one_address_get_429_with_retry_after(pg_stack):
    with _limited_client(pg_stack, rate_limit_auth_failures_per_ip="5/minute") as client:
        codes = [client.get("/v1/protocols", headers=pg_stack.h(f"pak_wrong_{i}")).status_code for i in range(8)]
        assert codes[:5] == [401] * 5 and set(codes[5:]) == {429}, codes
        r = client.get("/v1/protocols", headers=pg_stack.h("pak_wrong_again"))
        assert r.status_code == 429 and r.headers["content-type"] == "application/problem+json"
        assert 1 <= int(r.headers["Retry-After"]) <= 60 and r.json()["code"] == "rate_limited"


def test_per_key_limit_is_shared_by_every_api_process(pg_stack):
    key = pg_stack.create_key("rate-limited", ["lims"])
    # Two app instances (as two API processes would be) over the same Redis share one budget.
    with _limited_client(pg_stack, rate_limit_per_key="6/minute") as one, \
            _limited_client(pg_stack, rate_limit_per_key="6/minute") as two:
        codes = [(one if i % 2 else two).get("/v1/protocols", headers=pg_stack.h(key)).status_code for i in range(9)]
    assert codes[:6] == [200] * 6 and set(codes[6:]) == {429}, codes


def test_per_address_limit(pg_stack):
    with _limited_client(pg_stack, rate_limit_per_ip="3/minute") as client:
        codes = [client.get("/v1/protocols", headers=pg_stack.lims).status_code for _ in range(5)]
    assert codes == [200, 200, 200, 429, 429]


def _asgi_post(app, path: str, headers: list[tuple[bytes, bytes]], body_size: int) -> tuple[int, int]:
    """POST straight through the ASGI app; returns (status, body bytes the app asked for)."""
    asked = {"bytes": 0}
    chunk = b"x" * 65536
    remaining = {"n": body_size}
    status = {"code": 0}

    async def receive():
        n = min(len(chunk), remaining["n"])
        remaining["n"] -= n
        asked["bytes"] += n
        return {"type": "http.request", "body": chunk[:n], "more_body": remaining["n"] > 0}

    async def send(message):
        if message["type"] == "http.response.start":
            status["code"] = message["status"]

    scope = {"type": "http", "asgi": {"version": "3.0"}, "http_version": "1.1", "method": "POST", "path": path,
             "raw_path": path.encode(), "query_string": b"", "root_path": "", "scheme": "http",
             "client": ("127.0.0.1", 5000), "server": ("127.0.0.1", 8000),
             "headers": [(b"content-type", b"application/json"), (b"content-length", str(body_size).encode()),
                         *headers]}
    asyncio.run(app(scope, receive, send))
    return status["code"], asked["bytes"]


def test_no_key_or_a_wrong_key_is_refused_before_the_body_is_read(pg_stack):
    app = pg_stack.app
    size = 15_000_000
    assert _asgi_post(app, "/v1/protocols", [], size) == (401, 0)
    assert _asgi_post(app, "/v1/protocols", [(b"authorization", b"Bearer pak_not_a_key")], size) == (401, 0)
    assert _asgi_post(app, "/v1/protocols", [(b"authorization", f"Bearer {pg_stack.lims_key}".encode())],
                      20_000_000) == (413, 0)


def test_method_not_allowed_says_what_is(pg_stack):
    r = pg_stack.client.put("/v1/protocols", json={}, headers=pg_stack.lims)
    assert r.status_code == 405 and "GET" in r.headers["Allow"] and "POST" in r.headers["Allow"]
    assert r.headers["content-type"] == "application/problem+json"


def test_services_refuse_to_start_on_default_secrets_outside_development_mode(pg_stack):
    from sqlalchemy.engine import make_url

    url = make_url(pg_stack.db_url)
    no_password = f"{url.drivername}://{url.username}@{url.host}:{url.port}/{url.database}"
    default_password = url.set(password="protoact").render_as_string(hide_password=False)
    for overrides in ({"callback_secret": None}, {"callback_secret": "change-me"},
                      {"callback_secret": "protoact-dev-callback-secret"},
                      {"database_url": no_password}, {"database_url": default_password}):
        with pytest.raises(ConfigurationError, match="refuses to start"):
            create_app(pg_stack.api_settings(**overrides))
    # Development mode (what scripts/run.sh sets) starts, with the built-in secret.
    settings = pg_stack.api_settings(callback_secret=None, dev_mode=True)
    create_app(settings)
    assert settings.callback_secrets and settings.callback_secrets[0].startswith("whsec_")


def test_openapi_documents_errors_problem_json_and_security_schemes(pg_stack):
    doc = pg_stack.client.get("/openapi.json").json()
    schemes = doc["components"]["securitySchemes"]
    assert {s["type"] for s in schemes.values()} >= {"http", "apiKey"}
    for path, item in doc["paths"].items():
        for method, op in item.items():
            params = {p["name"].lower() for p in op.get("parameters", [])}
            assert not params & {"authorization", "x-api-key"}, (method, path)
            if not path.startswith("/v1/"):
                continue
            codes = set(op["responses"])
            if not path.startswith("/v1/webhooks/"):
                assert op.get("security"), (method, path)
                assert {"401", "403", "429", "422"} <= codes, (method, path, codes)
            if method == "post":
                assert {"413", "415"} <= codes, (method, path, codes)
            if "{" in path:
                assert "404" in codes, (method, path)
            for code in codes - {"200", "201", "202", "304"}:
                assert "application/problem+json" in op["responses"][code]["content"], (method, path, code)
