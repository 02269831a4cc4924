"""The periodic sweep (celery beat): re-enqueue jobs left running by a dead worker, or whose
enqueue was lost, and callbacks / sim polls that stalled."""

from __future__ import annotations

import logging
from datetime import timedelta
from typing import Any

from protoact.store import tasknames
from protoact.store.db import utcnow
from protoact.store.parses.service import ParseService
from protoact.store.sim.service import SimService

from protoact_worker import runtime
from protoact_worker.celery_app import app
from protoact_worker.settings import get_settings

log = logging.getLogger("protoact.worker.sweep")


@app.task(name=tasknames.SWEEP, acks_late=True, ignore_result=False)
def sweep_task() -> dict[str, Any]:
    s = get_settings()
    with runtime.unit_of_work() as uow:
        counts = ParseService(uow.session, stale_after_s=s.stale_after_s).sweep()
        counts["sim"] = SimService(uow.session).resend_stale(utcnow() - timedelta(seconds=s.stale_after_s))
        uow.commit()
    if any(counts.values()):
        log.warning("sweep re-enqueued %s", counts)
    return counts
