"""A finished parse POSTs a Standard Webhooks-signed callback to the protocol's callback URL, retried
with backoff (receiver: a real HTTP server on loopback that fails twice, then accepts)."""

from __future__ import annotations

import time

from service_servers import CALLBACK_SECRET, LoopbackHTTPServer
from standardwebhooks import Webhook


def test_signed_callback_retried_until_accepted_on_loopback_receiver(pg_stack, protocol_text):
    calls = {"n": 0}

    def receiver(req):
        calls["n"] += 1
        return (500, {"error": "busy"}) if calls["n"] <= 2 else (200, {"ok": True})

    with LoopbackHTTPServer(receiver) as srv:
        p = pg_stack.create_protocol(protocol_text, callback_url=f"{srv.url}/lims/hook")
        pid = pg_stack.start_parse(p["id"])
        assert pg_stack.wait_parse(pid)["status"] == "succeeded"
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and calls["n"] < 3:
            time.sleep(0.1)
        time.sleep(0.5)
    assert calls["n"] == 3, "expected two failures and one accepted delivery"
    bodies = [r["body"] for r in srv.requests]
    assert len(set(bodies)) == 1
    last = srv.requests[-1]
    headers = {k.lower(): v for k, v in last["headers"].items()}
    # A stock Standard Webhooks verifier accepts it; the id is the same on every retry.
    payload = Webhook(CALLBACK_SECRET).verify(last["body"], headers)
    assert payload["event"] == "parse.succeeded" and payload["parse_id"] == pid and payload["revision_number"] == 1
    assert last["path"] == "/lims/hook" and headers["webhook-id"] == payload["delivery_id"]
    assert len({r["headers"].get("webhook-id") for r in srv.requests}) == 1
