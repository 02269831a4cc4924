"""The one error format: every failure becomes an RFC 9457 problem-details body built by
`ProtoActError.to_problem()`, through the single `problem_response` function."""

from __future__ import annotations

import logging
from typing import Any

from fastapi import Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import Response
from protoact.errors import (
    Conflict,
    Forbidden,
    InputError,
    NotFound,
    PayloadTooLarge,
    ProtoActError,
    Unauthorized,
    Unavailable,
)
from starlette.exceptions import HTTPException as StarletteHTTPException

from protoact_api.encoding import encode_json

log = logging.getLogger("protoact.api")
PROBLEM_JSON = "application/problem+json"


class UnsupportedMediaType(InputError):
    code = "unsupported_media_type"
    status = 415
    title = "Unsupported media type"


class MethodNotAllowed(ProtoActError):
    code = "method_not_allowed"
    status = 405
    title = "Method not allowed"


_BY_STATUS: dict[int, type[ProtoActError]] = {400: InputError, 401: Unauthorized, 403: Forbidden, 404: NotFound,
                                              405: MethodNotAllowed, 409: Conflict, 413: PayloadTooLarge,
                                              415: UnsupportedMediaType, 422: InputError, 503: Unavailable}
# The statuses any endpoint may answer with a problem body (the OpenAPI document lists them).
COMMON_ERRORS = {401: "No, unknown or revoked API key", 403: "The key lacks the scope",
                 413: "Body larger than the limit", 415: "Body not application/json",
                 422: "Invalid input (every problem with its JSON pointer in `errors`)",
                 429: "Rate limited (see Retry-After)", 500: "Internal error"}


def _pointer(loc: tuple[Any, ...]) -> str:
    parts = list(loc[1:]) if loc and loc[0] in ("body", "query", "path", "header") else list(loc)
    prefix = "" if not loc or loc[0] == "body" else f"#{loc[0]}:"
    return prefix + "".join("/" + str(p).replace("~", "~0").replace("/", "~1") for p in parts)


def validation_errors(errors: list[dict[str, Any]]) -> InputError:
    details = []
    for e in errors:
        loc = tuple(e.get("loc") or ())
        if e.get("type") == "json_invalid":
            ctx = e.get("ctx") or {}
            details.append({"pointer": "", "message": f"malformed JSON: {ctx.get('error', e.get('msg'))}",
                            "type": "json_invalid", "position": loc[1] if len(loc) > 1 else None})
        else:
            details.append({"pointer": _pointer(loc), "message": e.get("msg"), "type": e.get("type")})
    summary = "; ".join(f"{d['pointer'] or '/'}: {d['message']}" for d in details[:5])
    return InputError(f"request validation failed: {summary}", details=details)


def to_protoact_error(exc: BaseException) -> ProtoActError:
    if isinstance(exc, ProtoActError):
        return exc
    if isinstance(exc, RequestValidationError):
        return validation_errors(list(exc.errors()))
    if isinstance(exc, StarletteHTTPException):
        cls = _BY_STATUS.get(exc.status_code, ProtoActError)
        err = cls(str(exc.detail))
        if cls is ProtoActError:
            err.status = exc.status_code
        return err
    from sqlalchemy.exc import DBAPIError, OperationalError

    if isinstance(exc, OperationalError) or (isinstance(exc, DBAPIError) and exc.connection_invalidated):
        log.warning("database unavailable: %s", exc)
        err = Unavailable("the database connection was lost or refused; try again")
        err.retry_after_s = 1
        return err
    log.exception("unhandled error", exc_info=exc)
    return ProtoActError("internal error; see the server log")


def problem_headers(exc: BaseException, err: ProtoActError) -> dict[str, str]:
    headers: dict[str, str] = {}
    if isinstance(exc, StarletteHTTPException) and exc.headers:
        headers.update(exc.headers)  # e.g. Allow on a 405
    if err.status == 401:
        headers["WWW-Authenticate"] = 'Bearer realm="protoact"'
    retry_after = getattr(err, "retry_after_s", None)
    if retry_after is not None:
        headers["Retry-After"] = str(int(retry_after))
    return headers


def problem_response(exc: BaseException, instance: str | None = None) -> Response:
    err = to_protoact_error(exc)
    return Response(encode_json(err.to_problem(instance=instance)), status_code=err.status, media_type=PROBLEM_JSON,
                    headers=problem_headers(exc, err))


def _allowed_methods(request: Request) -> str:
    """Every method some operation accepts at this path (Starlette names only the first route's),
    from the app's own OpenAPI paths."""
    from starlette.routing import compile_path

    table = getattr(request.app.state, "allowed_methods", None)
    if table is None:
        table = [(compile_path(path)[0], {m.upper() for m in item})
                 for path, item in request.app.openapi().get("paths", {}).items()]
        request.app.state.allowed_methods = table
    methods = set().union(*(m for regex, m in table if regex.match(request.url.path)))
    return ", ".join(sorted(methods))


async def problem_handler(request: Request, exc: Exception) -> Response:
    """The single exception handler (registered for every exception type the app can raise). The
    reviewer pages get the same error as an HTML page (or a redirect to sign in)."""
    from protoact_api.ui.errors import error_page, is_ui_request

    if is_ui_request(request):
        return error_page(request, to_protoact_error(exc))
    response = problem_response(exc, instance=request.url.path)
    if response.status_code == 405:
        response.headers["Allow"] = _allowed_methods(request)
    return response
