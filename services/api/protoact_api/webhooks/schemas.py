from __future__ import annotations

import uuid

from pydantic import BaseModel, Field

from protoact_api.body import Body


class ReviewNotes(Body):
    parse_id: str
    notes: str = Field(min_length=1, max_length=100_000, description="Numbered reviewer notes (1. ..., 2. ...)")
    author: str | None = Field(default=None, max_length=200)


class WebhookAck(BaseModel):
    delivery_id: str
    duplicate: bool
    parse_id: uuid.UUID | None
    revision_id: uuid.UUID | None
    revision: int | None
    location: str | None
