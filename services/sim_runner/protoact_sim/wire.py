"""Wire format shared by the policy server and its client. No pickle anywhere.

msgpack (content type application/msgpack): numpy arrays travel as typed buffers
`{"__ndarray__": true, "dtype": "float32", "shape": [7], "data": <bytes>}`.
JSON (application/json): the same typed object with `data` in base64, or a plain nested list
(converted to the dtype of the spec)."""

from __future__ import annotations

import base64
import json
from typing import Any

import msgpack
import numpy as np

MSGPACK = "application/msgpack"
JSON = "application/json"
ALLOWED_DTYPES = {"uint8", "int32", "int64", "float16", "float32", "float64", "bool"}


class WireError(ValueError):
    pass


def _enc(obj: Any, binary: bool):
    if isinstance(obj, np.ndarray):
        arr = np.ascontiguousarray(obj)
        data = arr.tobytes()
        return {"__ndarray__": True, "dtype": str(arr.dtype), "shape": list(arr.shape),
                "data": data if binary else base64.b64encode(data).decode("ascii")}
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, dict):
        return {str(k): _enc(v, binary) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_enc(v, binary) for v in obj]
    return obj


def _dec(obj: Any):
    if isinstance(obj, dict):
        if obj.get("__ndarray__"):
            return decode_array(obj)
        return {k: _dec(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_dec(v) for v in obj]
    return obj


def decode_array(obj: dict) -> np.ndarray:
    dtype = str(obj.get("dtype"))
    if dtype not in ALLOWED_DTYPES:
        raise WireError(f"dtype {dtype!r} is not allowed (allowed: {', '.join(sorted(ALLOWED_DTYPES))})")
    shape = obj.get("shape")
    if not isinstance(shape, list) or not all(isinstance(s, int) and s >= 0 for s in shape):
        raise WireError("shape must be a list of non-negative integers")
    data = obj.get("data")
    if isinstance(data, str):
        try:
            data = base64.b64decode(data, validate=True)
        except Exception as exc:
            raise WireError(f"data is not valid base64: {exc}") from None
    if not isinstance(data, (bytes, bytearray)):
        raise WireError("data must be bytes (msgpack) or base64 text (JSON)")
    n = int(np.prod(shape)) * np.dtype(dtype).itemsize
    if len(data) != n:
        raise WireError(f"data has {len(data)} bytes, dtype {dtype} with shape {shape} needs {n}")
    return np.frombuffer(bytes(data), dtype=dtype).reshape(shape)


def pack(obj: Any, content_type: str = MSGPACK) -> bytes:
    if content_type == JSON:
        return json.dumps(_enc(obj, binary=False)).encode()
    return msgpack.packb(_enc(obj, binary=True), use_bin_type=True)


def unpack(raw: bytes, content_type: str = MSGPACK) -> Any:
    try:
        if content_type.startswith(JSON):
            obj = json.loads(raw or b"null")
        else:
            obj = msgpack.unpackb(raw, raw=False, strict_map_key=True)
    except Exception as exc:
        raise WireError(f"body is not valid {'JSON' if content_type.startswith(JSON) else 'msgpack'}: {exc}") from None
    return _dec(obj)
