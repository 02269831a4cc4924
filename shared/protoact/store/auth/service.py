"""API keys (hashed at rest, with scopes) and reviewer integrations (HMAC secrets)."""

from __future__ import annotations

import hashlib
import hmac
import secrets
import time
import uuid
from dataclasses import dataclass

from sqlalchemy.orm import Session

from protoact.errors import Conflict, Forbidden, InputError, Unauthorized
from protoact.store.auth.models import SCOPES, ApiKey, Integration
from protoact.store.auth.repository import AuthRepository
from protoact.store.db import utcnow

KEY_PREFIX = "pak_"


def hash_key(key: str) -> str:
    # Keys are 256-bit random tokens, so a plain SHA-256 is enough (no password stretching needed).
    return hashlib.sha256(key.encode("utf-8")).hexdigest()


@dataclass(frozen=True)
class Principal:
    key_id: str
    name: str
    scopes: frozenset[str]

    def require(self, *any_of: str) -> None:
        if "admin" in self.scopes or not any_of or self.scopes.intersection(any_of):
            return
        raise Forbidden(f"this API key lacks the scope {' or '.join(any_of)!s} (it has: {', '.join(sorted(self.scopes))})")


class AuthService:
    def __init__(self, session: Session):
        self.repo = AuthRepository(session)

    def create_api_key(self, name: str, scopes: list[str]) -> tuple[ApiKey, str]:
        unknown = sorted(set(scopes) - set(SCOPES))
        if unknown or not scopes:
            raise InputError(f"scopes must be a non-empty subset of {', '.join(SCOPES)}; unknown: {unknown}",
                             details=[{"pointer": "/scopes", "message": "unknown or empty scopes"}])
        key = KEY_PREFIX + secrets.token_urlsafe(32)
        row = ApiKey(name=name, prefix=key[: len(KEY_PREFIX) + 6], key_hash=hash_key(key), scopes=sorted(set(scopes)))
        self.repo.add(row)
        return row, key

    def authenticate(self, key: str | None) -> Principal:
        if not key:
            raise Unauthorized("missing API key: send `Authorization: Bearer <key>` or `X-API-Key: <key>`")
        return self._principal(self.repo.key_by_hash(hash_key(key.strip())))

    def principal_for_key_id(self, key_id: uuid.UUID) -> Principal:
        """The principal of a stored key (a reviewer web session holds the key's id, not the key)."""
        return self._principal(self.repo.get_key(key_id))

    @staticmethod
    def _principal(row: ApiKey | None) -> Principal:
        if row is None or row.revoked_at is not None:
            raise Unauthorized("invalid or revoked API key")
        return Principal(key_id=str(row.id), name=row.name, scopes=frozenset(row.scopes))

    def revoke_api_key(self, row: ApiKey) -> ApiKey:
        if row.revoked_at is None:
            row.revoked_at = utcnow()
            self.repo.session.flush()
        return row

    def list_api_keys(self) -> list[ApiKey]:
        return self.repo.list_keys()

    def create_integration(self, name: str) -> tuple[Integration, str]:
        if self.repo.integration_by_name(name) is not None:
            raise Conflict(f"an integration named {name!r} exists already")
        secret = secrets.token_urlsafe(32)
        row = Integration(name=name, secret=secret)
        self.repo.add(row)
        return row, secret

    def list_integrations(self) -> list[Integration]:
        return self.repo.list_integrations()


def sign(secret: str, timestamp: str, body: bytes) -> str:
    """HMAC-SHA256 over `<timestamp>.<body>`, hex; sent as `sha256=<hex>`."""
    mac = hmac.new(secret.encode("utf-8"), timestamp.encode("ascii") + b"." + body, hashlib.sha256)
    return "sha256=" + mac.hexdigest()


def verify_signature(secret: str, timestamp: str | None, signature: str | None, body: bytes, *,
                     tolerance_s: float, now: float | None = None) -> None:
    if not timestamp or not signature:
        raise Unauthorized("missing signature headers (X-ProtoAct-Timestamp, X-ProtoAct-Signature)")
    try:
        ts = int(timestamp)
    except ValueError:
        raise Unauthorized("X-ProtoAct-Timestamp must be Unix seconds") from None
    now = time.time() if now is None else now
    if abs(now - ts) > tolerance_s:
        raise Unauthorized(f"stale timestamp: {abs(now - ts):.0f}s away from now (tolerance {tolerance_s:.0f}s)")
    expected = sign(secret, timestamp, body)
    if not hmac.compare_digest(expected, signature.strip()):
        raise Unauthorized("bad signature")
