"""Outbound URLs at delivery time (finding 4): the worker checks the callback URL again right
before it posts (a row registered under an older policy, or a name that now resolves elsewhere, is
refused and never contacted) and does not follow redirects. Only loopback addresses are used."""

from __future__ import annotations

import time
import uuid

from protoact.store.auth.models import DEFAULT_TENANT_ID
from protoact.store.callbacks.models import CallbackDelivery
from protoact.store.protocols.models import Protocol
from protoact.store.protocols.service import text_hash
from service_servers import LoopbackHTTPServer
from sqlalchemy import select


def _deliveries(stack, protocol_id: str, n: int, timeout: float = 30) -> list[CallbackDelivery]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with stack.app.state.database.unit_of_work() as uow:
            rows = list(uow.session.scalars(select(CallbackDelivery).where(
                CallbackDelivery.protocol_id == uuid.UUID(protocol_id))))
            uow.session.expunge_all()  # read after the session closes
        if len(rows) >= n and all(r.status != "pending" for r in rows):
            return rows
        time.sleep(0.2)
    raise AssertionError(f"callbacks still pending: {[(r.status, r.last_error) for r in rows]}")


def test_a_stored_url_the_policy_refuses_is_not_contacted_at_delivery(pg_stack, protocol_text):
    s = pg_stack
    # As if registered before the policy existed: straight into the store, no API check.
    with s.app.state.database.unit_of_work() as uow:
        row = Protocol(tenant_id=DEFAULT_TENANT_ID, external_id=f"SSRF-{uuid.uuid4().hex[:6]}", title="t",
                       text=protocol_text, text_sha256=text_hash(protocol_text), meta={},
                       callback_url="http://169.254.169.254/latest/meta-data/")
        uow.session.add(row)
        uow.commit()
    parse = s.wait_parse(s.start_parse(str(row.id)))
    assert parse["status"] == "succeeded"
    (delivery,) = _deliveries(s, str(row.id), 1)
    assert delivery.status == "failed" and delivery.attempts == 1, delivery.last_error
    assert "not allowed" in delivery.last_error and delivery.last_status_code is None


def test_redirects_are_not_followed(pg_stack, protocol_text):
    with LoopbackHTTPServer(lambda req: (200, {"ok": True})) as target, \
            LoopbackHTTPServer(lambda req: (302, {"moved": True})) as hop:
        hop.handler = lambda req: (302, {"moved": True})
        p = pg_stack.create_protocol(protocol_text, callback_url=f"{hop.url}/hook")
        assert pg_stack.wait_parse(pg_stack.start_parse(p["id"]))["status"] == "succeeded"
        (delivery,) = _deliveries(pg_stack, p["id"], 1)
    assert delivery.status == "failed" and delivery.last_status_code == 302
    assert len(hop.requests) == 4 and target.requests == []  # every attempt stopped at the redirect


def test_registration_refuses_private_metadata_and_credential_urls(pg_stack, protocol_text):
    from fastapi.testclient import TestClient
    from protoact_api.app import create_app

    # The production default: no allowlist, so private, loopback and link-local are refused.
    # Every host here is an address or a refused name: nothing is resolved.
    with TestClient(create_app(pg_stack.api_settings(outbound_allow=[])), raise_server_exceptions=False) as client:
        for url in ("http://169.254.169.254/latest/meta-data/", "http://127.0.0.1:6379/", "http://[::1]:8000/",
                    "http://2130706433/", "http://0x7f.1/", "http://10.1.2.3/hook", "http://192.168.0.9/",
                    "http://[fd00::1]/", "http://[::ffff:127.0.0.1]/", "http://metadata.google.internal/",
                    "http://localhost:8000/", "http://user:pw@127.0.0.1/"):
            body = {"external_id": f"U-{uuid.uuid4().hex[:6]}", "title": "t", "text": protocol_text,
                    "callback_url": url}
            r = client.post("/v1/protocols", json=body, headers=pg_stack.lims)
            assert r.status_code == 422, (url, r.text)
            assert r.json()["code"] in ("outbound_url_refused", "invalid_input"), url
            r = client.post("/v1/sim/evaluations", json={"policy_server_url": url, "tasks": ["t"], "episodes": 1},
                            headers=pg_stack.lims)
            assert r.status_code == 422, (url, r.text)
    # The test stacks' allowlist (loopback only) takes loopback and refuses the rest, unresolved.
    ok = pg_stack.client.post("/v1/protocols", json={"external_id": f"U-{uuid.uuid4().hex[:6]}", "title": "t",
                                                     "text": protocol_text, "callback_url": "http://127.0.0.1:9/h"},
                              headers=pg_stack.lims)
    assert ok.status_code == 201
