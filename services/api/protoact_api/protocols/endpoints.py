from __future__ import annotations

from datetime import datetime
from typing import Annotated

from fastapi import APIRouter, Query, Response, status
from protoact.store.protocols.service import ProtocolService
from starlette.concurrency import run_in_threadpool

from protoact_api.deps import DB, Lims, Outbound, Queue, Reader, Settings, UoW
from protoact_api.encoding import encode_json
from protoact_api.pagination import Page, Paginated
from protoact_api.protocols.schemas import ProtocolCreate, ProtocolOut

router = APIRouter(prefix="/v1/protocols", tags=["protocols"])


@router.post("", status_code=status.HTTP_201_CREATED, response_model=ProtocolOut,
             responses={200: {"description": "The same request again (same external_id, text and fields): "
                                             "the stored protocol"},
                        409: {"description": "Same external_id and text, but a different title, metadata or "
                                             "callback_url"}})
async def create_protocol(body: ProtocolCreate, db: DB, queue: Queue, settings: Settings, outbound: Outbound,
                          principal: Lims) -> Response:
    def write() -> tuple[bytes, str, bool]:
        callback = str(body.callback_url) if body.callback_url else None
        if callback:
            outbound.check(callback, resolve=not outbound.allowlist, pointer="/callback_url")
        with db.unit_of_work(dispatch=queue.dispatch) as uow:
            row, created = ProtocolService(uow.session, principal.tenant_id).create(
                external_id=body.external_id, title=body.title, text=body.text, metadata=body.metadata,
                callback_url=callback, max_bytes=settings.max_protocol_bytes)
            uow.commit()
            return encode_json(ProtocolOut.data(row)), str(row.id), created

    content, pid, created = await run_in_threadpool(write)
    return Response(content=content, media_type="application/json", headers={"Location": f"/v1/protocols/{pid}"},
                    status_code=status.HTTP_201_CREATED if created else status.HTTP_200_OK)


@router.get("", response_model=Paginated[ProtocolOut])
def list_protocols(uow: UoW, principal: Reader, page: Page,
                   external_id: Annotated[str | None, Query(max_length=200)] = None,
                   title: Annotated[str | None, Query(max_length=200, description="substring, case-insensitive")] = None,
                   created_after: datetime | None = None,
                   created_before: datetime | None = None) -> Response:
    rows, total = ProtocolService(uow.session, principal.tenant_id).list(
        external_id=external_id, title_contains=title, created_after=created_after, created_before=created_before,
        limit=page.limit, offset=page.offset)
    nxt = page.offset + page.limit
    return Response(encode_json({"items": [ProtocolOut.data(r) for r in rows], "total": total, "limit": page.limit,
                                 "offset": page.offset, "next_offset": nxt if nxt < total else None}),
                    media_type="application/json")


@router.get("/{protocol_id}", response_model=ProtocolOut)
def get_protocol(protocol_id: str, uow: UoW, principal: Reader) -> Response:
    row = ProtocolService(uow.session, principal.tenant_id).get(protocol_id)
    return Response(encode_json(ProtocolOut.data(row, with_text=True)), media_type="application/json")
