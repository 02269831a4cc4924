"""Tasks to send once the transaction commits. Services call `enqueue(session, ...)`; the edge's
`UnitOfWork.commit()` hands the list to the process's dispatcher (a Celery `send_task`) after the
commit succeeded, so a worker never sees a job whose row is not there yet.

If the broker cannot take them, the request does not wait: the dispatcher gives up after a short
connect timeout (and, for a few seconds after a failure, at once), the tasks are written to the
`pending_tasks` table, and the sweep relays them when the broker is back."""

from __future__ import annotations

import logging
import threading
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime
from typing import Any

from sqlalchemy import Integer, String, delete, select
from sqlalchemy.orm import Mapped, Session, mapped_column

from protoact.store.db import Base, utcnow

KEY = "protoact_outbox"
log = logging.getLogger("protoact.store.outbox")


@dataclass
class OutgoingTask:
    name: str
    kwargs: dict[str, Any]
    options: dict[str, Any] = field(default_factory=dict)


class PendingTask(Base):
    """A task that was committed but could not be handed to the broker; the sweep sends it."""

    __tablename__ = "pending_tasks"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    name: Mapped[str] = mapped_column(String(100))
    kwargs: Mapped[dict[str, Any]]
    created_at: Mapped[datetime] = mapped_column(default=utcnow)


def enqueue(session: Session, name: str, *, countdown: float | None = None, **kwargs: Any) -> None:
    options = {"countdown": countdown} if countdown else {}
    args = {k: str(v) if isinstance(v, uuid.UUID) else v for k, v in kwargs.items()}
    session.info.setdefault(KEY, []).append(OutgoingTask(name, args, options))


def take(session: Session) -> list[OutgoingTask]:
    return session.info.pop(KEY, [])


def discard(session: Session) -> None:
    session.info.pop(KEY, None)


class BrokerUnavailable(Exception):
    pass


class Dispatcher:
    """Sends through `send`; after a failure, refuses at once for `backoff_s` (a dead broker costs
    one connect timeout per process every few seconds, not one per task)."""

    def __init__(self, send: Callable[[OutgoingTask], Any], *, backoff_s: float = 5.0):
        self.send = send
        self.backoff_s = backoff_s
        self._down_until = 0.0
        self._lock = threading.Lock()

    @property
    def available(self) -> bool:
        return self._down_until <= time.monotonic()

    def __call__(self, task: OutgoingTask) -> None:
        if not self.available:
            raise BrokerUnavailable("the broker failed a moment ago")
        try:
            self.send(task)
        except Exception as exc:
            with self._lock:
                self._down_until = time.monotonic() + self.backoff_s
            raise BrokerUnavailable(f"{type(exc).__name__}: {exc}") from exc


def keep_unsent(session: Session, tasks: list[OutgoingTask]) -> None:
    """Write tasks the broker did not take (their own transaction; the caller's has committed)."""
    for task in tasks:
        # A countdown was only a delay; the relay sends it when it can.
        session.add(PendingTask(name=task.name, kwargs=task.kwargs))
    session.commit()


def relay(session: Session, dispatch: Callable[[OutgoingTask], Any], limit: int = 1000) -> int:
    """Send what `keep_unsent` kept, oldest first; stop at the first failure. Returns the number sent."""
    rows = list(session.scalars(select(PendingTask).order_by(PendingTask.id).limit(limit)))
    sent: list[int] = []
    try:
        for row in rows:
            dispatch(OutgoingTask(row.name, dict(row.kwargs)))
            sent.append(row.id)
    except Exception as exc:
        log.warning("relay stopped after %d of %d pending tasks: %s", len(sent), len(rows), exc)
    if sent:
        session.execute(delete(PendingTask).where(PendingTask.id.in_(sent)))
        session.flush()
    return len(sent)
