"""Without a broker, a request that must enqueue does not hang (finding 8): it answers 202, the
tasks wait in `pending_tasks`, and the sweep relays them once the worker can reach the broker."""

from __future__ import annotations

import re
import uuid

from fastapi.testclient import TestClient
from protoact.store.outbox import PendingTask
from protoact.store.parses.models import JobEvent
from protoact_api.app import create_app
from service_servers import free_port
from sqlalchemy import func, select


def test_batch_accepted_while_the_broker_is_down_then_relayed(pg_stack, example_texts):
    s = pg_stack
    dead = f"redis://127.0.0.1:{free_port()}/0"
    settings = s.api_settings(broker_url=dead, rate_limit_storage_url=s.broker_url)
    items = [{"external_id": f"DOWN-{uuid.uuid4().hex[:8]}", "title": str(i), "text": example_texts[i % len(example_texts)]}
             for i in range(20)]
    with TestClient(create_app(settings), raise_server_exceptions=False) as client:
        r = client.post("/v1/batches", json={"items": items}, headers=s.lims)
        assert r.status_code == 202, r.text
        assert client.get("/readyz").status_code == 503
    batch_id = r.json()["id"]
    body = s.wait_batch(batch_id, timeout=120)
    assert body["counts"]["succeeded"] == 20, body["counts"]
    parse_ids = [uuid.UUID(x["parse_id"]) for x in body["results"]]
    with s.app.state.database.unit_of_work() as uow:
        left = uow.session.scalar(select(func.count()).select_from(PendingTask))
        events = list(uow.session.scalars(select(JobEvent.kind).where(JobEvent.parse_id.in_(parse_ids))))
    assert left == 0
    # They came through the relay (the sweep logged them), not through the stale-job pass.
    relayed = [int(n) for n in re.findall(r"'relayed': (\d+)", s.worker.logs())]
    assert max(relayed, default=0) >= 20, relayed
    assert "swept" not in events
