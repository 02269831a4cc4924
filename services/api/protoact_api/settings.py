"""The API's one settings object (PROTOACT_* variables)."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from protoact.store.settings import StoreSettings
from pydantic import Field


class ApiSettings(StoreSettings):
    api_host: str = "127.0.0.1"
    api_port: int = 8000
    max_protocol_bytes: int = Field(default=1_000_000, description="Limit on one protocol's text (413 above)")
    max_request_bytes: int = Field(default=16_000_000, description="Limit on any request body (413 above)")
    max_batch_items: int = 5000
    webhook_tolerance_s: float = 300.0
    api_key_cache_s: float = 10.0
    bootstrap_admin_key: str | None = Field(default=None, description="Ensure an admin key with this value exists")
    kb_uploads_dir: Path = Field(default=Path.home() / ".protoact" / "kb_uploads")
    readyz_check_kb: bool = True
    # Reviewer pages (/ui)
    ui_session_ttl_s: float = Field(default=8 * 3600.0, description="A reviewer web session lasts this long")
    ui_cookie_secure: bool = Field(default=False, description="Send the session cookie over HTTPS only "
                                                              "(set true behind TLS)")


@lru_cache(maxsize=1)
def get_settings() -> ApiSettings:
    return ApiSettings()
