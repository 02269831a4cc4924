"""The base of every request body: before field validation, the whole value is checked for what
both databases can store (no NUL, no lone surrogates, finite numbers, 64-bit integers, nesting
bounded by PROTOACT_MAX_JSON_DEPTH), so such input is a 422 with pointers and nothing is written."""

from __future__ import annotations

from typing import Annotated, Any

from protoact.errors import InputError
from protoact.store.values import value_problems
from pydantic import AnyHttpUrl, BaseModel, ConfigDict, Field, UrlConstraints, model_validator


class Body(BaseModel):
    model_config = ConfigDict(extra="forbid")

    @model_validator(mode="before")
    @classmethod
    def _storable(cls, data: Any) -> Any:
        problems = value_problems(data)
        if problems:
            first = problems[0]
            raise InputError(f"request validation failed: {first['pointer'] or '/'}: {first['message']}",
                             details=[{**p, "type": "unstorable"} for p in problems])
        return data


# Integers that end up in a 32-bit SQL column (PostgreSQL INTEGER).
Int32 = Annotated[int, Field(ge=0, le=2**31 - 1)]
# A URL the service will call (checked again against the outbound policy by the endpoint).
OutboundUrl = Annotated[AnyHttpUrl, UrlConstraints(max_length=2000, allowed_schemes=["http", "https"])]
