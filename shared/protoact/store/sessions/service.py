"""Web sessions for the reviewer pages. Signing in takes an API key with the reviewer (or admin)
scope and goes through `AuthService`, the same code that authenticates REST calls; each request
re-reads the key, so a revoked key ends its sessions at once."""

from __future__ import annotations

import secrets
import uuid
from dataclasses import dataclass
from datetime import timedelta

from sqlalchemy.orm import Session

from protoact.errors import Unauthorized
from protoact.store.auth.service import AuthService, Principal, hash_key
from protoact.store.db import utcnow
from protoact.store.sessions.models import ReviewerSession
from protoact.store.sessions.repository import SessionRepository

REVIEW_SCOPES = ("reviewer",)  # admin implies every scope (`Principal.require`)


class NotSignedIn(Unauthorized):
    code = "not_signed_in"


class SessionExpired(Unauthorized):
    code = "session_expired"


@dataclass(frozen=True)
class SignedIn:
    principal: Principal
    csrf_token: str
    session_id: str


class SessionService:
    def __init__(self, session: Session, *, ttl_s: float):
        self.session = session
        self.repo = SessionRepository(session)
        self.auth = AuthService(session)
        self.ttl = timedelta(seconds=ttl_s)

    def sign_in(self, api_key: str | None) -> tuple[SignedIn, str]:
        """Open a session for `api_key`; returns it and the cookie token (shown once, stored hashed)."""
        principal = self.auth.authenticate((api_key or "").strip() or None)
        principal.require(*REVIEW_SCOPES)
        token = secrets.token_urlsafe(32)
        now = utcnow()
        row = ReviewerSession(token_hash=hash_key(token), api_key_id=uuid.UUID(principal.key_id),
                              csrf_token=secrets.token_urlsafe(32), created_at=now, expires_at=now + self.ttl)
        self.repo.add(row)
        return SignedIn(principal, row.csrf_token, str(row.id)), token

    def resolve(self, token: str | None) -> SignedIn:
        if not token:
            raise NotSignedIn("sign in with an API key to use the reviewer pages")
        row = self.repo.by_token_hash(hash_key(token))
        if row is None or row.ended_at is not None:
            raise NotSignedIn("this session has ended; sign in again")
        if row.expires_at <= utcnow():
            raise SessionExpired("your session expired; sign in again")
        principal = self.auth.principal_for_key_id(row.api_key_id)
        principal.require(*REVIEW_SCOPES)
        return SignedIn(principal, row.csrf_token, str(row.id))

    def sign_out(self, token: str | None) -> None:
        row = self.repo.by_token_hash(hash_key(token)) if token else None
        if row is not None and row.ended_at is None:
            row.ended_at = utcnow()
            self.session.flush()
