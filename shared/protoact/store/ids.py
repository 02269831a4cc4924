from __future__ import annotations

import uuid

from protoact.errors import NotFound


def parse_id(value: str | uuid.UUID, what: str) -> uuid.UUID:
    """An id from a URL or a body; anything that is not a UUID cannot name a row: 404."""
    if isinstance(value, uuid.UUID):
        return value
    try:
        return uuid.UUID(str(value))
    except ValueError:
        raise NotFound(f"no {what} {value!r}") from None
