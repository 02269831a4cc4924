from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, Response, status
from protoact.errors import PayloadTooLarge
from protoact.store.batches.service import BatchService

from protoact_api.batches.schemas import BatchAccepted, BatchCreate, BatchOut
from protoact_api.deps import Lims, Reader, Settings, UoW

router = APIRouter(prefix="/v1/batches", tags=["batches"])


@router.post("", status_code=status.HTTP_202_ACCEPTED, response_model=BatchAccepted)
def create_batch(body: BatchCreate, uow: UoW, settings: Settings, principal: Lims, response: Response) -> BatchAccepted:
    if len(body.items) > settings.max_batch_items:
        raise PayloadTooLarge(f"{len(body.items)} items; the limit is {settings.max_batch_items} per batch")
    items = [{**i.model_dump(exclude_none=True), **({"callback_url": str(i.callback_url)} if i.callback_url else {})}
             for i in body.items]
    batch = BatchService(uow.session, stale_after_s=settings.stale_after_s).create(
        items, backend=body.backend, options=body.options.model_dump(), notes=body.notes, name=body.name,
        max_bytes=settings.max_protocol_bytes)
    uow.commit()
    location = f"/v1/batches/{batch.id}"
    response.headers["Location"] = location
    return BatchAccepted(id=batch.id, location=location, item_count=batch.item_count, accepted=len(batch.items),
                         rejected=batch.rejected)


@router.get("/{batch_id}", response_model=BatchOut)
def get_batch(batch_id: str, uow: UoW, settings: Settings, principal: Reader,
              results: Annotated[bool, Query(description="false: counts only (cheap to poll)")] = True) -> BatchOut:
    svc = BatchService(uow.session, stale_after_s=settings.stale_after_s)
    batch = svc.get(batch_id)
    return BatchOut(id=batch.id, name=batch.name, backend=batch.backend, item_count=batch.item_count,
                    created_at=batch.created_at, **svc.summary(batch, with_results=results))
