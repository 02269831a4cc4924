"""The OpenAPI document, made to say what the service really answers: every operation lists its
error statuses with an `application/problem+json` body, and keys are security schemes (FastAPI
derives those from the `Principal` dependency), not header parameters."""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI
from fastapi.openapi.utils import get_openapi

from protoact_api.errors import COMMON_ERRORS, PROBLEM_JSON

PROBLEM_SCHEMA: dict[str, Any] = {
    "type": "object",
    "description": "RFC 9457 problem details",
    "required": ["type", "title", "status", "detail", "code"],
    "properties": {
        "type": {"type": "string", "format": "uri"},
        "title": {"type": "string"},
        "status": {"type": "integer", "minimum": 400, "maximum": 599},
        "detail": {"type": "string"},
        "code": {"type": "string", "description": "Stable machine-readable error code"},
        "instance": {"type": "string"},
        "errors": {"description": "Per-field problems, each with a JSON `pointer`"},
    },
}
REF = {"$ref": "#/components/schemas/Problem"}
# Statuses by what an operation does (on top of COMMON_ERRORS).
BY_PATH_PARAM = {404: "No such row for this tenant"}
BODY = {409: "Conflicts with what is stored"}
OPEN = (401, 403)  # not answered by operations that need no key


def _problem(description: str) -> dict[str, Any]:
    return {"description": description, "content": {PROBLEM_JSON: {"schema": REF}}}


def truthful_openapi(app: FastAPI) -> dict[str, Any]:
    if app.openapi_schema:
        return app.openapi_schema
    doc = get_openapi(title=app.title, version=app.version, description=app.description, routes=app.routes)
    doc.setdefault("components", {}).setdefault("schemas", {})["Problem"] = PROBLEM_SCHEMA
    for path, item in doc.get("paths", {}).items():
        for method, op in item.items():
            if method not in {"get", "post", "put", "patch", "delete"}:
                continue
            responses = op.setdefault("responses", {})
            errors = dict(COMMON_ERRORS)
            if not op.get("security") and not path.startswith("/v1/webhooks/"):
                for status in OPEN:
                    errors.pop(status, None)
            if not path.startswith("/v1/"):
                errors = {500: COMMON_ERRORS[500]}
            if "{" in path:
                errors.update(BY_PATH_PARAM)
            if method in {"post", "put", "patch", "delete"} and path.startswith("/v1/"):
                errors.update(BODY)
            if path.startswith("/v1/"):
                errors[503] = "A dependency (database, vector store) is unavailable"
            for status, description in errors.items():
                key = str(status)
                existing = responses.get(key)
                if existing is None:
                    responses[key] = _problem(description)
                else:  # keep the endpoint's own wording, but the body is a problem
                    existing["content"] = {PROBLEM_JSON: {"schema": REF}}
            # FastAPI's own 422 entry points at its HTTPValidationError shape; ours is a problem.
            if "422" in responses:
                responses["422"] = _problem(responses["422"].get("description") or COMMON_ERRORS[422])
    doc["components"]["schemas"].pop("HTTPValidationError", None)
    doc["components"]["schemas"].pop("ValidationError", None)
    app.openapi_schema = doc
    return doc
