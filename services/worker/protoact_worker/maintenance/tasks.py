"""The periodic sweep (celery beat, every PROTOACT_SWEEP_INTERVAL_S): relay tasks that were
committed while the broker was down, re-enqueue stages whose worker died (no heartbeat for
PROTOACT_STALE_AFTER_S) or whose message was lost, and callbacks / sim polls that stalled."""

from __future__ import annotations

import logging
from datetime import timedelta
from typing import Any

from protoact.store import outbox, tasknames
from protoact.store.db import utcnow
from protoact.store.parses.service import ParseService
from protoact.store.sim.service import SimService

from protoact_worker import runtime
from protoact_worker.celery_app import app
from protoact_worker.jobs import job_task
from protoact_worker.settings import get_settings

log = logging.getLogger("protoact.worker.sweep")


def queue_depth() -> int | None:
    """Messages waiting in the main queue (None: cannot tell)."""
    try:
        with app.connection_for_write() as conn:
            return int(conn.default_channel.client.llen(tasknames.QUEUE))
    except Exception:
        return None


@job_task(tasknames.SWEEP, queue=tasknames.MAINTENANCE_QUEUE)
def sweep_task(self: Any) -> str:
    s = get_settings()
    with runtime.unit_of_work() as uow:
        relayed = outbox.relay(uow.session, runtime.dispatch)
        uow.commit()
    depth = queue_depth()
    with runtime.unit_of_work() as uow:
        # Queued jobs nobody claimed are re-sent only when the queue is empty (their message was lost)
        # or after a long while: with a backlog they are most likely still waiting in it.
        counts = ParseService(uow.session, stale_after_s=s.stale_after_s).sweep(
            queued_before=utcnow() - timedelta(seconds=s.stale_after_s if not depth else s.stale_after_s * 15),
            callbacks_before=utcnow() - timedelta(seconds=s.stale_after_s + s.retry_backoff_max_s))
        counts["sim"] = SimService(uow.session).resend_stale(utcnow() - timedelta(seconds=s.stale_after_s))
        counts["relayed"] = relayed
        uow.commit()
    if any(counts.values()):
        log.warning("sweep re-enqueued %s (queue depth %s)", counts, depth)
    return str(counts)
