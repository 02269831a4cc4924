"""Policy evaluations on the simulated robot: the row mirrors sim_runner's job (the worker submits
it over HTTP and polls it)."""

from __future__ import annotations

import uuid
from datetime import datetime
from typing import Any

from sqlalchemy.orm import Session

from protoact.errors import InputError, NotFound
from protoact.store import outbox, tasknames
from protoact.store.auth.models import DEFAULT_TENANT_ID
from protoact.store.db import utcnow
from protoact.store.ids import parse_id as to_uuid
from protoact.store.sim.models import SimEvaluation
from protoact.store.sim.repository import SimRepository
from protoact.store.values import check_value

TERMINAL = ("succeeded", "failed")


def sim_problem(detail: str, *, code: str, status: int = 502, title: str = "Simulation failed") -> dict[str, Any]:
    return {"type": f"https://protoact.dev/problems/{code.replace('_', '-')}", "title": title, "status": status,
            "detail": detail, "code": code}


def code_of(problem: dict[str, Any]) -> str:
    """The problem's `code`; sim_runner bodies without one are named by their `type`'s last part."""
    if problem.get("code"):
        return str(problem["code"])
    slug = str(problem.get("type") or "").rstrip("/").rsplit("/", 1)[-1]
    return slug.replace("-", "_") or "sim_refused"


class SimService:
    def __init__(self, session: Session, tenant_id: uuid.UUID | None = None):
        self.session = session
        self.tenant_id = tenant_id
        self.repo = SimRepository(session)

    def create(self, *, policy_server_url: str, tasks: list[str], episodes: int, seed: int) -> SimEvaluation:
        if not tasks:
            raise InputError("tasks is empty", details=[{"pointer": "/tasks", "message": "at least one task"}])
        check_value({"policy_server_url": policy_server_url, "tasks": tasks, "episodes": episodes, "seed": seed},
                    what="the sim evaluation")
        row = SimEvaluation(tenant_id=self.tenant_id or DEFAULT_TENANT_ID, policy_server_url=policy_server_url, tasks=tasks, episodes=episodes, seed=seed,
                            status="queued", progress={"done": 0, "total": None})
        self.repo.add(row)
        outbox.enqueue(self.session, tasknames.SIM_SUBMIT, sim_id=row.id)
        return row

    def get(self, sim_id: str | uuid.UUID) -> SimEvaluation:
        row = self.repo.get(to_uuid(sim_id, "sim evaluation"))
        if row is None or (self.tenant_id is not None and row.tenant_id != self.tenant_id):
            raise NotFound(f"no sim evaluation {str(sim_id)!r}")
        return row

    def list(self, *, limit: int = 50, offset: int = 0) -> tuple[list[SimEvaluation], int]:
        return self.repo.list(tenant_id=self.tenant_id, limit=limit, offset=offset)

    def record_submitted(self, row: SimEvaluation, remote_id: str, poll_in: float) -> None:
        row.remote_id = remote_id
        row.status = "running"
        self.session.flush()
        outbox.enqueue(self.session, tasknames.SIM_POLL, sim_id=row.id, countdown=poll_in)

    def record_remote(self, row: SimEvaluation, remote: dict[str, Any], *, poll_in: float, deadline: datetime) -> None:
        status = remote.get("status")
        if status not in ("queued", "running", "succeeded", "failed"):
            self.fail(row, f"sim_runner answered an unknown status {status!r}")
            return
        row.progress = remote.get("progress") or row.progress
        if status == "succeeded":
            row.status, row.table, row.finished_at = "succeeded", remote.get("table") or {}, utcnow()
            # file names only: the reviewer pages fetch each one from sim_runner by name
            row.videos = [str(v).replace("\\", "/").rsplit("/", 1)[-1] for v in remote.get("videos") or []]
        elif status == "failed":
            row.status, row.finished_at = "failed", utcnow()
            row.error = sim_problem(str(remote.get("error") or "sim_runner reported failure"), code="sim_failed")
        elif utcnow() > deadline:
            self.fail(row, "sim evaluation did not finish in time")
            return
        else:
            row.status = "running"
            row.updated_at = utcnow()
            outbox.enqueue(self.session, tasknames.SIM_POLL, sim_id=row.id, countdown=poll_in)
        self.session.flush()

    def fail(self, row: SimEvaluation, detail: str, code: str = "sim_failed", status: int = 502,
             title: str = "Simulation failed") -> None:
        """Record the failure as a problem-details object (the same shape the API and sim_runner use)."""
        row.status, row.finished_at = "failed", utcnow()
        row.error = sim_problem(detail, code=code, status=status, title=title)
        self.session.flush()

    def resend_stale(self, before: datetime) -> int:
        rows = self.repo.stale_active(before)
        for row in rows:
            name = tasknames.SIM_POLL if row.remote_id else tasknames.SIM_SUBMIT
            outbox.enqueue(self.session, name, sim_id=row.id)
        self.session.flush()
        return len(rows)
