"""POST of a finished parse or revision to the protocol's callback URL, signed the Standard Webhooks
way (`webhook-id` = the delivery id, the same on every retry; receivers dedupe on it), retried with
capped exponential backoff until a 2xx or the last attempt. The URL is checked against the outbound
policy again now, after DNS resolution, and the request goes to the checked address; no redirects."""

from __future__ import annotations

import json
import logging
from typing import Any

import httpx
from protoact.errors import InputError
from protoact.outbound import OutboundPolicy, post_json
from protoact.store import tasknames
from protoact.store.callbacks.service import CallbackService
from protoact.store.webhooks.signing import sign_headers

from protoact_worker import runtime
from protoact_worker.jobs import backoff_s, job_task
from protoact_worker.settings import get_settings

log = logging.getLogger("protoact.worker.callbacks")


def _give_up(ids: dict[str, Any], problem: dict[str, Any]) -> None:
    with runtime.unit_of_work() as uow:
        svc = CallbackService(uow.session)
        row = svc.load_pending(ids["delivery_id"])
        if row is not None:
            svc.record_attempt(row, ok=False, status_code=None, error=problem.get("detail"), max_attempts=0)
        uow.commit()


@job_task(tasknames.CALLBACK_DELIVER, give_up=_give_up)
def deliver_callback_task(self: Any, *, delivery_id: str) -> str:
    s = get_settings()
    with runtime.unit_of_work() as uow:
        row = CallbackService(uow.session).load_pending(delivery_id)
        if row is None:
            return "skipped"
        url, event = row.url, row.event
        body = json.dumps(row.payload, separators=(",", ":"), sort_keys=True).encode("utf-8")
        uow.commit()
    headers = {"Content-Type": "application/json", "User-Agent": "ProtoAct-Webhooks/1", "webhook-event": event,
               **sign_headers(s.callback_secrets, delivery_id, body)}
    status_code: int | None = None
    error: str | None = None
    final = False
    try:
        resp = post_json(OutboundPolicy.from_settings(s), url, content=body, headers=headers,
                         timeout=s.callback_timeout_s)
        status_code = resp.status_code
        ok = 200 <= resp.status_code < 300
        if not ok:
            error = f"HTTP {resp.status_code}" + (" (redirects are not followed)" if resp.is_redirect else "")
    except InputError as exc:  # the URL no longer passes the outbound policy: never retried
        ok, error, final = False, str(exc), True
    except httpx.HTTPError as exc:
        ok, error = False, f"{type(exc).__name__}: {exc}"
    with runtime.unit_of_work() as uow:
        svc = CallbackService(uow.session)
        row = svc.load_pending(delivery_id)
        if row is None:
            return "skipped"
        again = svc.record_attempt(row, ok=ok, status_code=status_code, error=error,
                                   max_attempts=0 if final else s.callback_max_attempts)
        attempts = row.attempts
        uow.commit()
    if again:
        countdown = backoff_s(attempts - 1, base=s.callback_backoff_s)
        log.info("callback %s failed (%s); retry %d in %.1fs", delivery_id, error, attempts, countdown)
        raise self.retry(countdown=countdown)
    return "delivered" if ok else "failed"
