"""JSON out: orjson (fast) for every body. A value orjson refuses - a lone surrogate stored before
input was checked, say - falls back to the standard library with ASCII escapes, so one odd row can
never turn a read into a 500."""

from __future__ import annotations

import json
from typing import Any

import orjson
from protoact.store.parses.service import RawJSON
from protoact.store.values import finite_or_none


def _default(value: Any) -> Any:
    if hasattr(value, "isoformat"):
        return value.isoformat()
    if isinstance(value, RawJSON):  # stored JSON text, embedded as is
        return orjson.Fragment(value.text)
    return str(value)


def _decoded(value: Any) -> Any:
    if isinstance(value, RawJSON):
        return json.loads(value.text)
    if isinstance(value, dict):
        return {k: _decoded(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_decoded(v) for v in value]
    return value


def encode_json(value: Any) -> bytes:
    try:
        return orjson.dumps(value, default=_default, option=orjson.OPT_NON_STR_KEYS)
    except (TypeError, orjson.JSONEncodeError):
        return json.dumps(finite_or_none(_decoded(value)), ensure_ascii=True, allow_nan=False, default=_default,
                          separators=(",", ":")).encode("ascii")
