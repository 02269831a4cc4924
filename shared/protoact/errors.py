"""One error hierarchy for the whole project.

Every error carries a stable machine-readable `code`, an HTTP `status` (used by the API's single
problem-details handler) and optional structured `details`. The CLI prints `str(error)` as one line.
"""

from __future__ import annotations

from typing import Any


class ProtoActError(Exception):
    code = "protoact_error"
    status = 500
    title = "Internal error"

    def __init__(self, message: str, *, details: Any = None, source: str | None = None):
        self.message = message
        self.details = details
        self.source = source
        super().__init__(message)

    def __str__(self) -> str:
        return f"{self.source}: {self.message}" if self.source else self.message

    def to_problem(self, instance: str | None = None) -> dict[str, Any]:
        """RFC 9457 problem-details body."""
        body: dict[str, Any] = {
            "type": f"https://protoact.dev/problems/{self.code.replace('_', '-')}",
            "title": self.title,
            "status": self.status,
            "detail": str(self),
            "code": self.code,
        }
        if instance:
            body["instance"] = instance
        if self.details is not None:
            body["errors"] = self.details
        return body


class InputError(ProtoActError):
    """The caller gave us something we cannot use (bad file, bad JSON, bad text)."""

    code = "invalid_input"
    status = 422
    title = "Invalid input"


class InputFileError(InputError):
    code = "invalid_file"


class ValidationFailed(InputError):
    """An action program violates the action space; `details` lists every violation."""

    code = "schema_violation"
    title = "Action program violates the action space"


class IRSyntaxError(InputError):
    """Intermediate-representation text that does not follow the Monitor/Subtask format."""

    code = "ir_syntax_error"
    title = "Malformed intermediate representation"

    def __init__(self, message: str, *, line: int | None = None, source: str | None = None):
        self.line = line
        where = f"line {line}: " if line is not None else ""
        super().__init__(f"{where}{message}", details={"line": line} if line is not None else None, source=source)


class NotFound(ProtoActError):
    code = "not_found"
    status = 404
    title = "Not found"


class Conflict(ProtoActError):
    code = "conflict"
    status = 409
    title = "Conflict"


class PayloadTooLarge(InputError):
    code = "payload_too_large"
    status = 413
    title = "Payload too large"


class Unauthorized(ProtoActError):
    code = "unauthorized"
    status = 401
    title = "Unauthorized"


class Forbidden(ProtoActError):
    code = "forbidden"
    status = 403
    title = "Forbidden"


class BackendError(ProtoActError):
    """A pipeline backend (LLM endpoint, knowledge base) failed."""

    code = "backend_error"
    status = 502
    title = "Backend failure"


class TransientBackendError(BackendError):
    """Worth retrying: timeouts, 429, 5xx."""

    code = "backend_transient"
    status = 503


class ConfigurationError(ProtoActError):
    code = "configuration_error"
    status = 500
    title = "Configuration error"


class Unavailable(ProtoActError):
    code = "unavailable"
    status = 503
    title = "Unavailable"


class RateLimited(ProtoActError):
    """Too many requests; `retry_after_s` says when to come back (the Retry-After header)."""

    code = "rate_limited"
    status = 429
    title = "Too many requests"

    def __init__(self, message: str, *, retry_after_s: int, **kwargs):
        self.retry_after_s = retry_after_s
        super().__init__(message, **kwargs)
