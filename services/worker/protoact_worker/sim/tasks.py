"""Hand a policy evaluation to sim_runner over HTTP (PROTOACT_SIM_RUNNER_URL) and poll it until it
finishes; the row in SQL mirrors the remote job. The policy server URL is checked against the
outbound policy again (resolved now) before it is handed on; sim_runner is the one that calls it."""

from __future__ import annotations

import logging
from datetime import timedelta
from typing import Any

import httpx
from protoact.errors import TransientBackendError
from protoact.outbound import OutboundPolicy
from protoact.store import tasknames
from protoact.store.db import utcnow
from protoact.store.sim.service import TERMINAL, SimService, code_of

from protoact_worker import runtime
from protoact_worker.jobs import job_task
from protoact_worker.settings import get_settings

log = logging.getLogger("protoact.worker.sim")


def _give_up(ids: dict[str, Any], problem: dict[str, Any]) -> None:
    s = get_settings()
    detail = str(problem.get("detail") or "sim evaluation failed")
    # Retries ran out on a network error or a 5xx: say that sim_runner could not be reached.
    unreachable = problem.get("code") == "backend_transient" or detail.split(":", 1)[0] in _NETWORK_ERRORS
    with runtime.unit_of_work() as uow:
        svc = SimService(uow.session)
        row = svc.get(ids["sim_id"])
        if row.status not in TERMINAL:
            if unreachable:
                svc.fail(row, f"sim_runner unreachable at {s.sim_runner_url}: {detail}", code="sim_unreachable")
            else:
                svc.fail(row, detail, code=str(problem.get("code") or "sim_failed"))
        uow.commit()


_NETWORK_ERRORS = {name for name in dir(httpx) if name.endswith(("Error", "Timeout"))}


def _runner(path: str) -> str:
    return f"{get_settings().sim_runner_url.rstrip('/')}{path}"


@job_task(tasknames.SIM_SUBMIT, give_up=_give_up)
def submit_sim_task(self: Any, *, sim_id: str) -> str:
    s = get_settings()
    with runtime.unit_of_work() as uow:
        row = SimService(uow.session).get(sim_id)
        if row.status != "queued" or row.remote_id:
            return "skipped"
        body = {"policy_server_url": row.policy_server_url, "tasks": row.tasks, "episodes": row.episodes,
                "seed": row.seed, "videos_per_task": s.sim_videos_per_task}
        uow.commit()
    OutboundPolicy.from_settings(s).check(body["policy_server_url"], resolve=True, pointer="/policy_server_url")
    resp = httpx.post(_runner("/v1/evaluations"), json=body, timeout=30, follow_redirects=False)
    if resp.status_code >= 500:
        raise TransientBackendError(f"sim_runner answered HTTP {resp.status_code}")
    with runtime.unit_of_work() as uow:
        svc = SimService(uow.session)
        row = svc.get(sim_id)
        if row.remote_id:
            return "skipped"
        remote = _json(resp)
        if resp.status_code not in (200, 201, 202) or "id" not in remote:
            # sim_runner answers RFC 9457 problem details: keep its code and detail.
            svc.fail(row, f"sim_runner refused the job: {remote.get('detail') or resp.text[:500]}",
                     code=code_of(remote) if remote.get("type") else "sim_refused",
                     status=int(remote.get("status") or resp.status_code), title=remote.get("title") or "Refused")
        else:
            svc.record_submitted(row, str(remote["id"]), poll_in=s.sim_poll_interval_s)
        uow.commit()
    return "submitted"


def _json(resp: httpx.Response) -> dict[str, Any]:
    try:
        data = resp.json()
    except ValueError:
        return {}
    return data if isinstance(data, dict) else {}


@job_task(tasknames.SIM_POLL, give_up=_give_up)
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
    resp = httpx.get(_runner(f"/v1/evaluations/{remote_id}"), timeout=30, follow_redirects=False)
    if resp.status_code >= 500:
        raise TransientBackendError(f"sim_runner answered HTTP {resp.status_code}")
    if resp.status_code != 200:
        raise TransientBackendError(f"sim_runner answered HTTP {resp.status_code} for job {remote_id}")
    with runtime.unit_of_work() as uow:
        svc = SimService(uow.session)
        row = svc.get(sim_id)
        if row.status in TERMINAL:
            return "skipped"
        svc.record_remote(row, _json(resp), poll_in=s.sim_poll_interval_s,
                          deadline=created + timedelta(seconds=s.sim_timeout_s))
        status = row.status
        uow.commit()
    return status
