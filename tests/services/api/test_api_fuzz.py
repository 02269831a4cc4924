"""Schemathesis against the live app (the real ASGI app over the real database, Redis and worker):
bounded examples per operation, every URL field pinned to loopback and the outbound allowlist set
to loopback, so nothing outside this machine is ever resolved or called. Zero server errors, and
every response must match the OpenAPI document (status, content type, headers, schema)."""

from __future__ import annotations

import copy
from typing import Any

import pytest

schemathesis = pytest.importorskip("schemathesis")
from hypothesis import HealthCheck, Phase, given, settings  # noqa: E402
from schemathesis import checks  # noqa: E402

EXAMPLES = 12  # per operation: ~25 operations, well under a minute here
PINNED_URL = "http://127.0.0.1:9/fuzz"
URL_FIELDS = {"callback_url", "policy_server_url"}
CHECKS = (checks.not_a_server_error, checks.status_code_conformance, checks.content_type_conformance,
          checks.response_headers_conformance, checks.response_schema_conformance)


def _is_url(schema: Any) -> bool:
    return isinstance(schema, dict) and (schema.get("format") == "uri" or any(_is_url(s) for s in schema.get("anyOf", [])))


def _pin_urls(node: Any) -> Any:
    """Every URL field the client sends (`format: uri`) can only be the loopback URL."""
    if isinstance(node, dict):
        out = {}
        for key, value in node.items():
            if key == "properties" and isinstance(value, dict):
                out[key] = {name: ({"type": "string", "enum": [PINNED_URL]}
                                   if name in URL_FIELDS and _is_url(sub) else _pin_urls(sub))
                            for name, sub in value.items()}
            else:
                out[key] = _pin_urls(value)
        return out
    if isinstance(node, list):
        return [_pin_urls(v) for v in node]
    return node


@pytest.fixture(scope="module")
def fuzz_app(pg_stack):
    from protoact_api.app import create_app

    app = create_app(pg_stack.api_settings())
    pinned = _pin_urls(copy.deepcopy(app.openapi()))
    app.openapi_schema = pinned
    tenant = pg_stack.new_tenant()
    return app, pg_stack.h(tenant["admin"])


def test_no_server_errors_and_no_schema_violations(fuzz_app):
    # Driven through hypothesis directly (one test, bounded): every operation, a fixed number of
    # examples each, no shrinking; every failure is collected and reported together.
    app, auth = fuzz_app
    schema = schemathesis.openapi.from_asgi("/openapi.json", app)
    failures: list[str] = []
    operations = 0
    for result in schema.get_all_operations():
        operation = result.ok()
        operations += 1

        @given(case=operation.as_strategy())
        @settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None,
                  phases=[Phase.explicit, Phase.generate], suppress_health_check=list(HealthCheck))
        def run(case: Any) -> None:
            # The webhooks are signed, not keyed; the other operations get the tenant's admin key.
            headers = {} if case.path.startswith("/v1/webhooks/") else dict(auth)
            response = case.call(headers={**headers, **(case.headers or {})})
            case.validate_response(response, checks=CHECKS)

        try:
            run()
        except Exception as exc:  # collect, then report every operation that failed
            failures.append(f"{operation.method.upper()} {operation.path}: {str(exc)[:1500]}")
    assert operations >= 20
    assert not failures, "\n\n".join(failures)
