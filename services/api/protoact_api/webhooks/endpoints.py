"""Reviewer webhooks. Authenticated by the integration's HMAC (not an API key): headers
X-ProtoAct-Integration, X-ProtoAct-Timestamp (Unix seconds), X-ProtoAct-Delivery (unique id) and
X-ProtoAct-Signature = "sha256=" + hex(HMAC-SHA256(secret, timestamp + "." + raw body))."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Header, Request
from fastapi.responses import JSONResponse
from protoact.store.webhooks.service import WebhookService
from pydantic import ValidationError

from protoact_api.deps import Settings, UoW
from protoact_api.errors import validation_errors
from protoact_api.webhooks.schemas import ReviewNotes, WebhookAck

router = APIRouter(prefix="/v1/webhooks", tags=["webhooks"])


@router.post("/review-notes", response_model=WebhookAck, status_code=202,
             responses={200: {"description": "A repeated delivery: acknowledged, nothing run again"},
                        401: {"description": "Unknown integration, stale timestamp or bad signature"}},
             openapi_extra={"requestBody": {"content": {"application/json": {
                 "schema": ReviewNotes.model_json_schema()}}, "required": True}})
async def review_notes(request: Request, uow: UoW, settings: Settings,
                       x_protoact_integration: Annotated[str | None, Header()] = None,
                       x_protoact_timestamp: Annotated[str | None, Header()] = None,
                       x_protoact_signature: Annotated[str | None, Header()] = None,
                       x_protoact_delivery: Annotated[str | None, Header()] = None) -> JSONResponse:
    raw = await request.body()
    from starlette.concurrency import run_in_threadpool

    def handle() -> JSONResponse:
        svc = WebhookService(uow.session, tolerance_s=settings.webhook_tolerance_s,
                             stale_after_s=settings.stale_after_s)
        integration = svc.verify(x_protoact_integration, x_protoact_timestamp, x_protoact_signature, raw)
        try:
            body = ReviewNotes.model_validate_json(raw)
        except ValidationError as exc:
            raise validation_errors([{**e, "loc": ("body", *e["loc"])} for e in exc.errors()]) from None
        accepted = svc.accept_review_notes(integration, x_protoact_delivery, parse_id=body.parse_id,
                                           notes=body.notes, author=body.author)
        uow.commit()
        rev = accepted.revision
        ack = WebhookAck(delivery_id=accepted.delivery.delivery_id, duplicate=accepted.duplicate,
                         parse_id=accepted.delivery.parse_id, revision_id=rev.id if rev else None,
                         revision=rev.number if rev else None,
                         location=f"/v1/parses/{rev.parse_id}/revisions/{rev.number}" if rev else None)
        return JSONResponse(ack.model_dump(mode="json"), status_code=200 if accepted.duplicate else 202)

    return await run_in_threadpool(handle)
