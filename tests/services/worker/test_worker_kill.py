"""`kill -9` of the worker (main process, pool children and beat) in the middle of a batch, then a
restart: every item finishes exactly once - none lost, no duplicate revisions."""

from __future__ import annotations

import time
import uuid

from protoact.store.parses.models import JobEvent, Revision
from sqlalchemy import func, select


def test_kill_9_mid_batch_then_restart_finishes_every_item_exactly_once(pg_stack, example_texts):
    stack = pg_stack
    n = 120
    items = [{"external_id": f"K-{uuid.uuid4().hex[:8]}", "title": f"k{i}", "text": example_texts[i % len(example_texts)]}
             for i in range(n)]
    r = stack.client.post("/v1/batches", json={"items": items}, headers=stack.lims)
    assert r.status_code == 202
    batch_id = r.json()["id"]

    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        counts = stack.client.get(f"/v1/batches/{batch_id}", headers=stack.lims).json()["counts"]
        if counts["succeeded"] >= 5:
            break
        time.sleep(0.05)
    stack.worker.kill9()
    killed_at = stack.client.get(f"/v1/batches/{batch_id}", headers=stack.lims).json()["counts"]
    assert killed_at["succeeded"] < n, "the batch finished before the kill; nothing was tested"

    stack.worker.start()
    body = stack.wait_batch(batch_id, timeout=180)
    assert body["counts"]["succeeded"] == n, body["counts"]
    assert body["counts"]["failed"] == 0, [x["error"] for x in body["results"] if x["error"]]

    parse_ids = [uuid.UUID(x["parse_id"]) for x in body["results"]]
    with stack.app.state.database.unit_of_work() as uow:
        revisions = dict(uow.session.execute(
            select(Revision.parse_id, func.count()).where(Revision.parse_id.in_(parse_ids))
            .group_by(Revision.parse_id)).all())
        succeeded = dict(uow.session.execute(
            select(JobEvent.parse_id, func.count()).where(JobEvent.parse_id.in_(parse_ids),
                                                          JobEvent.kind == "succeeded")
            .group_by(JobEvent.parse_id)).all())
        swept = uow.session.scalar(select(func.count()).select_from(JobEvent).where(
            JobEvent.parse_id.in_(parse_ids), JobEvent.kind == "swept"))
    assert all(revisions.get(p) == 1 for p in parse_ids), "a parse has no revision or more than one"
    assert all(succeeded.get(p) == 1 for p in parse_ids), "a parse succeeded more than once"
    if killed_at["running"]:
        assert swept >= 1, "stages held by the killed worker were recovered without the sweep?"
    print(f"killed at {killed_at}; sweeps re-enqueued {swept} stage(s)")
