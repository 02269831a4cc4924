"""Hand a policy evaluation to sim_runner over HTTP (PROTOACT_SIM_RUNNER_URL) and poll it until it
finishes; the row in SQL mirrors the remote job."""

from __future__ import annotations

import logging
from datetime import timedelta
from typing import Any

import httpx
from protoact.store import tasknames
from protoact.store.db import utcnow
from protoact.store.sim.service import TERMINAL, SimService

from protoact_worker import runtime
from protoact_worker.celery_app import app
from protoact_worker.settings import get_settings

log = logging.getLogger("protoact.worker.sim")
TRANSIENT = (httpx.TransportError, httpx.TimeoutException)


def _retry_or_fail(task: Any, sim_id: str, exc: Exception) -> str:
    s = get_settings()
    if task.request.retries < s.backend_max_retries:
        raise task.retry(countdown=s.backend_retry_backoff_s * (2 ** task.request.retries), exc=exc)
    with runtime.unit_of_work() as uow:
        svc = SimService(uow.session)
        svc.fail(svc.get(sim_id), f"sim_runner unreachable at {s.sim_runner_url}: {exc}", code="sim_unreachable")
        uow.commit()
    return "failed"


@app.task(name=tasknames.SIM_SUBMIT, bind=True, acks_late=True, reject_on_worker_lost=True, max_retries=None)
def submit_sim_task(self: Any, *, sim_id: str) -> str:
    s = get_settings()
    with runtime.unit_of_work() as uow:
        row = SimService(uow.session).get(sim_id)
        if row.status != "queued" or row.remote_id:
            return "skipped"
        body = {"policy_server_url": row.policy_server_url, "tasks": row.tasks, "episodes": row.episodes,
                "seed": row.seed, "videos_per_task": s.sim_videos_per_task}
        uow.commit()
    try:
        resp = httpx.post(f"{s.sim_runner_url.rstrip('/')}/v1/evaluations", json=body, timeout=30)
    except TRANSIENT as exc:
        return _retry_or_fail(self, sim_id, exc)
    with runtime.unit_of_work() as uow:
        svc = SimService(uow.session)
        row = svc.get(sim_id)
        if row.remote_id:
            return "skipped"
        if resp.status_code >= 500:
            uow.commit()
            return _retry_or_fail(self, sim_id, RuntimeError(f"HTTP {resp.status_code}"))
        if resp.status_code not in (200, 201, 202) or "id" not in (resp.json() or {}):
            svc.fail(row, f"sim_runner refused the job: HTTP {resp.status_code}: {resp.text[:500]}",
                     code="sim_refused")
        else:
            svc.record_submitted(row, str(resp.json()["id"]), poll_in=s.sim_poll_interval_s)
        uow.commit()
    return "submitted"


@app.task(name=tasknames.SIM_POLL, bind=True, acks_late=True, reject_on_worker_lost=True, max_retries=None)
def poll_sim_task(self: Any, *, sim_id: str) -> str:
    s = get_settings()
    with runtime.unit_of_work() as uow:
        row = SimService(uow.session).get(sim_id)
        if row.status in TERMINAL or not row.remote_id:
            return "skipped"
        # A second poll chain (from a sweep) dies here instead of doubling the polling.
        if (utcnow() - row.updated_at).total_seconds() < s.sim_poll_interval_s * 0.5 and self.request.retries == 0:
            return "skipped"
        remote_id, created = row.remote_id, row.created_at
        uow.commit()
    try:
        resp = httpx.get(f"{s.sim_runner_url.rstrip('/')}/v1/evaluations/{remote_id}", timeout=30)
        resp.raise_for_status()
        remote = resp.json()
    except (httpx.HTTPError, ValueError) as exc:
        return _retry_or_fail(self, sim_id, exc)
    with runtime.unit_of_work() as uow:
        svc = SimService(uow.session)
        row = svc.get(sim_id)
        if row.status in TERMINAL:
            return "skipped"
        svc.record_remote(row, remote, poll_in=s.sim_poll_interval_s,
                          deadline=created + timedelta(seconds=s.sim_timeout_s))
        status = row.status
        uow.commit()
    return status
