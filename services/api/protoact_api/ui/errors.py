"""Errors on the reviewer pages, rendered by the API's one exception handler: not signed in (or an
expired session) goes to the sign-in page; anything else is an HTML page with the same message the
REST API would put in its problem details."""

from __future__ import annotations

from urllib.parse import urlencode

from fastapi import Request
from fastapi.responses import HTMLResponse, RedirectResponse, Response
from protoact.errors import ProtoActError, Unauthorized

from protoact_api.ui.session import SESSION_COOKIE, clear_cookie


def is_ui_request(request: Request) -> bool:
    path = request.url.path
    return (path == "/ui" or path.startswith("/ui/")) and not path.startswith("/ui/static/")


def error_page(request: Request, err: ProtoActError) -> Response:
    from protoact_api.ui.pages import render

    secure = request.app.state.settings.ui_cookie_secure
    if isinstance(err, Unauthorized):
        params = {"reason": err.code}
        if request.method == "GET" and request.headers.get("hx-request") != "true":
            params["next"] = request.url.path + (f"?{request.url.query}" if request.url.query else "")
        target = "/ui/login?" + urlencode(params)
        resp: Response
        if request.headers.get("hx-request") == "true":  # htmx swaps fragments; make it load the page
            resp = HTMLResponse("", status_code=200, headers={"HX-Redirect": target})
        else:
            resp = RedirectResponse(target, status_code=303)
        if err.code == "session_expired" or err.code == "not_signed_in":
            clear_cookie(resp, SESSION_COOKIE, secure=secure)
        return resp
    return render(request, "error.html", {"error": err, "title": err.title}, status=err.status)
