from __future__ import annotations

import hashlib
import uuid
from typing import Any

from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from protoact.errors import InputError, NotFound, PayloadTooLarge
from protoact.store.ids import parse_id
from protoact.store.protocols.models import Protocol
from protoact.store.protocols.repository import ProtocolRepository


def text_hash(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def check_text(text: str, *, max_bytes: int, pointer: str = "/text") -> None:
    size = len(text.encode("utf-8"))
    if size > max_bytes:
        raise PayloadTooLarge(f"protocol text is {size} bytes; the limit is {max_bytes}",
                              details=[{"pointer": pointer, "message": f"longer than {max_bytes} bytes"}])
    if "\x00" in text:
        raise InputError("protocol text contains NUL bytes", details=[{"pointer": pointer, "message": "NUL byte"}])
    if not text.strip():
        raise InputError("protocol text is empty", details=[{"pointer": pointer, "message": "empty"}])


class ProtocolService:
    def __init__(self, session: Session):
        self.session = session
        self.repo = ProtocolRepository(session)

    def get(self, protocol_id: str | uuid.UUID) -> Protocol:
        row = self.repo.get(parse_id(protocol_id, "protocol"))
        if row is None:
            raise NotFound(f"no protocol {str(protocol_id)!r}")
        return row

    def create(self, *, external_id: str, title: str, text: str, metadata: dict[str, Any] | None,
               callback_url: str | None, max_bytes: int, created_by: uuid.UUID | None = None,
               pointer: str = "") -> tuple[Protocol, bool]:
        """Create a protocol, or return the existing one with the same (external_id, text hash).
        Returns (row, created)."""
        check_text(text, max_bytes=max_bytes, pointer=f"{pointer}/text")
        digest = text_hash(text)
        if self.session.get_bind().dialect.name in ("postgresql", "sqlite"):
            from protoact.store.db import new_id, utcnow

            values = {"id": new_id(), "external_id": external_id, "title": title, "text": text,
                      "text_sha256": digest, "meta": metadata or {}, "callback_url": callback_url,
                      "created_at": utcnow(), "created_by": created_by}
            if self.repo.insert_if_absent(values) is not None:
                from sqlalchemy.orm import make_transient_to_detached

                row = Protocol(**values)  # the row as inserted, attached without another SELECT
                make_transient_to_detached(row)
                self.session.add(row)
                return row, True
            return self.repo.by_identity(external_id, digest), False
        existing = self.repo.by_identity(external_id, digest)
        if existing is not None:
            return existing, False
        row = Protocol(external_id=external_id, title=title, text=text, text_sha256=digest, meta=metadata or {},
                       callback_url=callback_url, created_by=created_by)
        try:
            with self.session.begin_nested():
                self.repo.add(row)
        except IntegrityError:  # a concurrent request created it between our read and write
            existing = self.repo.by_identity(external_id, digest)
            if existing is None:
                raise
            return existing, False
        return row, True

    def list(self, **filters: Any) -> tuple[list[Protocol], int]:
        return self.repo.list(**filters)
