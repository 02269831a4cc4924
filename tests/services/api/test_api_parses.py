"""End to end through the real API, a real worker, Redis and the database: create, parse, poll,
fetch the program."""

from __future__ import annotations

from protoact.action_space import validate_program


def test_create_parse_poll_and_fetch_program(stack, protocol_text):
    protocol = stack.create_protocol(protocol_text)
    r = stack.client.post(f"/v1/protocols/{protocol['id']}/parses", json={"backend": "rules"}, headers=stack.lims)
    assert r.status_code == 202
    assert r.headers["Location"] == f"/v1/parses/{r.json()['id']}"
    assert r.json()["status"] == "queued"

    parse = stack.wait_parse(r.json()["id"])
    assert parse["status"] == "succeeded", parse["error"]
    assert parse["backend"] == "rules" and parse["stage"] is None and parse["error"] is None
    assert parse["y0"].strip() and parse["y1"] == parse["y0"]
    assert parse["validation"] == {"valid": True, "violations": []}
    assert parse["revision"] == 1
    assert {"proto_rag_ms", "act_schema_ms", "total_ms", "queue_wait_ms"} <= set(parse["timings"])
    assert validate_program(parse["program"]) == []

    # The poll itself is conditional: the same state again is a bodiless 304.
    polled = stack.client.get(f"/v1/parses/{parse['id']}", headers=stack.lims)
    assert polled.json() == parse and polled.headers["ETag"]
    same = stack.client.get(f"/v1/parses/{parse['id']}", headers={**stack.lims, "If-None-Match": polled.headers["ETag"]})
    assert same.status_code == 304 and same.content == b""

    prog = stack.client.get(f"/v1/parses/{parse['id']}/program", headers=stack.lims)
    assert prog.status_code == 200 and prog.headers["content-type"].startswith("application/json")
    assert prog.json() == parse["program"]
    etag = prog.headers["ETag"]
    again = stack.client.get(f"/v1/parses/{parse['id']}/program", headers={**stack.lims, "If-None-Match": etag})
    assert again.status_code == 304 and again.headers["ETag"] == etag


def test_parse_with_notes_runs_refine_checker(stack, protocol_text):
    protocol = stack.create_protocol(protocol_text)
    pid = stack.start_parse(protocol["id"], notes="1. Centrifuge at 500 g instead of 300 g.")
    parse = stack.wait_parse(pid)
    assert parse["status"] == "succeeded", parse["error"]
    assert "refine_checker_ms" in parse["timings"]
    revs = stack.client.get(f"/v1/parses/{pid}/revisions", headers=stack.reviewer).json()
    assert len(revs) == 1 and revs[0]["kind"] == "pipeline"
    assert [n["number"] for n in revs[0]["note_outcomes"]] == [1]


def test_failed_parse_records_why(pg_stack, protocol_text):
    # The openai backend with no endpoint configured cannot run: the parse fails with the reason.
    protocol = pg_stack.create_protocol(protocol_text)
    pid = pg_stack.start_parse(protocol["id"], backend="openai")
    parse = pg_stack.wait_parse(pid)
    assert parse["status"] == "failed"
    assert parse["error"]["stage"] == "proto_rag"
    assert parse["error"]["detail"] and parse["error"]["status"] >= 400
    assert parse["program"] is None
    r = pg_stack.client.get(f"/v1/parses/{pid}/program", headers=pg_stack.lims)
    assert r.status_code == 409 and r.headers["content-type"] == "application/problem+json"


def test_unknown_parse_is_404_problem(pg_stack):
    for pid in ("00000000-0000-0000-0000-000000000000", "not-a-uuid"):
        r = pg_stack.client.get(f"/v1/parses/{pid}", headers=pg_stack.lims)
        assert r.status_code == 404
        assert r.json()["status"] == 404 and r.json()["code"] == "not_found"
