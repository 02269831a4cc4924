"""Values neither database can store are refused with a 422 (and a pointer) before anything is
written, on both databases, and reads keep working for everyone (finding 1, finding 7)."""

from __future__ import annotations

import uuid

import pytest


def _deep(levels: int) -> str:
    return '{"a":' * levels + "1" + "}" * levels


BAD_BODIES = {
    "metadata nested 300 levels": lambda ext: f'{{"external_id":"{ext}","title":"t","text":"Mix well.","metadata":{_deep(300)}}}',
    "lone surrogate in metadata": lambda ext: f'{{"external_id":"{ext}","title":"t","text":"Mix well.","metadata":{{"x":"\\ud800"}}}}',
    "lone surrogate in text": lambda ext: f'{{"external_id":"{ext}","title":"t","text":"Mix \\udfff well."}}',
    "NUL in title": lambda ext: f'{{"external_id":"{ext}","title":"a\\u0000b","text":"Mix well."}}',
    "NUL in a metadata key": lambda ext: f'{{"external_id":"{ext}","title":"t","text":"Mix well.","metadata":{{"k\\u0000":1}}}}',
    "NaN in metadata": lambda ext: f'{{"external_id":"{ext}","title":"t","text":"Mix well.","metadata":{{"x":NaN}}}}',
    "Infinity in metadata": lambda ext: f'{{"external_id":"{ext}","title":"t","text":"Mix well.","metadata":{{"x":-Infinity}}}}',
    "integer past 64 bits": lambda ext: f'{{"external_id":"{ext}","title":"t","text":"Mix well.","metadata":{{"x":{2**64}}}}}',
}


@pytest.mark.parametrize("case", sorted(BAD_BODIES))
def test_unstorable_protocol_is_422_and_reads_keep_working(stack, case):
    ext = f"BAD-{uuid.uuid4().hex[:8]}"
    r = stack.client.post("/v1/protocols", content=BAD_BODIES[case](ext).encode(),
                          headers={**stack.lims, "Content-Type": "application/json"})
    assert r.status_code == 422, (case, r.text)
    assert r.headers["content-type"] == "application/problem+json"
    assert r.json()["errors"][0]["pointer"].startswith(("/metadata", "/text", "/title"))
    listed = stack.client.get("/v1/protocols", params={"external_id": ext}, headers=stack.lims)
    assert listed.status_code == 200 and listed.json()["total"] == 0
    assert stack.client.get("/v1/protocols", headers=stack.lims).status_code == 200


def test_out_of_range_numbers_and_nul_queries_are_422(stack):
    assert stack.client.get("/v1/protocols", params={"offset": 2**63}, headers=stack.lims).status_code == 422
    r = stack.client.get("/v1/protocols", params={"title": "a\x00b"}, headers=stack.lims)
    assert r.status_code == 422 and r.json()["code"] == "invalid_input"
    for seed in (2**63, 2**31, -1):
        r = stack.client.post("/v1/sim/evaluations", json={"policy_server_url": "http://127.0.0.1:9",
                                                           "tasks": ["tube_pickup"], "episodes": 1, "seed": seed},
                              headers=stack.lims)
        assert r.status_code == 422, (seed, r.text)
    r = stack.client.post("/v1/sim/evaluations", content=b'{"policy_server_url": "http://127.0.0.1:9", '
                                                         b'"tasks": ["\\ud800"], "episodes": 1}',
                          headers={**stack.lims, "Content-Type": "application/json"})
    assert r.status_code == 422 and r.json()["errors"][0]["pointer"] == "/tasks/0"


def test_a_row_stored_before_the_checks_does_not_break_reads(stack, protocol_text):
    """Rows written by an older version (here: straight through the store, bypassing the checks)
    are served, escaped, instead of a 500 for everyone."""
    from protoact.store.auth.models import DEFAULT_TENANT_ID
    from protoact.store.protocols.models import Protocol
    from protoact.store.protocols.service import text_hash

    ext = f"OLD-{uuid.uuid4().hex[:8]}"
    with stack.app.state.database.unit_of_work() as uow:
        row = Protocol(tenant_id=DEFAULT_TENANT_ID, external_id=ext, title="old", text=protocol_text,
                       text_sha256=text_hash(protocol_text), meta={"note": "\ud800"})
        uow.session.add(row)
        uow.commit()
    listed = stack.client.get("/v1/protocols", params={"external_id": ext}, headers=stack.lims)
    assert listed.status_code == 200, listed.text
    assert listed.json()["items"][0]["metadata"] == {"note": "\ud800"}  # JSON-escaped, as stored
    assert stack.client.get(f"/v1/protocols/{row.id}", headers=stack.lims).status_code == 200


def test_idempotent_recreate_with_different_fields_is_409(pg_stack, protocol_text):
    s = pg_stack
    body = {"external_id": f"IDEM-{uuid.uuid4().hex[:6]}", "title": "first", "text": protocol_text}
    first = s.client.post("/v1/protocols", json=body, headers=s.lims)
    assert first.status_code == 201
    assert s.client.post("/v1/protocols", json=body, headers=s.lims).status_code == 200
    r = s.client.post("/v1/protocols", json={**body, "title": "second"}, headers=s.lims)
    assert r.status_code == 409 and r.json()["errors"][0]["pointer"] == "/title"
    assert s.client.get(f"/v1/protocols/{first.json()['id']}", headers=s.lims).json()["title"] == "first"
