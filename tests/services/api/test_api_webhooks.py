"""Reviewer webhooks (Standard Webhooks): signed notes -> RefineChecker on the latest revision ->
ActSchema -> a new revision; a stale, future, malformed or wrongly signed request is refused with
nothing stored, and the refusal does not tell which integrations exist; a replay is acknowledged,
never run again; a rotated secret keeps working for its grace period."""

from __future__ import annotations

import json
import time
import uuid
from datetime import UTC, datetime

from standardwebhooks import Webhook


def _integration(stack) -> tuple[str, str]:
    r = stack.client.post("/v1/admin/integrations", json={"name": f"review-{uuid.uuid4().hex[:6]}"},
                          headers=stack.admin)
    assert r.status_code == 201, r.text
    assert r.json()["secret"].startswith("whsec_")
    assert r.json()["webhook_path"] == f"/v1/webhooks/{r.json()['id']}/review-notes"
    return r.json()["id"], r.json()["secret"]


def _signed(secret: str, msg_id: str, ts: int, raw: bytes) -> str:
    """What any stock Standard Webhooks sender computes."""
    return Webhook(secret).sign(msg_id, datetime.fromtimestamp(ts, tz=UTC), raw)


def _send(stack, integration_id, secret, body: dict, *, delivery=None, ts=None, signature=None, headers=None):
    raw = json.dumps(body).encode()
    msg_id = delivery or f"msg_{uuid.uuid4().hex}"
    ts = int(time.time()) if ts is None else ts
    sent = {"Content-Type": "application/json", "webhook-id": msg_id, "webhook-timestamp": str(ts),
            "webhook-signature": signature or _signed(secret, msg_id, int(ts) if str(ts).isdigit() else 0, raw),
            **(headers or {})}
    return stack.client.post(f"/v1/webhooks/{integration_id}/review-notes", content=raw, headers=sent)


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


def test_refused_requests_are_401_store_nothing_and_do_not_name_integrations(pg_stack, protocol_text):
    stack = pg_stack
    parse = _parsed(stack, protocol_text)
    iid, secret = _integration(stack)
    body = {"parse_id": parse["id"], "notes": "1. Use 10 mL PBS."}
    now = int(time.time())
    raw = json.dumps(body).encode()
    refused = {
        "bad signature": _send(stack, iid, secret, body, signature="v1," + "A" * 44),
        "stale": _send(stack, iid, secret, body, ts=now - 3600),
        "future": _send(stack, iid, secret, body, ts=now + 3600),
        "non-canonical timestamp": _send(stack, iid, secret, body, ts=f"{now}.0",
                                         signature=_signed(secret, "m-1", now, raw), delivery="m-1"),
        "unknown integration": _send(stack, str(uuid.uuid4()), secret, body),
        "not a uuid": _send(stack, "nobody", secret, body),
        "wrong secret": _send(stack, iid, "whsec_" + "QUJD" * 8, body),
        "non-ASCII signature": _send(stack, iid, secret, body, signature="v1,été".encode()),
        "id too long": _send(stack, iid, secret, body, delivery="x" * 201),
        "old X-ProtoAct headers only": stack.client.post(f"/v1/webhooks/{iid}/review-notes", content=raw, headers={
            "Content-Type": "application/json", "X-ProtoAct-Timestamp": str(now), "X-ProtoAct-Signature": "sha256=00"}),
    }
    for why, r in refused.items():
        assert r.status_code == 401, (why, r.text)
        assert r.headers["content-type"] == "application/problem+json" and r.json()["code"] == "unauthorized", why
    assert "stale" in refused["stale"].json()["detail"] and "future" in refused["future"].json()["detail"]
    # Unknown integrations and bad signatures read the same: names and ids cannot be probed.
    same = {refused[k].json()["detail"] for k in ("bad signature", "unknown integration", "not a uuid", "wrong secret")}
    assert len(same) == 1, same
    assert _revision_count(stack, parse["id"]) == 1


def test_a_replayed_request_never_makes_a_second_revision(pg_stack, protocol_text):
    stack = pg_stack
    parse = _parsed(stack, protocol_text)
    iid, secret = _integration(stack)
    body = {"parse_id": parse["id"], "notes": "1. Use 10 mL PBS."}
    raw = json.dumps(body).encode()
    ts = int(time.time())
    first = _send(stack, iid, secret, body, delivery="msg-replay", ts=ts)
    assert first.status_code == 202, first.text
    headers = {"Content-Type": "application/json", "webhook-id": "msg-replay", "webhook-timestamp": str(ts),
               "webhook-signature": _signed(secret, "msg-replay", ts, raw)}
    # The captured request, replayed as is: a duplicate. With a new id: the signature no longer matches.
    same = stack.client.post(f"/v1/webhooks/{iid}/review-notes", content=raw, headers=headers)
    assert same.status_code == 200 and same.json()["duplicate"] is True
    other_id = stack.client.post(f"/v1/webhooks/{iid}/review-notes", content=raw,
                                 headers={**headers, "webhook-id": "msg-replay-2"})
    assert other_id.status_code == 401
    stack.wait_revision(parse["id"], 2)
    assert _revision_count(stack, parse["id"]) == 2


def test_rotated_secret_keeps_working_during_its_grace_period(pg_stack, protocol_text):
    stack = pg_stack
    parse = _parsed(stack, protocol_text)
    iid, old = _integration(stack)
    r = stack.client.post(f"/v1/admin/integrations/{iid}/rotate-secret", headers=stack.admin)
    assert r.status_code == 200, r.text
    new = r.json()["secret"]
    assert new != old and r.json()["previous_secret_expires_at"]
    body = {"parse_id": parse["id"], "notes": "1. Use 10 mL PBS."}
    assert _send(stack, iid, old, body).status_code == 202
    assert _send(stack, iid, new, {**body, "notes": "1. Use 12 mL PBS."}).status_code == 202
    other = stack.new_tenant()
    assert stack.client.post(f"/v1/admin/integrations/{iid}/rotate-secret",
                             headers=stack.h(other["admin"])).status_code == 404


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
