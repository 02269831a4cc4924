"""Batches: many protocols (new ones or existing ids) parsed at once. Each item is its own parse
job; an item that cannot even be submitted is recorded as rejected and the others go on."""

from __future__ import annotations

import uuid
from typing import Any

from sqlalchemy.orm import Session

from protoact.errors import InputError, NotFound, ProtoActError
from protoact.store.auth.models import DEFAULT_TENANT_ID
from protoact.store.batches.models import Batch
from protoact.store.batches.repository import BatchRepository
from protoact.store.ids import parse_id as to_uuid
from protoact.store.parses.repository import ParseRepository
from protoact.store.parses.service import ParseService
from protoact.store.protocols.service import ProtocolService

STATES = ("queued", "running", "succeeded", "failed")


class BatchService:
    def __init__(self, session: Session, *, stale_after_s: float = 20.0, tenant_id: uuid.UUID | None = None):
        self.session = session
        self.tenant_id = tenant_id
        self.repo = BatchRepository(session)
        self.parses = ParseService(session, stale_after_s=stale_after_s, tenant_id=tenant_id)
        self.protocols = ProtocolService(session, tenant_id)

    def create(self, items: list[dict[str, Any]], *, backend: str, options: dict[str, Any] | None,
               notes: str | None, name: str | None, max_bytes: int, created_by: uuid.UUID | None = None,
               refused: dict[int, ProtoActError] | None = None) -> Batch:
        """`refused`: items the edge already turned down (index -> why); recorded as rejected."""
        if not items:
            raise InputError("a batch needs at least one item", details=[{"pointer": "/items", "message": "empty"}])
        # Refuse a bad backend for the whole batch before anything is written.
        from protoact.pipeline.backends import BACKENDS

        if backend not in BACKENDS:
            raise InputError(f"unknown backend {backend!r}", details=[{"pointer": "/backend",
                                                                       "message": f"one of {', '.join(BACKENDS)}"}])
        batch = Batch(tenant_id=self.tenant_id or DEFAULT_TENANT_ID, name=name, backend=backend, options=options or {}, item_count=len(items), created_by=created_by,
                      rejected=[], items=[])
        self.repo.add(batch)
        rejected: list[dict[str, Any]] = []
        entries: list[dict[str, Any]] = []
        for i, item in enumerate(items):
            pointer = f"/items/{i}"
            if refused and i in refused:
                rejected.append({"index": i, **refused[i].to_problem(instance=pointer)})
                continue
            try:
                with self.session.begin_nested():
                    if item.get("protocol_id"):
                        protocol = self.protocols.get(item["protocol_id"])
                    else:
                        protocol, _ = self.protocols.create(
                            external_id=item["external_id"], title=item.get("title") or item["external_id"],
                            text=item["text"], metadata=item.get("metadata"), callback_url=item.get("callback_url"),
                            max_bytes=max_bytes, created_by=created_by, pointer=pointer)
                    parse = self.parses.create(protocol, backend=backend, options=options,
                                               notes=item.get("notes", notes), batch_id=batch.id)
                entries.append({"index": i, "protocol_id": str(protocol.id), "parse_id": str(parse.id)})
            except ProtoActError as exc:
                rejected.append({"index": i, **exc.to_problem(instance=pointer)})
        batch.rejected = rejected
        batch.items = entries
        self.session.flush()
        return batch

    def get(self, batch_id: str | uuid.UUID) -> Batch:
        row = self.repo.get(to_uuid(batch_id, "batch"))
        if row is None or (self.tenant_id is not None and row.tenant_id != self.tenant_id):
            raise NotFound(f"no batch {str(batch_id)!r}")
        return row

    def list(self, *, limit: int = 50, offset: int = 0) -> tuple[list[Batch], int]:
        return self.repo.list(tenant_id=self.tenant_id, limit=limit, offset=offset)

    def summary(self, batch: Batch, *, with_results: bool = True) -> dict[str, Any]:
        repo = ParseRepository(self.session)
        counts = {s: 0 for s in STATES}
        counts.update(repo.count_by_status(batch.id))
        counts["rejected"] = len(batch.rejected or [])
        done = counts["succeeded"] + counts["failed"] + counts["rejected"]
        if not with_results:
            return {"counts": counts, "done": done == batch.item_count, "results": [], "rejected": batch.rejected or []}
        parses = {p.id: p for p in repo.list_for_batch(batch.id)}
        current = repo.latest_succeeded_many(list(parses))
        results = []
        for entry in batch.items or []:
            p = parses.get(uuid.UUID(entry["parse_id"]))
            if p is None:
                continue
            rev = current.get(p.id)
            results.append({**entry, "status": p.status, "stage": p.stage, "error": p.error,
                            "revision": rev.number if rev else None, "program": rev.program if rev else None})
        done = counts["succeeded"] + counts["failed"] + counts["rejected"]
        return {"counts": counts, "done": done == batch.item_count, "results": results,
                "rejected": batch.rejected or []}
