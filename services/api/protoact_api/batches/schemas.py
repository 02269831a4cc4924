from __future__ import annotations

import uuid
from datetime import datetime
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from protoact_api.body import Body, OutboundUrl
from protoact_api.parses.schemas import ParseOptions


class BatchItem(BaseModel):
    """Either an existing protocol (`protocol_id`) or a new one (external_id, title, text, ...)."""

    model_config = ConfigDict(extra="forbid")

    protocol_id: str | None = None
    external_id: str | None = Field(default=None, min_length=1, max_length=200)
    title: str | None = Field(default=None, max_length=500)
    text: str | None = None
    metadata: dict[str, Any] = Field(default_factory=dict)
    callback_url: OutboundUrl | None = None
    notes: str | None = Field(default=None, max_length=100_000)

    @model_validator(mode="after")
    def _shape(self) -> BatchItem:
        if self.protocol_id is None and (self.external_id is None or self.text is None):
            raise ValueError("give `protocol_id`, or `external_id` and `text` for a new protocol")
        return self


class BatchCreate(Body):
    name: str | None = Field(default=None, max_length=200)
    backend: Literal["rules", "openai", "hybrid"] = "rules"
    options: ParseOptions = Field(default_factory=ParseOptions)
    notes: str | None = Field(default=None, max_length=100_000)
    items: list[BatchItem] = Field(min_length=1)


class BatchAccepted(BaseModel):
    id: uuid.UUID
    location: str
    item_count: int
    accepted: int
    rejected: list[dict[str, Any]]


class BatchOut(BaseModel):
    id: uuid.UUID
    name: str | None
    backend: str
    item_count: int
    counts: dict[str, int]
    done: bool
    created_at: datetime
    results: list[dict[str, Any]]
    rejected: list[dict[str, Any]]
