from __future__ import annotations

import hashlib
import json
from typing import Annotated, Any

from fastapi import APIRouter, Header, Query, Response, status
from protoact.errors import Conflict
from protoact.store.parses.service import ParseService, diff_revisions, revision_diff, revision_diffs
from protoact.store.protocols.service import ProtocolService
from starlette.concurrency import run_in_threadpool

from protoact_api.deps import DB, Lims, Reader, Reviewer, Settings, UoW
from protoact_api.encoding import encode_json
from protoact_api.parses.schemas import (
    ApprovalOut,
    EventOut,
    ParseAccepted,
    ParseCreate,
    ParseOut,
    RevertCreate,
    ReviewNotesCreate,
    RevisionCreate,
    RevisionDiffOut,
    RevisionOut,
)

router = APIRouter(tags=["parses"])
NOT_MODIFIED = {304: {"description": "Not modified (If-None-Match matched the ETag)"}}


def _service(uow: Any, settings: Any, principal: Any) -> ParseService:
    return ParseService(uow.session, stale_after_s=settings.stale_after_s, tenant_id=principal.tenant_id)


def _json(data: Any, status_code: int = 200, headers: dict[str, str] | None = None) -> Response:
    return Response(encode_json(data), status_code=status_code, media_type="application/json", headers=headers)


def _conditional(body: bytes, if_none_match: str | None, headers: dict[str, str]) -> Response:
    etag = f'"{hashlib.sha256(body).hexdigest()[:32]}"'
    headers = {**headers, "ETag": etag, "Cache-Control": "no-cache"}
    if if_none_match and (if_none_match.strip() == "*" or etag in [t.strip() for t in if_none_match.split(",")]):
        return Response(status_code=304, headers=headers)
    return Response(content=body, media_type="application/json", headers=headers)


@router.post("/v1/protocols/{protocol_id}/parses", status_code=status.HTTP_202_ACCEPTED,
             response_model=ParseAccepted)
def create_parse(protocol_id: str, body: ParseCreate, uow: UoW, settings: Settings, principal: Lims) -> Response:
    protocol = ProtocolService(uow.session, principal.tenant_id).get(protocol_id)
    parse = _service(uow, settings, principal).create(protocol, backend=body.backend,
                                                      options=body.options.model_dump(), notes=body.notes)
    uow.commit()
    location = f"/v1/parses/{parse.id}"
    return _json({"id": parse.id, "status": parse.status, "location": location}, 202, {"Location": location})


@router.get("/v1/protocols/{protocol_id}/parses", response_model=list[ParseOut])
def list_protocol_parses(protocol_id: str, uow: UoW, settings: Settings, principal: Reader) -> Response:
    protocol = ProtocolService(uow.session, principal.tenant_id).get(protocol_id)
    svc = _service(uow, settings, principal)
    found = svc.for_protocol(protocol)
    approvals = svc.latest_approvals([p.id for p, _ in found])
    return _json([ParseOut.data(p, rev, approvals.get(p.id)) for p, rev in found])


@router.get("/v1/parses/{parse_id}", response_model=ParseOut, responses=NOT_MODIFIED)
async def get_parse(parse_id: str, db: DB, settings: Settings, principal: Reader,
                    if_none_match: Annotated[str | None, Header()] = None) -> Response:
    # The hot polling endpoint: one thread-pool hop for one SQL statement, the stored JSON passed
    # through as stored (never decoded and re-encoded), and an ETag so that a poller that has seen
    # this state gets a bodiless 304.
    def read() -> bytes:
        with db.read_only() as uow:
            return encode_json(_service(uow, settings, principal).current_view(parse_id))

    return _conditional(await run_in_threadpool(read), if_none_match, {})


@router.get("/v1/parses/{parse_id}/program", responses={200: {"content": {"application/json": {}}}, **NOT_MODIFIED,
                                                        404: {"description": "approved=true and none approved"}})
def get_program(parse_id: str, uow: UoW, settings: Settings, principal: Reader,
                approved: Annotated[bool, Query(description="Only the program of the latest approved "
                                                            "revision (404 until a reviewer approves one)")] = False,
                if_none_match: Annotated[str | None, Header()] = None) -> Response:
    svc = _service(uow, settings, principal)
    parse = svc.get(parse_id)
    extra: dict[str, str] = {}
    if approved:
        rev, approval = svc.approved_revision(parse)
        extra = {"X-ProtoAct-Approved-By": approval.approved_by,
                 "X-ProtoAct-Approved-At": approval.approved_at.isoformat()}
    else:
        rev = svc.current_revision(parse)
    if rev is None or rev.program is None:
        raise Conflict(f"parse {parse.id} has no program yet (status {parse.status})")
    body = json.dumps(rev.program, ensure_ascii=False, separators=(",", ":"), sort_keys=True).encode("utf-8")
    return _conditional(body, if_none_match, {"X-ProtoAct-Revision": str(rev.number), **extra})


@router.get("/v1/parses/{parse_id}/revisions", response_model=list[RevisionOut])
def list_revisions(parse_id: str, uow: UoW, settings: Settings, principal: Reader) -> Response:
    svc = _service(uow, settings, principal)
    parse = svc.get(parse_id)
    revisions = svc.revisions(parse)
    approvals = {a.revision_number: a for a in svc.approvals(parse)}
    return _json([RevisionOut.of(r, d, approvals.get(r.number)).model_dump(mode="json")
                  for r, d in zip(revisions, revision_diffs(revisions), strict=True)])


@router.get("/v1/parses/{parse_id}/revisions/{number}", response_model=RevisionOut)
def get_revision(parse_id: str, number: int, uow: UoW, settings: Settings, principal: Reader) -> Response:
    """One revision, with its diff against the previous succeeded revision (`diff.against`)."""
    svc = _service(uow, settings, principal)
    parse = svc.get(parse_id)
    rev = svc.get_revision(parse, number)
    approvals = {a.revision_number: a for a in svc.approvals(parse)}
    return _json(RevisionOut.of(rev, revision_diff(rev, svc.previous_succeeded(rev)),
                                approvals.get(number)).model_dump(mode="json"))


@router.get("/v1/parses/{parse_id}/diff", response_model=RevisionDiffOut)
def diff_two_revisions(parse_id: str, uow: UoW, settings: Settings, principal: Reader,
                       from_revision: Annotated[int, Query(alias="from", ge=1, le=2**31 - 1)],
                       to_revision: Annotated[int, Query(alias="to", ge=1, le=2**31 - 1)]) -> Response:
    """Unified diffs of Y1 and of the program between any two revisions of a parse."""
    svc = _service(uow, settings, principal)
    parse = svc.get(parse_id)
    d = diff_revisions(svc.get_revision(parse, from_revision), svc.get_revision(parse, to_revision))
    return _json({"parse_id": parse.id, "from_revision": from_revision, "to_revision": to_revision, "y1": d["y1"],
                  "program": d["program"]})


@router.post("/v1/parses/{parse_id}/revisions/{number}/revert", response_model=RevisionOut,
             status_code=status.HTTP_201_CREATED)
def revert_to_revision(parse_id: str, number: int, uow: UoW, settings: Settings, principal: Reviewer,
                       body: RevertCreate | None = None) -> Response:
    """A new revision equal to revision `number`; the revisions in between are kept."""
    body = body or RevertCreate()
    svc = _service(uow, settings, principal)
    parse = svc.get(parse_id)
    rev = svc.revert(parse, number, author=body.author or principal.name, notes=body.notes)
    uow.commit()
    return _json(RevisionOut.of(rev, revision_diff(rev, svc.previous_succeeded(rev))).model_dump(mode="json"), 201,
                 {"Location": f"/v1/parses/{parse.id}/revisions/{rev.number}"})


@router.post("/v1/parses/{parse_id}/revisions/{number}/approval", response_model=ApprovalOut,
             status_code=status.HTTP_201_CREATED,
             responses={200: {"description": "Approved before: the recorded approval", "model": ApprovalOut},
                        409: {"description": "The revision has not succeeded or has validation problems"}})
def approve_revision(parse_id: str, number: int, uow: UoW, settings: Settings, principal: Reviewer) -> Response:
    """Approve revision `number` (recorded with the approving key's name and the time)."""
    svc = _service(uow, settings, principal)
    approval, created = svc.approve(svc.get(parse_id), number, approved_by=principal.name, key_id=principal.key_id)
    uow.commit()
    return _json(ApprovalOut.data(approval), 201 if created else 200)


@router.post("/v1/parses/{parse_id}", response_model=RevisionOut, status_code=status.HTTP_202_ACCEPTED)
def send_review_notes(parse_id: str, body: ReviewNotesCreate, uow: UoW, settings: Settings,
                      principal: Reviewer) -> Response:
    """Reviewer notes over REST: the same service call as the signed webhook and the reviewer page."""
    svc = _service(uow, settings, principal)
    rev = svc.add_review_notes(svc.get(parse_id), notes=body.notes, author=body.author or principal.name)
    uow.commit()
    location = f"/v1/parses/{parse_id}/revisions/{rev.number}"
    return _json(RevisionOut.of(rev).model_dump(mode="json"), status.HTTP_202_ACCEPTED, {"Location": location})


@router.post("/v1/parses/{parse_id}/revisions", response_model=RevisionOut, status_code=status.HTTP_201_CREATED,
             responses={202: {"description": "An edited Y1: queued for ActSchema", "model": RevisionOut}})
def create_revision(parse_id: str, body: RevisionCreate, uow: UoW, settings: Settings,
                    principal: Reviewer) -> Response:
    svc = _service(uow, settings, principal)
    parse = svc.get(parse_id)
    if body.program is not None:
        rev = svc.add_edited_program(parse, program=body.program, author=body.author, notes=body.notes)
        code = status.HTTP_201_CREATED
    else:
        rev = svc.add_edited_y1(parse, y1=body.y1 or "", author=body.author, notes=body.notes)
        code = status.HTTP_202_ACCEPTED
    uow.commit()
    location = f"/v1/parses/{parse.id}/revisions/{rev.number}"
    return _json(RevisionOut.of(rev).model_dump(mode="json"), code, {"Location": location})


@router.get("/v1/parses/{parse_id}/events", response_model=list[EventOut])
def list_events(parse_id: str, uow: UoW, settings: Settings, principal: Reader) -> Response:
    svc = _service(uow, settings, principal)
    return _json([{"kind": e.kind, "stage": e.stage, "revision_id": e.revision_id, "detail": e.detail,
                   "created_at": e.created_at} for e in svc.events(svc.get(parse_id))])
