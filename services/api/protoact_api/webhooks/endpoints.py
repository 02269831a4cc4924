"""Reviewer webhooks, authenticated by Standard Webhooks signatures (not an API key): headers
`webhook-id` (unique per message, kept across retries), `webhook-timestamp` (integer Unix seconds,
within PROTOACT_WEBHOOK_TOLERANCE_S of now), `webhook-signature` (`v1,<base64 HMAC-SHA256 over
"id.timestamp.body">` with the integration's secret). The integration is named by its id in the
path; unknown, revoked and wrongly signed requests get the same 401."""

from __future__ import annotations

from fastapi import APIRouter, Request
from fastapi.responses import Response
from protoact.store.webhooks.service import WebhookService
from pydantic import ValidationError
from starlette.concurrency import run_in_threadpool

from protoact_api.deps import Settings, UoW
from protoact_api.encoding import encode_json
from protoact_api.errors import validation_errors
from protoact_api.webhooks.schemas import ReviewNotes, WebhookAck

router = APIRouter(prefix="/v1/webhooks", tags=["webhooks"])
SIGNATURE_HEADERS = [{"name": n, "in": "header", "required": True, "schema": {"type": "string"}, "description": d}
                     for n, d in (("webhook-id", "Unique message id (1-200 printable ASCII characters)"),
                                  ("webhook-timestamp", "Integer Unix seconds"),
                                  ("webhook-signature", "v1,<base64 signature>, several separated by spaces"))]


@router.post("/{integration_id}/review-notes", response_model=WebhookAck, status_code=202,
             responses={200: {"description": "A repeated message id: acknowledged, nothing run again",
                              "model": WebhookAck},
                        401: {"description": "Missing or malformed signature headers, a timestamp outside the "
                                             "window, or no matching signature"}},
             openapi_extra={"requestBody": {"content": {"application/json": {
                 "schema": ReviewNotes.model_json_schema()}}, "required": True}, "parameters": SIGNATURE_HEADERS})
async def review_notes(integration_id: str, request: Request, uow: UoW, settings: Settings) -> Response:
    raw = await request.body()
    headers = dict(request.headers)

    def handle() -> Response:
        svc = WebhookService(uow.session, tolerance_s=settings.webhook_tolerance_s,
                             stale_after_s=settings.stale_after_s)
        integration, msg_id = svc.verify(integration_id, headers, raw)
        try:
            body = ReviewNotes.model_validate_json(raw)
        except ValidationError as exc:
            raise validation_errors([{**e, "loc": ("body", *e["loc"])} for e in exc.errors()]) from None
        accepted = svc.accept_review_notes(integration, msg_id, parse_id=body.parse_id, notes=body.notes,
                                           author=body.author)
        uow.commit()
        rev = accepted.revision
        ack = {"delivery_id": accepted.delivery.delivery_id, "duplicate": accepted.duplicate,
               "parse_id": accepted.delivery.parse_id, "revision_id": rev.id if rev else None,
               "revision": rev.number if rev else None,
               "location": f"/v1/parses/{rev.parse_id}/revisions/{rev.number}" if rev else None}
        return Response(encode_json(ack), status_code=200 if accepted.duplicate else 202,
                        media_type="application/json")

    return await run_in_threadpool(handle)
