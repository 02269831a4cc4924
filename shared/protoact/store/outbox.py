"""Tasks to send once the transaction commits. Services call `enqueue(session, ...)`; the edge's
`UnitOfWork.commit()` hands the list to the process's dispatcher (a Celery `send_task`) after the
commit succeeded, so a worker never sees a job whose row is not there yet. If the broker is down
at that moment the job stays `queued` in SQL and the periodic sweep enqueues it again."""

from __future__ import annotations

import uuid
from dataclasses import dataclass, field
from typing import Any

from sqlalchemy.orm import Session

KEY = "protoact_outbox"


@dataclass
class OutgoingTask:
    name: str
    kwargs: dict[str, Any]
    options: dict[str, Any] = field(default_factory=dict)


def enqueue(session: Session, name: str, *, countdown: float | None = None, **kwargs: Any) -> None:
    options = {"countdown": countdown} if countdown else {}
    args = {k: str(v) if isinstance(v, uuid.UUID) else v for k, v in kwargs.items()}
    session.info.setdefault(KEY, []).append(OutgoingTask(name, args, options))


def take(session: Session) -> list[OutgoingTask]:
    return session.info.pop(KEY, [])


def discard(session: Session) -> None:
    session.info.pop(KEY, None)
