"""Every stage task is idempotent: re-delivering any of them (as a broker redelivery or a sweep
would) after the parse finished changes nothing - same revision count, no new events."""

from __future__ import annotations

import time

from protoact.store import tasknames
from protoact.store.outbox import OutgoingTask


def test_redelivered_stage_tasks_are_no_ops(stack, protocol_text):
    p = stack.create_protocol(protocol_text)
    pid = stack.start_parse(p["id"], notes="1. Use 10 mL PBS.")
    parse = stack.wait_parse(pid)
    assert parse["status"] == "succeeded", parse["error"]
    events = stack.client.get(f"/v1/parses/{pid}/events", headers=stack.lims).json()

    queue = stack.app.state.queue
    for name in tasknames.PARSE_STAGE_TASKS.values():
        for _ in range(2):
            queue.dispatch(OutgoingTask(name, {"parse_id": pid}))
    revs = stack.client.get(f"/v1/parses/{pid}/revisions", headers=stack.reviewer).json()
    for name in tasknames.REVISION_STAGE_TASKS.values():
        queue.dispatch(OutgoingTask(name, {"revision_id": revs[0]["id"]}))
    time.sleep(2.0)
    assert stack.client.get(f"/v1/parses/{pid}/events", headers=stack.lims).json() == events
    assert len(stack.client.get(f"/v1/parses/{pid}/revisions", headers=stack.reviewer).json()) == 1
    after = stack.client.get(f"/v1/parses/{pid}", headers=stack.lims).json()
    assert after["program"] == parse["program"] and after["attempts"] == parse["attempts"]
    assert "nothing to do" in stack.worker.logs()
