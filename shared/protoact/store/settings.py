"""Settings shared by every process that talks to the store and the queue (API, worker, scripts).
Each service extends `StoreSettings` with its own fields and builds exactly one object per process."""

from __future__ import annotations

import logging
from pathlib import Path
from urllib.parse import urlsplit

from pydantic import Field, SecretStr

from protoact.config import ProtoActSettings
from protoact.errors import ConfigurationError

log = logging.getLogger("protoact.settings")

# Secrets that ship in this repository or in its examples: never accepted outside development mode.
KNOWN_DEFAULT_SECRETS = frozenset({"", "protoact-dev-callback-secret", "change-me", "changeme", "protoact",
                                   "postgres", "password", "secret",
                                   "whsec_cHJvdG9hY3QtZGV2ZWxvcG1lbnQtb25seS1jYWxsYmFjaw=="})
DEV_CALLBACK_SECRET = "whsec_cHJvdG9hY3QtZGV2ZWxvcG1lbnQtb25seS1jYWxsYmFjaw=="  # "protoact-development-only-callback"
LOOPBACK_ONLY = ["127.0.0.0/8", "::1/128", "localhost"]


def _default_sqlite_url() -> str:
    return f"sqlite:///{Path.home() / '.protoact' / 'protoact.db'}"


class StoreSettings(ProtoActSettings):
    # Development mode (scripts/run.sh sets it and says so): built-in secrets are allowed and
    # outbound URLs default to loopback only. Everything else refuses to start on default secrets.
    dev_mode: bool = Field(default=False, description="PROTOACT_DEV_MODE: allow the built-in development secrets")
    database_url: str = Field(default_factory=_default_sqlite_url,
                              description="SQLAlchemy URL: sqlite:///path or postgresql+psycopg://...")
    database_echo: bool = False
    database_pool_size: int = 10
    broker_url: str = "redis://127.0.0.1:6379/0"
    result_backend: str | None = Field(default=None, description="Celery result backend (none by default: "
                                                                  "the SQL rows are the results)")
    # The broker is asked with short timeouts: a request never waits long for a dead Redis (the
    # outbox keeps what could not be sent and the sweep relays it).
    broker_connect_timeout_s: float = 1.0
    broker_unavailable_backoff_s: float = 5.0
    # Jobs
    task_soft_time_limit_s: float = 120.0
    task_hard_time_limit_s: float = 150.0
    # A worker refreshes the claim's heartbeat while it works; a claim whose heartbeat is older than
    # `stale_after_s` belongs to a dead worker and is swept. Recovery takes about
    # stale_after_s + sweep_interval_s, independent of the time limits.
    heartbeat_interval_s: float = 5.0
    stale_after_s: float = 20.0
    sweep_interval_s: float = 10.0
    backend_max_retries: int = 5
    backend_retry_backoff_s: float = 2.0
    # Kept just above the longest countdown a task schedules (retry_backoff_max_s): a message whose
    # worker died is handed out again after this long.
    broker_visibility_timeout_s: float = 30.0
    retry_backoff_max_s: float = 25.0
    # Callbacks to the protocol's callback_url (Standard Webhooks). One or more secrets separated
    # by spaces: every one signs (rotation: receivers accept any signature they know).
    callback_secret: SecretStr | None = Field(default=None, description="whsec_<base64>; several separated by spaces")
    callback_timeout_s: float = 10.0
    callback_max_attempts: int = 8
    callback_backoff_s: float = 2.0
    # Outbound URLs (callbacks, policy servers): entries are CIDR networks, IP addresses or host
    # names ("*.example.org" for subdomains). With an allowlist, only what it names is reached and
    # names it does not list are refused without being resolved. Without one, every resolved address
    # must be outside the denylist (private, loopback, link-local, metadata... by default).
    outbound_allow: list[str] = Field(default_factory=list)
    outbound_deny: list[str] = Field(default_factory=list, description="Added to the built-in denylist")
    # sim_runner
    sim_runner_url: str = "http://127.0.0.1:8200"
    sim_poll_interval_s: float = 5.0
    sim_timeout_s: float = 6 * 3600.0
    sim_videos_per_task: int = Field(default=1, ge=0, le=10, description="Episode videos sim_runner records "
                                                                          "per task (shown on the reviewer pages)")
    # Pipeline defaults
    default_backend: str = "rules"
    # What one stored JSON value may hold (metadata, ground truths, programs)
    max_json_depth: int = 32
    max_metadata_bytes: int = 64_000

    @property
    def callback_secrets(self) -> list[str]:
        raw = self.callback_secret.get_secret_value() if self.callback_secret else ""
        secrets = raw.split()
        return secrets or ([DEV_CALLBACK_SECRET] if self.dev_mode else [])

    @property
    def effective_outbound_allow(self) -> list[str]:
        return self.outbound_allow or (LOOPBACK_ONLY if self.dev_mode else [])

    def require_secrets(self, process: str) -> None:
        """Refuse to start on missing or default secrets unless in development mode."""
        problems = []
        secrets = self.callback_secret.get_secret_value().split() if self.callback_secret else []
        if not secrets:
            problems.append("PROTOACT_CALLBACK_SECRET is not set (Standard Webhooks secret: whsec_<base64>)")
        elif any(s in KNOWN_DEFAULT_SECRETS for s in secrets):
            problems.append("PROTOACT_CALLBACK_SECRET is a published default")
        url = urlsplit(self.database_url.replace("postgresql+psycopg", "postgresql"))
        if url.scheme.startswith("postgres"):
            if not url.password:
                problems.append("PROTOACT_DATABASE_URL has no password")
            elif url.password in KNOWN_DEFAULT_SECRETS:
                problems.append("the database password in PROTOACT_DATABASE_URL is a published default")
        if not problems:
            return
        if self.dev_mode:
            log.warning("%s: DEVELOPMENT MODE (PROTOACT_DEV_MODE=1): %s", process, "; ".join(problems))
            return
        raise ConfigurationError(f"{process} refuses to start: {'; '.join(problems)}. Set real secrets, or "
                                 "PROTOACT_DEV_MODE=1 for a development machine (scripts/run.sh does).")
