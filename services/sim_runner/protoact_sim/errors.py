"""One error hierarchy for sim_runner; rendered as RFC 9457 problem details by the servers and
as one-line messages by the CLI."""

from __future__ import annotations


class SimError(Exception):
    """Base class. `status` is the HTTP status the servers answer with."""

    status = 400
    title = "Simulation error"
    slug = "sim-error"

    def problem(self, instance: str | None = None) -> dict:
        body = {
            "type": f"https://protoact.dev/problems/{self.slug}",
            "title": self.title,
            "status": self.status,
            "detail": str(self),
            "code": self.slug.replace("-", "_"),
        }
        if instance:
            body["instance"] = instance
        return body


class UnknownTaskError(SimError):
    status = 404
    title = "Unknown task"
    slug = "unknown-task"


class ObservationError(SimError):
    status = 422
    title = "Malformed observation"
    slug = "malformed-observation"


class ActionError(SimError):
    status = 422
    title = "Invalid action"
    slug = "invalid-action"


class PolicyLoadError(SimError):
    status = 400
    title = "Not a policy checkpoint"
    slug = "not-a-policy"


class PolicyServerError(SimError):
    status = 502
    title = "Policy server unreachable or failed"
    slug = "policy-server-error"


class ProgramError(SimError):
    status = 422
    title = "Malformed action program"
    slug = "malformed-program"


class PayloadTooLargeError(SimError):
    status = 413
    title = "Request body too large"
    slug = "payload-too-large"


class NotFoundError(SimError):
    status = 404
    title = "Not found"
    slug = "not-found"
