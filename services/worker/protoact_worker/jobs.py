"""The one shape of every Celery task here.

`job_task(name)` registers a task with the options they all share (JSON, keyword-only ids,
acks_late + reject_on_worker_lost, soft/hard time limits, unlimited Celery retries governed by our
own counter) and one error policy: a `TransientBackendError` (or a network error) is retried with
capped exponential backoff up to PROTOACT_BACKEND_MAX_RETRIES, anything else - and a transient
error past the retries, and a soft time limit - is handed to the task's `give_up` to be recorded as
the job's reason. The claim guard (load by id, check state) is the first thing each task does, so
every task is idempotent: a redelivered, duplicated or swept message finds nothing to do.

`run_stage` is the body of the pipeline stage tasks: claim the stage (a conditional UPDATE), work
outside any transaction while a heartbeat keeps the claim fresh, record only while still holding
the claim, and chain the next stage after commit."""

from __future__ import annotations

import functools
import logging
import threading
import traceback
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import httpx
from celery.exceptions import Retry, SoftTimeLimitExceeded
from protoact.errors import ProtoActError, TransientBackendError
from protoact.store.parses.service import ClaimedStage, ParseService
from sqlalchemy.exc import OperationalError

from protoact_worker import runtime
from protoact_worker.celery_app import app
from protoact_worker.settings import get_settings

log = logging.getLogger("protoact.worker")
TRANSIENT = (TransientBackendError, httpx.TransportError, OperationalError)


def problem_of(exc: BaseException) -> dict[str, Any]:
    if isinstance(exc, ProtoActError):
        return exc.to_problem()
    if isinstance(exc, SoftTimeLimitExceeded):
        return {"type": "https://protoact.dev/problems/timeout", "title": "Stage timed out", "status": 504,
                "code": "timeout", "detail": f"the task exceeded its soft time limit "
                                             f"({get_settings().task_soft_time_limit_s:.0f}s)"}
    return {"type": "https://protoact.dev/problems/internal-error", "title": "Internal error", "status": 500,
            "code": "internal_error", "detail": f"{type(exc).__name__}: {exc}",
            "trace": traceback.format_exception_only(type(exc), exc)[-1].strip()}


def backoff_s(retries: int, base: float | None = None) -> float:
    """Exponential, capped below the broker's visibility timeout (a longer countdown would be handed
    out again by Redis while it waits)."""
    s = get_settings()
    return min((s.backend_retry_backoff_s if base is None else base) * (2 ** retries), s.retry_backoff_max_s)


def job_task(name: str, *, queue: str | None = None,
             give_up: Callable[[dict[str, Any], dict[str, Any]], Any] | None = None) -> Callable[..., Any]:
    """Register `fn(self, **ids) -> str` as the task `name`. `give_up(ids, problem)` records a final
    failure (it runs in its own unit of work and must itself be idempotent)."""
    s = get_settings()

    def decorate(fn: Callable[..., str]) -> Any:
        @functools.wraps(fn)
        def run(self: Any, **ids: Any) -> str:
            try:
                return fn(self, **ids)
            except Retry:
                raise
            except TRANSIENT as exc:
                if self.request.retries < s.backend_max_retries:
                    countdown = backoff_s(self.request.retries)
                    log.warning("%s %s: transient error, retry in %.1fs: %s", name, ids, countdown, exc)
                    raise self.retry(countdown=countdown, exc=exc) from exc
                return _give_up(give_up, name, ids, exc)
            except Exception as exc:
                return _give_up(give_up, name, ids, exc)

        options: dict[str, Any] = {"name": name, "bind": True, "acks_late": True, "reject_on_worker_lost": True,
                                   "max_retries": None, "soft_time_limit": s.task_soft_time_limit_s,
                                   "time_limit": s.task_hard_time_limit_s, "typing": False}
        if queue:
            options["queue"] = queue
        return app.task(**options)(run)

    return decorate


def _give_up(give_up: Callable[..., Any] | None, name: str, ids: dict[str, Any], exc: BaseException) -> str:
    if not isinstance(exc, ProtoActError):
        log.exception("%s %s failed", name, ids)
    if give_up is not None:
        give_up(ids, problem_of(exc))
    return "failed"


# -- pipeline stages -----------------------------------------------------------------------------

def _service(uow: Any) -> ParseService:
    return ParseService(uow.session, stale_after_s=get_settings().stale_after_s)


@contextmanager
def heartbeat(beat: Callable[[], Any]) -> Iterator[None]:
    """Call `beat` every heartbeat interval until the block ends (a dead process stops beating, and
    its claim goes stale within PROTOACT_STALE_AFTER_S)."""
    stop = threading.Event()
    interval = get_settings().heartbeat_interval_s

    def loop() -> None:
        while not stop.wait(interval):
            try:
                beat()
            except Exception as exc:  # a missed beat only brings the sweep closer
                log.warning("heartbeat failed: %s", exc)

    thread = threading.Thread(target=loop, name="protoact-heartbeat", daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join(timeout=interval + 1)


def run_stage(task: Any, *, job_id: str, stage: str, claim: Callable[[ParseService], ClaimedStage | None],
              work: Callable[[ClaimedStage], Any], record: Callable[[ParseService, ClaimedStage, Any], Any],
              fail: Callable[[ParseService, ClaimedStage, dict[str, Any]], Any],
              release: Callable[[ParseService, ClaimedStage, str], Any],
              beat: Callable[[ParseService, ClaimedStage], Any]) -> str:
    with runtime.unit_of_work() as uow:
        job = claim(_service(uow))
        uow.commit()
    if job is None:
        log.info("%s %s: nothing to do (finished, or held by another worker)", stage, job_id)
        return "skipped"

    def keep_alive() -> None:
        with runtime.unit_of_work() as uow:
            beat(_service(uow), job)
            uow.commit()

    try:
        with heartbeat(keep_alive):
            result = work(job)
    except TransientBackendError as exc:
        if task.request.retries < get_settings().backend_max_retries:
            with runtime.unit_of_work() as uow:
                release(_service(uow), job, str(exc))
                uow.commit()
            countdown = backoff_s(task.request.retries)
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
