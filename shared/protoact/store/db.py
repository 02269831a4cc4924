"""Engine, session and unit of work. The edge owns the transaction: it opens a `UnitOfWork`, calls
services (which flush), then `commit()`s; callbacks registered with `after_commit` (enqueueing
tasks, mostly) run only once the commit has succeeded."""

from __future__ import annotations

import uuid
from collections.abc import Callable
from datetime import UTC, datetime
from typing import Any

from sqlalchemy import JSON, DateTime, MetaData, Uuid, create_engine, event
from sqlalchemy.engine import Engine
from sqlalchemy.orm import DeclarativeBase, Mapped, Session, mapped_column, sessionmaker
from sqlalchemy.types import TypeDecorator

NAMING = {
    "ix": "ix_%(column_0_label)s",
    "uq": "uq_%(table_name)s_%(column_0_N_name)s",
    "ck": "ck_%(table_name)s_%(constraint_name)s",
    "fk": "fk_%(table_name)s_%(column_0_name)s_%(referred_table_name)s",
    "pk": "pk_%(table_name)s",
}


def utcnow() -> datetime:
    return datetime.now(UTC)


def new_id() -> uuid.UUID:
    return uuid.uuid4()


class UTCDateTime(TypeDecorator):
    """Timezone-aware UTC datetimes on every backend (SQLite drops the zone; we put it back)."""

    impl = DateTime(timezone=True)
    cache_ok = True

    def process_bind_param(self, value: datetime | None, dialect: Any) -> datetime | None:
        if value is None:
            return None
        if value.tzinfo is None:
            value = value.replace(tzinfo=UTC)
        return value.astimezone(UTC)

    def process_result_value(self, value: datetime | None, dialect: Any) -> datetime | None:
        if value is None:
            return None
        return value.replace(tzinfo=UTC) if value.tzinfo is None else value.astimezone(UTC)


class Base(DeclarativeBase):
    metadata = MetaData(naming_convention=NAMING)
    type_annotation_map = {datetime: UTCDateTime(), dict[str, Any]: JSON(), list[Any]: JSON(), uuid.UUID: Uuid()}  # noqa: RUF012


class IdMixin:
    id: Mapped[uuid.UUID] = mapped_column(primary_key=True, default=new_id)


class TimestampMixin:
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
    updated_at: Mapped[datetime] = mapped_column(default=utcnow, onupdate=utcnow)


def _sqlite_pragmas(dbapi_conn: Any, _record: Any) -> None:
    cur = dbapi_conn.cursor()
    cur.execute("PRAGMA journal_mode=WAL")
    cur.execute("PRAGMA busy_timeout=30000")
    cur.execute("PRAGMA foreign_keys=ON")
    cur.execute("PRAGMA synchronous=NORMAL")
    cur.close()


def make_engine(url: str, *, echo: bool = False, pool_size: int = 10) -> Engine:
    if url.startswith("sqlite"):
        from pathlib import Path

        path = url.split(":///", 1)[-1]
        if path and path != ":memory:":
            Path(path).expanduser().parent.mkdir(parents=True, exist_ok=True)
        engine = create_engine(url, echo=echo, connect_args={"timeout": 30, "check_same_thread": False})
        event.listen(engine, "connect", _sqlite_pragmas)
        return engine
    # No pre-ping (it doubled the round trips of every request): a connection that died with the
    # server fails its statement once, SQLAlchemy then drops the pool's older connections, the API
    # answers that one request 503 (Retry-After) and the worker retries the task.
    return create_engine(url, echo=echo, pool_size=pool_size, max_overflow=pool_size, pool_pre_ping=False,
                         pool_recycle=1800)


class UnitOfWork:
    """One transaction. Use as a context manager; leaving without `commit()` rolls back."""

    def __init__(self, session: Session, dispatch: Callable[[Any], Any] | None = None):
        self.session = session
        self.dispatch = dispatch
        self._after_commit: list[Callable[[], Any]] = []

    def after_commit(self, fn: Callable[[], Any]) -> None:
        self._after_commit.append(fn)

    def commit(self) -> None:
        from protoact.store import outbox

        self.session.flush()
        tasks = outbox.take(self.session)
        self.session.commit()
        hooks, self._after_commit = self._after_commit, []
        if tasks and self.dispatch is None:
            raise RuntimeError("tasks were enqueued but this unit of work has no dispatcher")
        for i, task in enumerate(tasks):
            try:
                self.dispatch(task)
            except Exception as exc:  # the rows are committed: keep the tasks for the sweep to relay
                import logging

                logging.getLogger("protoact.store").warning(
                    "broker did not take %d task(s) (%s); kept in pending_tasks for the sweep", len(tasks) - i, exc)
                try:
                    outbox.keep_unsent(self.session, tasks[i:])
                except Exception:  # the sweep's stale-job pass is the last resort
                    logging.getLogger("protoact.store").exception("could not keep unsent tasks")
                    self.session.rollback()
                break
        for fn in hooks:
            fn()

    def rollback(self) -> None:
        from protoact.store import outbox

        self._after_commit = []
        outbox.discard(self.session)
        self.session.rollback()

    def close(self) -> None:
        if self.session.in_transaction():
            self.rollback()
        self.session.close()

    def __enter__(self) -> UnitOfWork:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


class Database:
    """The engine and session factory of one process."""

    def __init__(self, url: str, *, echo: bool = False, pool_size: int = 10):
        self.url = url
        self.engine = make_engine(url, echo=echo, pool_size=pool_size)
        self.sessionmaker = sessionmaker(self.engine, expire_on_commit=False, autoflush=False)
        # Reads that need no transaction (hot polling endpoints): no BEGIN/ROLLBACK round trips.
        self.read_sessionmaker = sessionmaker(self.engine.execution_options(isolation_level="AUTOCOMMIT"),
                                              expire_on_commit=False, autoflush=False)

    @classmethod
    def from_settings(cls, settings: Any) -> Database:
        return cls(settings.database_url, echo=settings.database_echo, pool_size=settings.database_pool_size)

    def unit_of_work(self, dispatch: Callable[[Any], Any] | None = None) -> UnitOfWork:
        return UnitOfWork(self.sessionmaker(), dispatch)

    def read_only(self) -> UnitOfWork:
        """A unit of work for single-statement reads (autocommit; never commit through it)."""
        return UnitOfWork(self.read_sessionmaker())

    def ping(self) -> None:
        from sqlalchemy import text

        with self.engine.connect() as conn:
            conn.execute(text("SELECT 1"))

    def dispose(self) -> None:
        self.engine.dispose()
