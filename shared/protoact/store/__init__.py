"""The SQL store shared by the API and the worker (Polar-style: one folder per domain, each with
`models.py` (SQLAlchemy rows), `repository.py` (all SQL) and `service.py` (domain rules; flushes,
never commits). The edge - an HTTP request or a Celery task - owns the transaction through
`protoact.store.db.UnitOfWork`, and enqueues follow-up tasks only after commit."""

from protoact.store.db import Base, Database, UnitOfWork

__all__ = ["Base", "Database", "UnitOfWork"]
