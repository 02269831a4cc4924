from __future__ import annotations


def test_healthz_readyz_metrics(stack):
    assert stack.client.get("/healthz").json() == {"status": "ok"}
    r = stack.client.get("/readyz")
    assert r.status_code == 200, r.text
    assert set(r.json()["checks"]) == {"database", "broker", "vector_store"}
    stack.client.get("/v1/protocols", headers=stack.lims)
    assert stack.client.get("/metrics").status_code == 401
    text = stack.client.get("/metrics", headers={"Authorization": "Bearer test-metrics-token"}).text
    assert 'protoact_http_requests_total{method="GET",route="/v1/protocols",status="200"}' in text
    assert "protoact_http_request_duration_seconds_bucket" in text
    assert "# TYPE protoact_jobs gauge" in text


def test_readyz_reports_a_dead_broker(pg_stack):
    from fastapi.testclient import TestClient
    from protoact_api.app import create_app

    settings = pg_stack.settings.model_copy(update={"broker_url": "redis://127.0.0.1:1/0"})
    with TestClient(create_app(settings)) as client:
        r = client.get("/readyz")
    assert r.status_code == 503
    assert r.json()["checks"]["broker"] == {"ok": False} and r.json()["checks"]["database"]["ok"] is True
