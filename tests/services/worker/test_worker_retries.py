"""Transient backend errors are retried with backoff, then recorded as the parse's reason. The
paid LLM API cannot be reached from here, so it is stood in for by a real loopback HTTP server that
answers 503 (test double for an unreachable paid API, named so)."""

from __future__ import annotations

import pytest
from service_servers import LoopbackHTTPServer


@pytest.fixture
def llm_503_stand_in(pg_stack):
    with LoopbackHTTPServer(lambda req: (503, {"error": {"message": "overloaded"}})) as srv:
        worker = pg_stack.worker
        worker.stop()
        extra = {"PROTOACT_LLM_BASE_URL": f"{srv.url}/v1", "PROTOACT_LLM_MODEL": "stand-in",
                 "PROTOACT_LLM_MAX_RETRIES": "0"}
        worker.env.update(extra)
        worker.start()
        try:
            yield pg_stack, srv
        finally:
            worker.stop()
            for k in extra:
                worker.env.pop(k, None)
            worker.start()


def test_transient_backend_error_retried_with_backoff_then_failed(llm_503_stand_in, protocol_text):
    stack, srv = llm_503_stand_in
    p = stack.create_protocol(protocol_text)
    pid = stack.start_parse(p["id"], backend="openai")
    parse = stack.wait_parse(pid, timeout=60)
    assert parse["status"] == "failed"
    assert parse["error"]["code"] == "backend_transient" and parse["error"]["stage"] == "proto_rag"
    assert parse["attempts"] == 3  # first try + PROTOACT_BACKEND_MAX_RETRIES=2
    events = stack.client.get(f"/v1/parses/{pid}/events", headers=stack.lims).json()
    assert [e["kind"] for e in events].count("retry") == 2
    assert len([r for r in srv.requests if r["path"].endswith("/chat/completions")]) == 3
