"""The shape every stage task shares (Grand-Challenge style): keyword-only ids; load by id and
claim the stage (a state guard: a finished or taken stage is a no-op); do the work outside any
transaction; record it (only while still holding the claim) and chain the next stage after commit.
Transient backend errors retry with exponential backoff; anything else fails the job with a reason."""

from __future__ import annotations

import logging
import traceback
from collections.abc import Callable
from typing import Any

from celery.exceptions import SoftTimeLimitExceeded
from protoact.errors import ProtoActError, TransientBackendError
from protoact.store.parses.service import ClaimedStage, ParseService

from protoact_worker import runtime
from protoact_worker.settings import get_settings

log = logging.getLogger("protoact.worker")


def _service(uow: Any) -> ParseService:
    return ParseService(uow.session, stale_after_s=get_settings().stale_after_s)


def problem_of(exc: BaseException) -> dict[str, Any]:
    if isinstance(exc, ProtoActError):
        return exc.to_problem()
    if isinstance(exc, SoftTimeLimitExceeded):
        return {"type": "https://protoact.dev/problems/timeout", "title": "Stage timed out", "status": 504,
                "code": "timeout", "detail": f"the stage exceeded its soft time limit "
                                             f"({get_settings().task_soft_time_limit_s:.0f}s)"}
    return {"type": "https://protoact.dev/problems/internal-error", "title": "Internal error", "status": 500,
            "code": "internal_error", "detail": f"{type(exc).__name__}: {exc}",
            "trace": traceback.format_exception_only(type(exc), exc)[-1].strip()}


def run_stage(task: Any, *, job_id: str, stage: str, claim: Callable[[ParseService], ClaimedStage | None],
              work: Callable[[ClaimedStage], Any], record: Callable[[ParseService, ClaimedStage, Any], Any],
              fail: Callable[[ParseService, ClaimedStage, dict[str, Any]], Any],
              release: Callable[[ParseService, ClaimedStage, str], Any]) -> str:
    with runtime.unit_of_work() as uow:
        job = claim(_service(uow))
        uow.commit()
    if job is None:
        log.info("%s %s: nothing to do (finished, or held by another worker)", stage, job_id)
        return "skipped"
    try:
        result = work(job)
    except TransientBackendError as exc:
        s = get_settings()
        if task.request.retries < s.backend_max_retries:
            with runtime.unit_of_work() as uow:
                release(_service(uow), job, str(exc))
                uow.commit()
            countdown = s.backend_retry_backoff_s * (2 ** task.request.retries)
            log.warning("%s %s: transient backend error, retry in %.1fs: %s", stage, job_id, countdown, exc)
            raise task.retry(countdown=countdown, exc=exc) from exc
        return _fail(fail, job, exc)
    except Exception as exc:  # recorded as the job's reason; the worker carries on
        return _fail(fail, job, exc)
    with runtime.unit_of_work() as uow:
        ok = record(_service(uow), job, result)
        uow.commit()
    if not ok:
        log.warning("%s %s: lost the claim before recording (swept and re-run); result dropped", stage, job_id)
        return "lost"
    return "recorded"


def _fail(fail: Callable[..., Any], job: ClaimedStage, exc: BaseException) -> str:
    if not isinstance(exc, ProtoActError):
        log.exception("%s %s failed", job.stage, job.id)
    with runtime.unit_of_work() as uow:
        fail(_service(uow), job, problem_of(exc))
        uow.commit()
    return "failed"


TASK_OPTIONS: dict[str, Any] = {"bind": True, "acks_late": True, "reject_on_worker_lost": True,
                                "max_retries": None}
