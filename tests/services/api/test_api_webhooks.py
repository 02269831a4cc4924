"""Reviewer webhooks: signed notes -> RefineChecker on the latest revision -> ActSchema -> a new
revision; stale/bad signatures rejected with nothing stored; repeats acknowledged, not re-run."""

from __future__ import annotations

import json
import time
import uuid

from protoact.store.auth.service import sign


def _integration(stack) -> tuple[str, str]:
    name = f"review-{uuid.uuid4().hex[:6]}"
    r = stack.client.post("/v1/admin/integrations", json={"name": name}, headers=stack.admin)
    assert r.status_code == 201, r.text
    return name, r.json()["secret"]


def _send(stack, name, secret, body: dict, *, delivery=None, ts=None, signature=None):
    raw = json.dumps(body).encode()
    ts = str(int(time.time())) if ts is None else str(ts)
    headers = {"Content-Type": "application/json", "X-ProtoAct-Integration": name, "X-ProtoAct-Timestamp": ts,
               "X-ProtoAct-Delivery": delivery or uuid.uuid4().hex,
               "X-ProtoAct-Signature": signature or sign(secret, ts, raw)}
    return stack.client.post("/v1/webhooks/review-notes", content=raw, headers=headers)


def _parsed(stack, text):
    p = stack.create_protocol(text)
    parse = stack.wait_parse(stack.start_parse(p["id"]))
    assert parse["status"] == "succeeded", parse["error"]
    return parse


def _revision_count(stack, pid):
    return len(stack.client.get(f"/v1/parses/{pid}/revisions", headers=stack.reviewer).json())


def test_signed_notes_make_a_new_revision_with_diffs(stack, protocol_text):
    parse = _parsed(stack, protocol_text)
    name, secret = _integration(stack)
    r = _send(stack, name, secret, {"parse_id": parse["id"], "notes": "1. Centrifuge at 500 g for 5 min.",
                                    "author": "dr-who"}, delivery="d-1")
    assert r.status_code == 202, r.text
    assert r.json()["revision"] == 2 and r.json()["duplicate"] is False
    rev = stack.wait_revision(parse["id"], 2)
    assert rev["status"] == "succeeded", rev["error"]
    revs = stack.client.get(f"/v1/parses/{parse['id']}/revisions", headers=stack.reviewer).json()
    assert [x["number"] for x in revs] == [1, 2]
    second = revs[1]
    assert second["author"] == "dr-who" and second["kind"] == "review_notes" and second["base_number"] == 1
    assert second["note_outcomes"][0]["number"] == 1 and second["note_outcomes"][0]["outcome"]
    assert second["diff"]["against"] == 1
    assert isinstance(second["diff"]["y1"], str) and isinstance(second["diff"]["program"], str)
    if second["y1"] != revs[0]["y1"]:
        assert second["diff"]["y1"].startswith("--- revision 1/y1")
    current = stack.client.get(f"/v1/parses/{parse['id']}", headers=stack.lims).json()
    assert current["revision"] == 2 and current["program"] == second["program"]

    # The same delivery again: acknowledged, nothing runs again.
    again = _send(stack, name, secret, {"parse_id": parse["id"], "notes": "1. Centrifuge at 500 g for 5 min."},
                  delivery="d-1")
    assert again.status_code == 200 and again.json()["duplicate"] is True and again.json()["revision"] == 2
    time.sleep(0.5)
    assert _revision_count(stack, parse["id"]) == 2


def test_bad_signature_and_stale_timestamp_are_401_and_store_nothing(pg_stack, protocol_text):
    stack = pg_stack
    parse = _parsed(stack, protocol_text)
    name, secret = _integration(stack)
    body = {"parse_id": parse["id"], "notes": "1. Use 10 mL PBS."}
    bad = _send(stack, name, secret, body, signature="sha256=" + "0" * 64)
    stale = _send(stack, name, secret, body, ts=int(time.time()) - 3600,
                  signature=sign(secret, str(int(time.time()) - 3600), json.dumps(body).encode()))
    unknown = _send(stack, "nobody", secret, body)
    wrong_secret = _send(stack, name, "not-the-secret", body)
    for r in (bad, stale, unknown, wrong_secret):
        assert r.status_code == 401, r.text
        assert r.headers["content-type"] == "application/problem+json" and r.json()["code"] == "unauthorized"
    assert "stale" in stale.json()["detail"]
    assert _revision_count(stack, parse["id"]) == 1


def test_reviewer_edits_program_and_y1(pg_stack, protocol_text):
    stack = pg_stack
    parse = _parsed(stack, protocol_text)
    program = parse["program"]
    program["stages"][0]["subtasks"] = program["stages"][0]["subtasks"][:1]
    r = stack.client.post(f"/v1/parses/{parse['id']}/revisions",
                          json={"author": "ann", "program": program, "notes": "trimmed"}, headers=stack.reviewer)
    assert r.status_code == 201, r.text
    assert r.json()["number"] == 2 and r.json()["status"] == "succeeded"

    bad = {"stages": [{"monitor": [], "subtasks": [{"action": "teleport"}]}]}
    r = stack.client.post(f"/v1/parses/{parse['id']}/revisions", json={"author": "ann", "program": bad},
                          headers=stack.reviewer)
    assert r.status_code == 422 and r.json()["code"] == "schema_violation"
    assert any(e["pointer"].startswith("/program/stages/0") for e in r.json()["errors"])

    r = stack.client.post(f"/v1/parses/{parse['id']}/revisions", json={"author": "ann", "y1": "not an IR"},
                          headers=stack.reviewer)
    assert r.status_code == 422, r.text

    r = stack.client.post(f"/v1/parses/{parse['id']}/revisions", json={"author": "ann", "y1": parse["y1"]},
                          headers=stack.reviewer)
    assert r.status_code == 202, r.text
    rev = stack.wait_revision(parse["id"], 3)
    assert rev["status"] == "succeeded" and rev["kind"] == "edited_y1"
    assert _revision_count(stack, parse["id"]) == 3
    # A LIMS key may read but not edit.
    r = stack.client.post(f"/v1/parses/{parse['id']}/revisions", json={"author": "x", "y1": parse["y1"]},
                          headers=stack.lims)
    assert r.status_code == 403
