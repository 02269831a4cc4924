"""Protocols over REST, and the bad-input contract: 401/403, 404, 413, 415, 422 with pointers,
every error an RFC 9457 problem."""

from __future__ import annotations

import json
import uuid


def _problem(r, status):
    assert r.status_code == status, r.text
    assert r.headers["content-type"] == "application/problem+json"
    body = r.json()
    assert body["status"] == status and body["type"].startswith("https://") and body["title"] and body["detail"]
    return body


def test_create_is_idempotent_on_external_id_and_text(pg_stack, protocol_text):
    s = pg_stack
    ext = f"LIMS-{uuid.uuid4().hex[:6]}"
    body = {"external_id": ext, "title": "Passage", "text": protocol_text, "metadata": {"lab": "B2"}}
    a = s.client.post("/v1/protocols", json=body, headers=s.lims)
    assert a.status_code == 201 and a.headers["Location"] == f"/v1/protocols/{a.json()['id']}"
    b = s.client.post("/v1/protocols", json=body, headers=s.lims)
    assert b.status_code == 200 and b.json()["id"] == a.json()["id"]
    c = s.client.post("/v1/protocols", json={**body, "text": protocol_text + " Repeat."}, headers=s.lims)
    assert c.status_code == 201 and c.json()["id"] != a.json()["id"]
    got = s.client.get(f"/v1/protocols/{a.json()['id']}", headers=s.lims).json()
    assert got["text"] == protocol_text and got["metadata"] == {"lab": "B2"}


def test_list_filters_and_pagination(pg_stack, protocol_text):
    s = pg_stack
    ext = f"PAGE-{uuid.uuid4().hex[:6]}"
    ids = [s.create_protocol(f"{protocol_text} v{i}", external_id=ext)["id"] for i in range(5)]
    page1 = s.client.get("/v1/protocols", params={"external_id": ext, "limit": 2}, headers=s.lims).json()
    assert page1["total"] == 5 and len(page1["items"]) == 2 and page1["next_offset"] == 2
    seen = [p["id"] for p in page1["items"]]
    offset = page1["next_offset"]
    while offset is not None:
        page = s.client.get("/v1/protocols", params={"external_id": ext, "limit": 2, "offset": offset},
                            headers=s.lims).json()
        seen += [p["id"] for p in page["items"]]
        offset = page["next_offset"]
    assert sorted(seen) == sorted(ids)
    assert all("text" not in p or p["text"] is None for p in page1["items"])
    r = s.client.get("/v1/protocols", params={"limit": 0}, headers=s.lims)
    assert _problem(r, 422)["errors"][0]["pointer"] == "#query:/limit"


def test_auth_401_and_403(pg_stack, protocol_text):
    s = pg_stack
    body = {"external_id": "A", "title": "t", "text": protocol_text}
    _problem(s.client.post("/v1/protocols", json=body), 401)
    _problem(s.client.post("/v1/protocols", json=body, headers=s.h("pak_wrong")), 401)
    _problem(s.client.post("/v1/protocols", json=body, headers=s.reviewer), 403)
    _problem(s.client.post("/v1/admin/api-keys", json={"name": "x", "scopes": ["lims"]}, headers=s.lims), 403)
    # Keys are stored hashed, never as given.
    from protoact.store.auth.models import ApiKey
    from sqlalchemy import select

    with s.app.state.database.unit_of_work() as uow:
        hashes = list(uow.session.scalars(select(ApiKey.key_hash)))
    assert s.lims_key not in hashes and all(len(h) == 64 for h in hashes)
    # A revoked key stops working.
    key = s.create_key("temp", ["lims"])
    kid = next(k for k in s.client.get("/v1/admin/api-keys", headers=s.admin).json() if k["name"] == "temp")["id"]
    assert s.client.delete(f"/v1/admin/api-keys/{kid}", headers=s.admin).status_code == 200
    _problem(s.client.get("/v1/protocols", headers=s.h(key)), 401)


def test_bad_input_413_415_422_404(pg_stack, protocol_text):
    s = pg_stack
    big = {"external_id": "BIG", "title": "t", "text": "a" * 1_000_001}
    assert _problem(s.client.post("/v1/protocols", json=big, headers=s.lims), 413)["errors"][0]["pointer"] == "/text"
    huge = b'{"external_id": "H", "title": "t", "text": "' + b"a" * 17_000_000 + b'"}'
    _problem(s.client.post("/v1/protocols", content=huge, headers={**s.lims, "Content-Type": "application/json"}), 413)
    _problem(s.client.post("/v1/protocols", content=b"external_id=x", headers={
        **s.lims, "Content-Type": "application/x-www-form-urlencoded"}), 415)
    bad = _problem(s.client.post("/v1/protocols", content=b'{"external_id": "x", ', headers={
        **s.lims, "Content-Type": "application/json"}), 422)
    assert bad["errors"][0]["type"] == "json_invalid"
    missing = _problem(s.client.post("/v1/protocols", json={"external_id": "", "title": "t", "metadata": []},
                                     headers=s.lims), 422)
    pointers = {e["pointer"] for e in missing["errors"]}
    assert {"/external_id", "/text", "/metadata"} <= pointers
    _problem(s.client.post("/v1/protocols", json={"external_id": "x", "title": "t", "text": protocol_text,
                                                  "callback_url": "not a url"}, headers=s.lims), 422)
    _problem(s.client.get(f"/v1/protocols/{uuid.uuid4()}", headers=s.lims), 404)
    _problem(s.client.post(f"/v1/protocols/{uuid.uuid4()}/parses", json={}, headers=s.lims), 404)
    p = s.create_protocol(protocol_text)
    r = _problem(s.client.post(f"/v1/protocols/{p['id']}/parses", json={"backend": "gpt-9"}, headers=s.lims), 422)
    assert r["errors"][0]["pointer"] == "/backend"
    _problem(s.client.get("/v1/no-such-route", headers=s.lims), 404)
    assert json.loads(s.client.get("/openapi.json").text)["info"]["title"] == "ProtoAct"
