from __future__ import annotations

from sqlalchemy import select
from sqlalchemy.orm import Session

from protoact.store.sessions.models import ReviewerSession


class SessionRepository:
    def __init__(self, session: Session):
        self.session = session

    def add(self, row: ReviewerSession) -> None:
        self.session.add(row)
        self.session.flush()

    def by_token_hash(self, token_hash: str) -> ReviewerSession | None:
        return self.session.scalars(select(ReviewerSession).where(ReviewerSession.token_hash == token_hash)).first()
