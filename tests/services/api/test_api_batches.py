"""Batches: 50 protocols through the real worker; a bad item never fails the others."""

from __future__ import annotations

import uuid


def _items(texts, n):
    return [{"external_id": f"B-{uuid.uuid4().hex[:8]}", "title": f"item {i}", "text": texts[i % len(texts)]}
            for i in range(n)]


def test_batch_of_50_all_succeed(stack, example_texts):
    r = stack.client.post("/v1/batches", json={"name": "fifty", "items": _items(example_texts, 50)},
                          headers=stack.lims)
    assert r.status_code == 202, r.text
    assert r.json()["accepted"] == 50 and r.json()["rejected"] == []
    assert r.headers["Location"] == f"/v1/batches/{r.json()['id']}"
    body = stack.wait_batch(r.json()["id"])
    failures = [(x["index"], x["error"]) for x in body["results"] if x.get("status") != "succeeded"]
    assert body["counts"] == {"queued": 0, "running": 0, "succeeded": 50, "failed": 0, "rejected": 0}, failures
    assert len(body["results"]) == 50 and all(x["program"] for x in body["results"])
    assert [x["index"] for x in body["results"]] == list(range(50))


def test_one_bad_item_never_fails_the_others(pg_stack, protocol_text):
    stack = pg_stack
    existing = stack.create_protocol(protocol_text)
    items = [{"protocol_id": existing["id"]},
             {"protocol_id": str(uuid.uuid4())},  # unknown
             {"external_id": "E-1", "text": "   "},  # empty text
             {"external_id": "E-2", "title": "big", "text": "x" * 1_000_001},  # over the text limit
             {"external_id": "E-3", "title": "ok", "text": protocol_text}]
    r = stack.client.post("/v1/batches", json={"items": items}, headers=stack.lims)
    assert r.status_code == 202, r.text
    rejected = {x["index"]: x for x in r.json()["rejected"]}
    assert set(rejected) == {1, 2, 3}
    assert rejected[1]["status"] == 404 and rejected[3]["status"] == 413
    assert rejected[3]["instance"] == "/items/3"
    body = stack.wait_batch(r.json()["id"])
    assert body["counts"]["succeeded"] == 2 and body["counts"]["rejected"] == 3
    assert body["done"] is True


def test_batch_items_are_validated_with_pointers(pg_stack):
    r = pg_stack.client.post("/v1/batches", json={"items": [{"title": "no text"}]}, headers=pg_stack.lims)
    assert r.status_code == 422
    assert r.json()["errors"][0]["pointer"].startswith("/items/0")
