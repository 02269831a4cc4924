"""The API's one settings object (PROTOACT_* variables)."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from protoact.store.settings import StoreSettings
from pydantic import Field, SecretStr


class ApiSettings(StoreSettings):
    api_host: str = "127.0.0.1"
    api_port: int = 8000
    max_protocol_bytes: int = Field(default=1_000_000, description="Limit on one protocol's text (413 above)")
    max_request_bytes: int = Field(default=16_000_000, description="Limit on any request body (413 above)")
    max_batch_items: int = 5000
    webhook_tolerance_s: float = Field(default=300.0, le=300.0,
                                       description="webhook-timestamp window, both ways (Standard Webhooks: <= 5 min)")
    webhook_rotation_grace_s: float = Field(default=24 * 3600.0, description="How long a rotated secret still verifies")
    api_key_cache_s: float = 10.0
    bootstrap_admin_key: SecretStr | None = Field(default=None,
                                                  description="Ensure an admin key with this value exists (default tenant)")
    kb_uploads_dir: Path = Field(default=Path.home() / ".protoact" / "kb_uploads")
    readyz_check_kb: bool = True
    # Reviewer pages (/ui)
    ui_session_ttl_s: float = Field(default=8 * 3600.0, description="A reviewer web session lasts this long")
    ui_cookie_secure: bool = Field(default=False, description="Send the session cookie over HTTPS only "
                                                              "(set true behind TLS)")
    # Rate limits (the `limits` notation), kept in Redis so that every API process shares them.
    rate_limit_storage_url: str | None = Field(default=None, description="redis://... (default: the broker); memory://")
    rate_limit_per_ip: str = "1200/minute"
    rate_limit_per_key: str = "600/minute"
    rate_limit_auth_failures_per_ip: str = "20/minute"
    metrics_token: SecretStr | None = Field(default=None, description="Bearer token for /metrics (unset: 404, "
                                                                      "except in development mode)")

    @property
    def effective_rate_limit_storage_url(self) -> str:
        return self.rate_limit_storage_url or self.broker_url


@lru_cache(maxsize=1)
def get_settings() -> ApiSettings:
    return ApiSettings()
