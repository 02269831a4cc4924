from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, Response, status
from protoact.errors import PayloadTooLarge, ProtoActError
from protoact.store.batches.service import BatchService

from protoact_api.batches.schemas import BatchAccepted, BatchCreate, BatchOut
from protoact_api.deps import Lims, Outbound, Reader, Settings, UoW
from protoact_api.encoding import encode_json

router = APIRouter(prefix="/v1/batches", tags=["batches"])


@router.post("", status_code=status.HTTP_202_ACCEPTED, response_model=BatchAccepted)
def create_batch(body: BatchCreate, uow: UoW, settings: Settings, outbound: Outbound, principal: Lims) -> Response:
    if len(body.items) > settings.max_batch_items:
        raise PayloadTooLarge(f"{len(body.items)} items; the limit is {settings.max_batch_items} per batch")
    items, refused = [], {}
    for i, item in enumerate(body.items):
        entry = item.model_dump(exclude_none=True)
        if item.callback_url:
            entry["callback_url"] = str(item.callback_url)
            try:
                outbound.check(entry["callback_url"], resolve=not outbound.allowlist,
                               pointer=f"/items/{i}/callback_url")
            except ProtoActError as exc:
                refused[i] = exc
        items.append(entry)
    batch = BatchService(uow.session, stale_after_s=settings.stale_after_s, tenant_id=principal.tenant_id).create(
        items, backend=body.backend, options=body.options.model_dump(), notes=body.notes, name=body.name,
        max_bytes=settings.max_protocol_bytes, refused=refused)
    uow.commit()
    location = f"/v1/batches/{batch.id}"
    accepted = {"id": batch.id, "location": location, "item_count": batch.item_count, "accepted": len(batch.items),
                "rejected": batch.rejected}
    return Response(encode_json(accepted), status_code=202, media_type="application/json",
                    headers={"Location": location})


@router.get("/{batch_id}", response_model=BatchOut)
def get_batch(batch_id: str, uow: UoW, settings: Settings, principal: Reader,
              results: Annotated[bool, Query(description="false: counts only (cheap to poll)")] = True) -> Response:
    svc = BatchService(uow.session, stale_after_s=settings.stale_after_s, tenant_id=principal.tenant_id)
    batch = svc.get(batch_id)
    out = {"id": batch.id, "name": batch.name, "backend": batch.backend, "item_count": batch.item_count,
           "created_at": batch.created_at, **svc.summary(batch, with_results=results)}
    return Response(encode_json(out), media_type="application/json")
