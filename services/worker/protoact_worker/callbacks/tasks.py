"""Signed POST of a finished parse or revision to the protocol's callback URL, retried with
exponential backoff until it gets a 2xx or runs out of attempts (at-least-once: receivers dedupe on
X-ProtoAct-Delivery)."""

from __future__ import annotations

import logging
from typing import Any

import httpx
from protoact.store import tasknames
from protoact.store.callbacks.service import CallbackService, signed_request

from protoact_worker import runtime
from protoact_worker.celery_app import app
from protoact_worker.settings import get_settings

log = logging.getLogger("protoact.worker.callbacks")


@app.task(name=tasknames.CALLBACK_DELIVER, bind=True, acks_late=True, reject_on_worker_lost=True, max_retries=None)
def deliver_callback_task(self: Any, *, delivery_id: str) -> str:
    s = get_settings()
    with runtime.unit_of_work() as uow:
        row = CallbackService(uow.session).load_pending(delivery_id)
        if row is None:
            return "skipped"
        url = row.url
        body, headers = signed_request(s.callback_secret, row)
        uow.commit()
    status_code: int | None = None
    error: str | None = None
    try:
        resp = httpx.post(url, content=body, headers=headers, timeout=s.callback_timeout_s)
        status_code = resp.status_code
        ok = 200 <= resp.status_code < 300
        if not ok:
            error = f"HTTP {resp.status_code}"
    except httpx.HTTPError as exc:
        ok, error = False, f"{type(exc).__name__}: {exc}"
    with runtime.unit_of_work() as uow:
        svc = CallbackService(uow.session)
        row = svc.load_pending(delivery_id)
        if row is None:
            return "skipped"
        again = svc.record_attempt(row, ok=ok, status_code=status_code, error=error,
                                   max_attempts=s.callback_max_attempts)
        attempts = row.attempts
        uow.commit()
    if again:
        countdown = s.callback_backoff_s * (2 ** (attempts - 1))
        log.info("callback %s to %s failed (%s); retry %d in %.1fs", delivery_id, url, error, attempts, countdown)
        raise self.retry(countdown=countdown)
    return "delivered" if ok else "failed"
