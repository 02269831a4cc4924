"""Signing in to the reviewer pages: the session cookie (HttpOnly, SameSite=Strict, path /ui) and
the CSRF token every form carries. The key check itself is `SessionService` -> `AuthService`, the
code REST requests go through."""

from __future__ import annotations

import hmac
import secrets
from typing import Annotated

from fastapi import Depends, Request, Response
from protoact.errors import Forbidden
from protoact.store.sessions.service import SessionService, SignedIn
from starlette.concurrency import run_in_threadpool

from protoact_api.deps import DB, Settings

SESSION_COOKIE = "protoact_session"
LOGIN_CSRF_COOKIE = "protoact_login_csrf"
COOKIE_PATH = "/ui"


class CsrfRefused(Forbidden):
    code = "csrf_refused"
    title = "Form refused"


def set_cookie(response: Response, name: str, value: str, *, secure: bool, max_age: int | None = None) -> None:
    response.set_cookie(name, value, max_age=max_age, path=COOKIE_PATH, secure=secure, httponly=True,
                        samesite="strict")


def clear_cookie(response: Response, name: str, *, secure: bool) -> None:
    response.delete_cookie(name, path=COOKIE_PATH, secure=secure, httponly=True, samesite="strict")


def new_login_token() -> str:
    return secrets.token_urlsafe(24)


def tokens_match(sent: str | None, expected: str | None) -> bool:
    return bool(sent) and bool(expected) and hmac.compare_digest(str(sent), str(expected))


async def signed_in(request: Request, db: DB, settings: Settings) -> SignedIn:
    token = request.cookies.get(SESSION_COOKIE)

    def resolve() -> SignedIn:
        with db.read_only() as uow:
            return SessionService(uow.session, ttl_s=settings.ui_session_ttl_s).resolve(token)

    who = await run_in_threadpool(resolve)
    request.state.reviewer = who  # the error pages show who is signed in
    return who


Reviewer = Annotated[SignedIn, Depends(signed_in)]


async def form_checked(request: Request, who: Reviewer) -> SignedIn:
    """Every state-changing form: the session's CSRF token must come back in the form (or, from
    htmx, in the X-CSRF-Token header)."""
    form = await request.form()
    sent = form.get("csrf_token") or request.headers.get("x-csrf-token")
    if not tokens_match(sent if isinstance(sent, str) else None, who.csrf_token):
        raise CsrfRefused("this form is missing its security token or it is stale; reload the page and try again")
    return who


ReviewerForm = Annotated[SignedIn, Depends(form_checked)]
