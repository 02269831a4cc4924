"""The worker's one settings object (PROTOACT_* variables)."""

from __future__ import annotations

from functools import lru_cache

from protoact.store.settings import StoreSettings


class WorkerSettings(StoreSettings):
    worker_concurrency: int = 2
    worker_prefetch_multiplier: int = 4
    kb_enabled: bool = True


@lru_cache(maxsize=1)
def get_settings() -> WorkerSettings:
    return WorkerSettings()
