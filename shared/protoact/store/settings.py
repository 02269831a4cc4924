"""Settings shared by every process that talks to the store and the queue (API, worker, scripts).
Each service extends `StoreSettings` with its own fields and builds exactly one object per process."""

from __future__ import annotations

from pathlib import Path

from pydantic import Field

from protoact.config import ProtoActSettings


def _default_sqlite_url() -> str:
    return f"sqlite:///{Path.home() / '.protoact' / 'protoact.db'}"


class StoreSettings(ProtoActSettings):
    database_url: str = Field(default_factory=_default_sqlite_url,
                              description="SQLAlchemy URL: sqlite:///path or postgresql+psycopg://...")
    database_echo: bool = False
    database_pool_size: int = 10
    broker_url: str = "redis://127.0.0.1:6379/0"
    result_backend: str | None = Field(default=None, description="Celery result backend; defaults to broker_url")
    # Jobs
    task_soft_time_limit_s: float = 120.0
    task_hard_time_limit_s: float = 150.0
    # A claimed stage whose worker has not recorded anything for this long is taken to be dead; it
    # must exceed the hard time limit, which guarantees the first worker is gone by then.
    stale_after_s: float = 180.0
    sweep_interval_s: float = 30.0
    backend_max_retries: int = 5
    backend_retry_backoff_s: float = 2.0
    broker_visibility_timeout_s: float = 3600.0
    # Callbacks to the protocol's callback_url
    callback_secret: str = "protoact-dev-callback-secret"
    callback_timeout_s: float = 10.0
    callback_max_attempts: int = 8
    callback_backoff_s: float = 2.0
    # sim_runner
    sim_runner_url: str = "http://127.0.0.1:8200"
    sim_poll_interval_s: float = 5.0
    sim_timeout_s: float = 6 * 3600.0
    sim_videos_per_task: int = Field(default=1, ge=0, le=10, description="Episode videos sim_runner records "
                                                                          "per task (shown on the reviewer pages)")
    # Pipeline defaults
    default_backend: str = "rules"

    @property
    def effective_result_backend(self) -> str:
        return self.result_backend or self.broker_url
