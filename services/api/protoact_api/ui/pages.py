"""The reviewer pages (/ui). Every page reads through the same store services as the REST
endpoints; every form goes through the same service calls as its REST (or webhook) counterpart:
notes -> `ParseService.add_review_notes` (what the signed webhook calls), Y1 edit ->
`add_edited_y1`, revert -> `revert`, approval -> `approve`."""

from __future__ import annotations

import math
import re
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any
from urllib.parse import urlencode

from fastapi import APIRouter, Form, Query, Request
from fastapi.responses import HTMLResponse, RedirectResponse, Response
from fastapi.templating import Jinja2Templates
from protoact.errors import Conflict, InputError, NotFound, ProtoActError, Unauthorized
from protoact.store.batches.service import BatchService
from protoact.store.parses.models import ACTIVE, JobStatus
from protoact.store.parses.service import ParseService, diff_revisions, revision_diff
from protoact.store.protocols.service import ProtocolService
from protoact.store.sessions.service import SessionService, SignedIn
from protoact.store.sim.service import SimService

from protoact_api.deps import DB, Settings, UoW
from protoact_api.ui import views
from protoact_api.ui.session import (
    LOGIN_CSRF_COOKIE,
    SESSION_COOKIE,
    Reviewer,
    ReviewerForm,
    clear_cookie,
    new_login_token,
    set_cookie,
    tokens_match,
)

HERE = Path(__file__).resolve().parent
templates = Jinja2Templates(directory=str(HERE / "templates"))
router = APIRouter(prefix="/ui", include_in_schema=False)

PAGE_SIZE = 25
PARSE_STATUSES = ("queued", "running", "succeeded", "failed")
SECURITY_HEADERS = {
    "Content-Security-Policy": "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data:; "
                               "media-src 'self'; form-action 'self'; frame-ancestors 'none'; base-uri 'none'",
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "same-origin",
    "Cache-Control": "no-store",
}
LOGIN_REASONS = {
    "session_expired": "Your session expired. Sign in again.",
    "not_signed_in": "Sign in to continue.",
    "signed_out": "You are signed out.",
    "unauthorized": "Your API key is no longer valid. Sign in again.",
}


def render(request: Request, name: str, context: dict[str, Any], status: int = 200,
           headers: dict[str, str] | None = None) -> HTMLResponse:
    who = context.get("who") or getattr(request.state, "reviewer", None)
    resp = templates.TemplateResponse(request, name, {"who": who, **context}, status_code=status)
    resp.headers.update({**SECURITY_HEADERS, **(headers or {})})
    return resp


def redirect(url: str) -> RedirectResponse:
    return RedirectResponse(url, status_code=303)


def _service(uow: Any, settings: Any, who: SignedIn) -> ParseService:
    """Every read and write of the pages is the signed-in key's tenant's, as for its REST calls."""
    return ParseService(uow.session, stale_after_s=settings.stale_after_s, tenant_id=who.principal.tenant_id)


def _pager(total: int, offset: int, params: dict[str, Any]) -> dict[str, Any]:
    keep = {k: v for k, v in params.items() if v not in (None, "")}

    def link(off: int) -> str:
        return "?" + urlencode({**keep, "offset": off})

    return {"total": total, "first": offset + 1 if total else 0, "last": min(offset + PAGE_SIZE, total),
            "prev": link(max(0, offset - PAGE_SIZE)) if offset > 0 else None,
            "next": link(offset + PAGE_SIZE) if offset + PAGE_SIZE < total else None,
            "page": offset // PAGE_SIZE + 1, "pages": max(1, math.ceil(total / PAGE_SIZE))}


def _safe_next(target: str | None) -> str:
    # Only our own pages: no scheme, no other host, no protocol-relative "//".
    if target and target.startswith("/ui") and not target.startswith("//") and "\\" not in target:
        return target
    return "/ui/parses"


Offset = Annotated[int, Query(ge=0)]


# -- signing in ---------------------------------------------------------------------------------
@router.get("", response_class=HTMLResponse)
def home() -> Response:
    return redirect("/ui/parses")


def _login_page(request: Request, settings: Any, *, message: str | None, error: str | None, next_url: str,
                status: int = 200) -> HTMLResponse:
    token = new_login_token()
    resp = render(request, "login.html", {"message": message, "error": error, "next": next_url,
                                          "login_csrf": token, "who": None}, status=status)
    set_cookie(resp, LOGIN_CSRF_COOKIE, token, secure=settings.ui_cookie_secure, max_age=3600)
    return resp


@router.get("/login", response_class=HTMLResponse)
def login_form(request: Request, settings: Settings, reason: str | None = None,
               next: Annotated[str | None, Query(max_length=2000)] = None) -> HTMLResponse:
    return _login_page(request, settings, message=LOGIN_REASONS.get(reason or ""), error=None,
                       next_url=_safe_next(next))


@router.post("/login", response_class=HTMLResponse)
async def login(request: Request, uow: UoW, settings: Settings, api_key: Annotated[str, Form(max_length=500)] = "",
                csrf_token: Annotated[str, Form(max_length=200)] = "",
                next: Annotated[str, Form(max_length=2000)] = "") -> Response:
    from starlette.concurrency import run_in_threadpool

    next_url = _safe_next(next)
    if not tokens_match(csrf_token, request.cookies.get(LOGIN_CSRF_COOKIE)):
        return _login_page(request, settings, message=None, next_url=next_url, status=403,
                           error="The sign-in form was stale or incomplete (security token). Try again.")
    # The REST gate's limit on failed authentications per address holds here too.
    limiter, client = request.app.state.limiter, (request.client.host if request.client else "unknown")
    verdict = await limiter.failures_exhausted(client)
    if not verdict.allowed:
        resp = _login_page(request, settings, message=None, next_url=next_url, status=429,
                           error=f"Too many failed sign-ins from this address; try again in {verdict.retry_after_s} s.")
        resp.headers["Retry-After"] = str(verdict.retry_after_s)
        return resp

    def sign_in() -> str:
        _, token = SessionService(uow.session, ttl_s=settings.ui_session_ttl_s).sign_in(api_key)
        uow.commit()
        return token

    try:
        token = await run_in_threadpool(sign_in)
    except ProtoActError as exc:
        if isinstance(exc, Unauthorized):
            await limiter.failed(client)
        return _login_page(request, settings, message=None, next_url=next_url, status=exc.status,
                           error=f"Not signed in: {exc}")
    resp = redirect(next_url)
    set_cookie(resp, SESSION_COOKIE, token, secure=settings.ui_cookie_secure, max_age=int(settings.ui_session_ttl_s))
    clear_cookie(resp, LOGIN_CSRF_COOKIE, secure=settings.ui_cookie_secure)
    return resp


@router.post("/logout")
def logout(request: Request, who: ReviewerForm, uow: UoW, settings: Settings) -> Response:
    SessionService(uow.session, ttl_s=settings.ui_session_ttl_s).sign_out(request.cookies.get(SESSION_COOKIE))
    uow.commit()
    resp = redirect("/ui/login?reason=signed_out")
    clear_cookie(resp, SESSION_COOKIE, secure=settings.ui_cookie_secure)
    return resp


# -- lists --------------------------------------------------------------------------------------
@router.get("/parses", response_class=HTMLResponse)
def parse_list(request: Request, who: Reviewer, uow: UoW, settings: Settings,
               q: Annotated[str, Query(max_length=200)] = "", status: Annotated[str, Query(max_length=20)] = "",
               batch: Annotated[str, Query(max_length=64)] = "", offset: Offset = 0) -> HTMLResponse:
    svc = _service(uow, settings, who)
    if status and status not in PARSE_STATUSES:
        raise InputError(f"unknown status {status!r}; choose one of {', '.join(PARSE_STATUSES)}")
    batch_id = None
    if batch:
        try:
            batch_id = uuid.UUID(batch)
        except ValueError:
            raise InputError(f"{batch!r} is not a batch id") from None
    rows, total = svc.search(status=status or None, text=q.strip() or None, batch_id=batch_id, limit=PAGE_SIZE,
                             offset=offset)
    current = svc.current_revisions([p.id for p in rows])
    approvals = svc.latest_approvals([p.id for p in rows])
    return render(request, "parses.html", {
        "who": who, "nav": "parses", "rows": rows, "current": current, "approvals": approvals, "q": q,
        "status": status, "batch": batch, "statuses": PARSE_STATUSES,
        "pager": _pager(total, offset, {"q": q, "status": status, "batch": batch})})


@router.get("/protocols", response_class=HTMLResponse)
def protocol_list(request: Request, who: Reviewer, uow: UoW, q: Annotated[str, Query(max_length=200)] = "",
                  offset: Offset = 0) -> HTMLResponse:
    rows, total = ProtocolService(uow.session, who.principal.tenant_id).list(title_contains=q.strip() or None, limit=PAGE_SIZE, offset=offset)
    return render(request, "protocols.html", {"who": who, "nav": "protocols", "rows": rows, "q": q,
                                              "pager": _pager(total, offset, {"q": q})})


@router.get("/protocols/{protocol_id}", response_class=HTMLResponse)
def protocol_page(request: Request, protocol_id: str, who: Reviewer, uow: UoW, settings: Settings,
                  offset: Offset = 0) -> HTMLResponse:
    protocol = ProtocolService(uow.session, who.principal.tenant_id).get(protocol_id)
    svc = _service(uow, settings, who)
    rows, total = svc.search(protocol_id=protocol.id, limit=PAGE_SIZE, offset=offset)
    return render(request, "protocol.html", {"who": who, "nav": "protocols", "protocol": protocol, "rows": rows,
                                             "current": svc.current_revisions([p.id for p in rows]),
                                             "approvals": svc.latest_approvals([p.id for p in rows]),
                                             "pager": _pager(total, offset, {})})


@router.get("/batches", response_class=HTMLResponse)
def batch_list(request: Request, who: Reviewer, uow: UoW, settings: Settings, offset: Offset = 0) -> HTMLResponse:
    svc = BatchService(uow.session, stale_after_s=settings.stale_after_s, tenant_id=who.principal.tenant_id)
    rows, total = svc.list(limit=PAGE_SIZE, offset=offset)
    summaries = {b.id: svc.summary(b, with_results=False) for b in rows}
    return render(request, "batches.html", {"who": who, "nav": "batches", "rows": rows, "summaries": summaries,
                                            "pager": _pager(total, offset, {})})


def _batch_context(uow: Any, settings: Any, who: SignedIn, batch_id: str) -> dict[str, Any]:
    svc = BatchService(uow.session, stale_after_s=settings.stale_after_s, tenant_id=who.principal.tenant_id)
    batch = svc.get(batch_id)
    summary = svc.summary(batch, with_results=False)
    counts = summary["counts"]
    finished = counts["succeeded"] + counts["failed"] + counts["rejected"]
    return {"batch": batch, "counts": counts, "done": summary["done"], "finished": finished,
            "rejected": summary["rejected"]}


@router.get("/batches/{batch_id}", response_class=HTMLResponse)
def batch_page(request: Request, batch_id: str, who: Reviewer, uow: UoW, settings: Settings) -> HTMLResponse:
    return render(request, "batch.html", {"who": who, "nav": "batches", **_batch_context(uow, settings, who, batch_id)})


@router.get("/batches/{batch_id}/progress", response_class=HTMLResponse)
def batch_progress(request: Request, batch_id: str, who: Reviewer, uow: UoW, settings: Settings) -> HTMLResponse:
    return render(request, "_batch_progress.html", {"who": who, **_batch_context(uow, settings, who, batch_id)})


# -- a parse ------------------------------------------------------------------------------------
def _parse_context(uow: Any, settings: Any, who: SignedIn, parse_id: str, rev_number: int | None) -> dict[str, Any]:
    svc = _service(uow, settings, who)
    parse = svc.get(parse_id)
    protocol = parse.protocol
    revisions = svc.revisions(parse)
    approvals = {a.revision_number: a for a in svc.approvals(parse)}
    latest_approval = max(approvals.values(), key=lambda a: (a.approved_at, a.revision_number), default=None)
    succeeded = [r for r in revisions if r.status == JobStatus.SUCCEEDED.value]
    if rev_number is not None:
        rev = svc.get_revision(parse, rev_number)
    else:
        rev = succeeded[-1] if succeeded else None
    pending = [r for r in revisions if r.status in ACTIVE]
    text = protocol.text
    ctx: dict[str, Any] = {
        "parse": parse, "protocol": protocol, "revisions": revisions, "approvals": approvals,
        "latest_approval": latest_approval, "rev": rev, "pending": pending, "succeeded_numbers": [r.number for r in succeeded],
        "y0": (parse.rag_result or {}).get("y0"), "running": parse.status in ACTIVE,
        "blocks": views.text_blocks(text, [], []), "stages": [], "loose_problems": [], "counts": None,
        "has_trace": False, "has_sentences": False, "diff": None, "statuses": views.STATUS_LABELS,
    }
    if rev is not None and rev.status == JobStatus.SUCCEEDED.value:
        trace, sentences = rev.trace or [], rev.sentences or []
        violations = (rev.validation or {}).get("violations") or []
        stages, loose = views.outline(rev.program, trace, text, violations)
        d = revision_diff(rev, svc.previous_succeeded(rev))
        ctx.update(blocks=views.text_blocks(text, sentences, trace), stages=stages, loose_problems=loose,
                   counts=views.status_counts(sentences) if sentences else None, has_trace=bool(trace),
                   has_sentences=bool(sentences), unmapped=[b for b in views.text_blocks(text, sentences, [])
                                                           if b.status not in (None, "mapped")],
                   diff={"against": d["against"], "y1": views.diff_lines(d["y1"]),
                         "program": views.diff_lines(d["program"])})
    return ctx


def _parse_page(request: Request, who: Any, uow: Any, settings: Any, parse_id: str, rev: int | None, *,
                status: int = 200, **extra: Any) -> HTMLResponse:
    ctx = _parse_context(uow, settings, who, parse_id, rev)
    return render(request, "parse.html", {"who": who, "nav": "parses", **ctx, **extra}, status=status)


@router.get("/parses/{parse_id}", response_class=HTMLResponse)
def parse_page(request: Request, parse_id: str, who: Reviewer, uow: UoW, settings: Settings,
               rev: Annotated[int | None, Query(ge=1)] = None) -> HTMLResponse:
    return _parse_page(request, who, uow, settings, parse_id, rev)


@router.get("/parses/{parse_id}/status", response_class=HTMLResponse)
def parse_status(request: Request, parse_id: str, who: Reviewer, uow: UoW, settings: Settings,
                 rev: Annotated[int | None, Query(ge=1)] = None) -> HTMLResponse:
    """Polled by htmx while the parse (or revision `rev`) runs; once it has finished the page reloads."""
    svc = _service(uow, settings, who)
    parse = svc.get(parse_id)
    job = svc.get_revision(parse, rev) if rev is not None else parse
    if job.status not in ACTIVE:
        return render(request, "_running.html", {"who": who, "parse": parse, "job": job, "rev_number": rev,
                                                 "done": True}, headers={"HX-Refresh": "true"})
    return render(request, "_running.html", {"who": who, "parse": parse, "job": job, "rev_number": rev, "done": False})


def _form_failed(request: Request, who: Any, uow: Any, settings: Any, parse_id: str, form: str, exc: ProtoActError,
                 rev: int | None = None, **values: Any) -> HTMLResponse:
    uow.rollback()  # nothing of the refused form is stored
    return _parse_page(request, who, uow, settings, parse_id, rev, status=exc.status,
                       form_error={"form": form, "message": str(exc)}, **values)


def _act(request: Request, who: Any, uow: Any, settings: Any, parse_id: str, form: str,
         action: Callable[[ParseService, Any], int], *, rev_on_error: int | None = None, **kept: Any) -> Response:
    """Run one form's service call; on success commit and show the revision it names, otherwise show
    the page again with the reason at the form (and the reviewer's input kept), storing nothing.
    A revision or parse that does not exist is the not-found page."""
    svc = _service(uow, settings, who)
    parse = svc.get(parse_id)
    try:
        number = action(svc, parse)
    except NotFound:
        raise
    except ProtoActError as exc:
        return _form_failed(request, who, uow, settings, parse_id, form, exc, rev=rev_on_error, **kept)
    uow.commit()
    return redirect(f"/ui/parses/{parse.id}?rev={number}")


@router.post("/parses/{parse_id}/notes", response_class=HTMLResponse)
def send_notes(request: Request, parse_id: str, who: ReviewerForm, uow: UoW, settings: Settings,
               notes: Annotated[str, Form(max_length=100_000)] = "") -> Response:
    return _act(request, who, uow, settings, parse_id, "notes", lambda svc, parse: svc.add_review_notes(
        parse, notes=notes, author=who.principal.name).number, notes_value=notes)


@router.post("/parses/{parse_id}/y1", response_class=HTMLResponse)
def edit_y1(request: Request, parse_id: str, who: ReviewerForm, uow: UoW, settings: Settings,
            y1: Annotated[str, Form(max_length=1_000_000)] = "",
            comment: Annotated[str, Form(max_length=100_000)] = "") -> Response:
    def edit(svc: ParseService, parse: Any) -> int:
        if not y1.strip():
            raise InputError("the edited Y1 is empty")
        return svc.add_edited_y1(parse, y1=y1, author=who.principal.name, notes=comment.strip() or None).number

    return _act(request, who, uow, settings, parse_id, "y1", edit, y1_value=y1)


@router.post("/parses/{parse_id}/revisions/{number}/revert", response_class=HTMLResponse)
def revert(request: Request, parse_id: str, number: int, who: ReviewerForm, uow: UoW, settings: Settings) -> Response:
    return _act(request, who, uow, settings, parse_id, "revisions", lambda svc, parse: svc.revert(
        parse, number, author=who.principal.name, notes=f"revert to revision {number}").number)


@router.post("/parses/{parse_id}/revisions/{number}/approve", response_class=HTMLResponse)
def approve(request: Request, parse_id: str, number: int, who: ReviewerForm, uow: UoW, settings: Settings) -> Response:
    def approve_it(svc: ParseService, parse: Any) -> int:
        svc.approve(parse, number, approved_by=who.principal.name, key_id=who.principal.key_id)
        return number

    return _act(request, who, uow, settings, parse_id, "approve", approve_it, rev_on_error=number)


@router.get("/parses/{parse_id}/diff", response_class=HTMLResponse)
def diff_page(request: Request, parse_id: str, who: Reviewer, uow: UoW, settings: Settings,
              a: Annotated[int, Query(ge=1)], b: Annotated[int, Query(ge=1)]) -> HTMLResponse:
    svc = _service(uow, settings, who)
    parse = svc.get(parse_id)
    old, new = svc.get_revision(parse, a), svc.get_revision(parse, b)
    for r in (old, new):
        if r.status != JobStatus.SUCCEEDED.value:
            raise Conflict(f"revision {r.number} is {r.status}; only finished revisions can be compared")
    d = diff_revisions(old, new)
    return render(request, "diff.html", {"who": who, "nav": "parses", "parse": parse, "protocol": parse.protocol,
                                         "old": old, "new": new, "y1": views.diff_lines(d["y1"]),
                                         "program": views.diff_lines(d["program"]),
                                         "revisions": svc.revisions(parse)})


# -- simulator evaluations ----------------------------------------------------------------------
@router.get("/sim", response_class=HTMLResponse)
def sim_list(request: Request, who: Reviewer, uow: UoW, offset: Offset = 0) -> HTMLResponse:
    rows, total = SimService(uow.session, who.principal.tenant_id).list(limit=PAGE_SIZE, offset=offset)
    return render(request, "sim_list.html", {"who": who, "nav": "sim", "rows": rows,
                                             "pager": _pager(total, offset, {})})


VIDEO_NAME = re.compile(r"^(?P<task>[a-z0-9_]+)_ep(?P<episode>\d+)_(?P<status>[a-z_]+)\.(?P<ext>mp4|gif)$")


def _videos(row: Any) -> list[dict[str, str]]:
    out = []
    for name in row.videos or []:
        m = VIDEO_NAME.match(str(name))
        if m:
            out.append({"name": str(name), **m.groupdict()})
    return out


@router.get("/sim/{sim_id}", response_class=HTMLResponse)
def sim_page(request: Request, sim_id: str, who: Reviewer, uow: UoW) -> HTMLResponse:
    row = SimService(uow.session, who.principal.tenant_id).get(sim_id)
    return render(request, "sim.html", {"who": who, "nav": "sim", "sim": row, "videos": _videos(row),
                                        "running": row.status in ("queued", "running")})


@router.get("/sim/{sim_id}/videos/{name}")
async def sim_video(sim_id: str, name: str, who: Reviewer, db: DB, settings: Settings) -> Response:
    """An episode video, streamed from sim_runner (which keeps the files with its job)."""
    import httpx
    from fastapi.responses import StreamingResponse
    from starlette.concurrency import run_in_threadpool

    def lookup() -> tuple[str, list[dict[str, str]]]:
        with db.read_only() as uow:
            row = SimService(uow.session, who.principal.tenant_id).get(sim_id)
            return row.remote_id or "", _videos(row)

    remote_id, videos = await run_in_threadpool(lookup)
    if not remote_id or name not in {v["name"] for v in videos}:
        raise NotFound(f"sim evaluation {sim_id} has no video {name!r}")
    url = f"{settings.sim_runner_url.rstrip('/')}/v1/evaluations/{remote_id}/videos/{name}"
    client = httpx.AsyncClient(timeout=30, follow_redirects=False)
    try:
        upstream = await client.send(client.build_request("GET", url), stream=True)
    except httpx.HTTPError as exc:
        await client.aclose()
        from protoact.errors import Unavailable

        raise Unavailable(f"sim_runner did not answer for this video: {exc}") from None
    if upstream.status_code != 200:
        await upstream.aclose()
        await client.aclose()
        raise NotFound(f"sim_runner has no video {name!r} for this evaluation (HTTP {upstream.status_code})")

    async def body():
        try:
            async for chunk in upstream.aiter_bytes():
                yield chunk
        finally:
            await upstream.aclose()
            await client.aclose()

    media = "video/mp4" if name.endswith(".mp4") else "image/gif"
    return StreamingResponse(body(), media_type=media, headers={"Cache-Control": "private, max-age=3600",
                                                                "X-Content-Type-Options": "nosniff"})
