from __future__ import annotations

import uuid
from datetime import datetime
from typing import Any

from pydantic import BaseModel, Field

from protoact_api.body import Body, OutboundUrl


class ProtocolCreate(Body):
    external_id: str = Field(min_length=1, max_length=200, description="The LIMS's own id for the protocol")
    title: str = Field(min_length=1, max_length=500)
    text: str = Field(description="The protocol's free text (UTF-8; limit PROTOACT_MAX_PROTOCOL_BYTES)")
    metadata: dict[str, Any] = Field(default_factory=dict)
    callback_url: OutboundUrl | None = Field(default=None,
                                            description="Gets a signed POST (Standard Webhooks) when a parse finishes; "
                                                        "must pass the outbound URL policy")


class ProtocolOut(BaseModel):
    id: uuid.UUID
    external_id: str
    title: str
    metadata: dict[str, Any]
    callback_url: str | None
    text_sha256: str
    created_at: datetime
    text: str | None = None

    @staticmethod
    def data(row: Any, *, with_text: bool = False) -> dict[str, Any]:
        """The response as plain data (encoded once by orjson, no second model round trip)."""
        return {"id": row.id, "external_id": row.external_id, "title": row.title, "metadata": row.meta,
                "callback_url": row.callback_url, "text_sha256": row.text_sha256, "created_at": row.created_at,
                "text": row.text if with_text else None}
