from __future__ import annotations

import hashlib
import uuid
from typing import Any

from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from protoact.errors import Conflict, InputError, NotFound, PayloadTooLarge
from protoact.store.auth.models import DEFAULT_TENANT_ID
from protoact.store.ids import parse_id
from protoact.store.protocols.models import Protocol
from protoact.store.protocols.repository import ProtocolRepository
from protoact.store.values import check_json_size, check_value, text_problem


def text_hash(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def check_text(text: str, *, max_bytes: int, pointer: str = "/text") -> None:
    why = text_problem(text)
    if why:
        raise InputError(f"protocol text {why}", details=[{"pointer": pointer, "message": why}])
    size = len(text.encode("utf-8"))
    if size > max_bytes:
        raise PayloadTooLarge(f"protocol text is {size} bytes; the limit is {max_bytes}",
                              details=[{"pointer": pointer, "message": f"longer than {max_bytes} bytes"}])
    if not text.strip():
        raise InputError("protocol text is empty", details=[{"pointer": pointer, "message": "empty"}])


class ProtocolService:
    """Protocols of one tenant (`tenant_id=None`: every tenant, for internal callers only)."""

    def __init__(self, session: Session, tenant_id: uuid.UUID | None = None):
        self.session = session
        self.tenant_id = tenant_id
        self.repo = ProtocolRepository(session, tenant_id)

    def get(self, protocol_id: str | uuid.UUID) -> Protocol:
        row = self.repo.get(parse_id(protocol_id, "protocol"))
        if row is None:
            raise NotFound(f"no protocol {str(protocol_id)!r}")
        return row

    def create(self, *, external_id: str, title: str, text: str, metadata: dict[str, Any] | None,
               callback_url: str | None, max_bytes: int, created_by: uuid.UUID | None = None,
               pointer: str = "") -> tuple[Protocol, bool]:
        """Create a protocol, or return the existing one with the same (external_id, text hash) when
        everything else matches too (a retried request); a different title, metadata or callback
        for the same identity is a 409. Returns (row, created)."""
        check_text(text, max_bytes=max_bytes, pointer=f"{pointer}/text")
        check_value({"external_id": external_id, "title": title, "metadata": metadata or {},
                     "callback_url": callback_url}, pointer=pointer, what="the protocol")
        check_json_size(metadata or {}, pointer=f"{pointer}/metadata", what="metadata")
        tenant_id = self.tenant_id or DEFAULT_TENANT_ID
        digest = text_hash(text)
        values = {"tenant_id": tenant_id, "external_id": external_id, "title": title, "text": text,
                  "text_sha256": digest, "meta": metadata or {}, "callback_url": callback_url,
                  "created_by": created_by}
        if self.session.get_bind().dialect.name in ("postgresql", "sqlite"):
            from protoact.store.db import new_id, utcnow

            values.update(id=new_id(), created_at=utcnow())
            if self.repo.insert_if_absent(values) is not None:
                from sqlalchemy.orm import make_transient_to_detached

                row = Protocol(**values)  # the row as inserted, attached without another SELECT
                make_transient_to_detached(row)
                self.session.add(row)
                return row, True
            return self._same(self.repo.by_identity(tenant_id, external_id, digest), values, pointer), False
        existing = self.repo.by_identity(tenant_id, external_id, digest)
        if existing is not None:
            return self._same(existing, values, pointer), False
        row = Protocol(**values)
        try:
            with self.session.begin_nested():
                self.repo.add(row)
        except IntegrityError:  # a concurrent request created it between our read and write
            existing = self.repo.by_identity(tenant_id, external_id, digest)
            if existing is None:
                raise
            return self._same(existing, values, pointer), False
        return row, True

    @staticmethod
    def _same(existing: Protocol, values: dict[str, Any], pointer: str) -> Protocol:
        differs = [name for name, column in (("title", "title"), ("metadata", "meta"), ("callback_url", "callback_url"))
                   if getattr(existing, column) != values[column]]
        if differs:
            raise Conflict(f"protocol {existing.id} has this external_id and text but a different "
                           f"{', '.join(differs)}; change the external_id to store a new protocol",
                           details=[{"pointer": f"{pointer}/{d}", "message": "differs from the stored protocol",
                                     "existing_id": str(existing.id)} for d in differs])
        return existing

    def list(self, **filters: Any) -> tuple[list[Protocol], int]:
        return self.repo.list(**filters)
