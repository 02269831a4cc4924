"""Wire format shared by the policy server and its client. No pickle anywhere.

msgpack (content type application/msgpack): numpy arrays travel as typed buffers
`{"__ndarray__": true, "dtype": "float32", "shape": [7], "data": <bytes>}`.
JSON (application/json): the same typed object with `data` in base64, or a plain nested list
(converted to the dtype of the spec).

openpi's msgpack-numpy encoding (its websocket client) is read too: bytes keys
(`b"__ndarray__"`), numpy dtype strings (`"<f4"`, `"|u1"`) and `__npgeneric__` scalars; the
websocket endpoint answers in that encoding (`pack_openpi`). Whatever the spelling, only the
dtypes in ALLOWED_DTYPES, little-endian, and at most MAX_ELEMENTS elements and MAX_NDIM axes per
array are accepted: anything else is a WireError (HTTP 422), never a crash."""

from __future__ import annotations

import base64
import json
import math
from typing import Any

import msgpack
import numpy as np

MSGPACK = "application/msgpack"
JSON = "application/json"
ALLOWED_DTYPES = {"uint8", "int32", "int64", "float16", "float32", "float64", "bool"}
MAX_NDIM = 8
MAX_ELEMENTS = 1 << 26  # 64 Mi elements; bodies are capped far below that anyway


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


def _key(k):
    return k.decode("utf-8", "replace") if isinstance(k, bytes) else k


def _dec(obj: Any):
    if isinstance(obj, dict):
        obj = {_key(k): v for k, v in obj.items()}
        if obj.get("__ndarray__"):
            return decode_array(obj)
        if obj.get("__npgeneric__"):
            return _decode_scalar(obj)
        return {k: _dec(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_dec(v) for v in obj]
    return obj


def parse_dtype(spelled) -> np.dtype:
    """'float32' or numpy's own spelling ('<f4', '|u1'); only allowed, little-endian dtypes."""
    if isinstance(spelled, bytes):
        spelled = spelled.decode("ascii", "replace")
    if not isinstance(spelled, str):
        raise WireError(f"dtype must be a string, got {type(spelled).__name__}")
    try:
        dt = np.dtype(spelled)
    except (TypeError, ValueError):
        raise WireError(f"dtype {spelled!r} is not a dtype (allowed: {', '.join(sorted(ALLOWED_DTYPES))})") from None
    if dt.name not in ALLOWED_DTYPES or spelled.startswith("("):
        raise WireError(f"dtype {spelled!r} is not allowed (allowed: {', '.join(sorted(ALLOWED_DTYPES))})")
    if dt.byteorder == ">" or (dt.byteorder == "=" and not np.little_endian):
        raise WireError(f"dtype {spelled!r} is big-endian; send little-endian data")
    return dt.newbyteorder("<") if dt.itemsize > 1 else dt


def _decode_scalar(obj: dict):
    dt = parse_dtype(obj.get("dtype"))
    try:
        return dt.type(obj.get("data"))
    except (TypeError, ValueError, OverflowError):
        raise WireError(f"scalar data {obj.get('data')!r} does not fit dtype {dt.name}") from None


def decode_array(obj: dict) -> np.ndarray:
    obj = {_key(k): v for k, v in obj.items()}
    dt = parse_dtype(obj.get("dtype"))
    shape = obj.get("shape")
    if isinstance(shape, tuple):
        shape = list(shape)
    if not isinstance(shape, list) or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0
                                              for s in shape):
        raise WireError("shape must be a list of non-negative integers")
    if len(shape) > MAX_NDIM:
        raise WireError(f"shape {shape} has {len(shape)} axes; at most {MAX_NDIM} are accepted")
    count = math.prod(shape)  # Python ints: no overflow
    if count > MAX_ELEMENTS:
        raise WireError(f"shape {shape} declares {count} elements; at most {MAX_ELEMENTS} are accepted")
    data = obj.get("data")
    if isinstance(data, str):
        try:
            data = base64.b64decode(data, validate=True)
        except Exception as exc:
            raise WireError(f"data is not valid base64: {exc}") from None
    if not isinstance(data, (bytes, bytearray)):
        raise WireError("data must be bytes (msgpack) or base64 text (JSON)")
    n = count * dt.itemsize
    if len(data) != n:
        raise WireError(f"data has {len(data)} bytes, dtype {dt.name} with shape {shape} needs {n}")
    return np.frombuffer(bytes(data), dtype=dt).reshape(shape).astype(dt.name, copy=False)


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


def _openpi_default(obj):
    if isinstance(obj, np.ndarray):
        arr = np.ascontiguousarray(obj)
        return {b"__ndarray__": True, b"data": arr.tobytes(), b"dtype": arr.dtype.str, b"shape": list(arr.shape)}
    if isinstance(obj, np.generic):
        return {b"__npgeneric__": True, b"data": obj.item(), b"dtype": obj.dtype.str}
    raise TypeError(f"cannot encode {type(obj).__name__}")


def pack_openpi(obj: Any) -> bytes:
    """msgpack in openpi's msgpack-numpy encoding (what `openpi_client.msgpack_numpy` reads)."""
    return msgpack.packb(obj, default=_openpi_default, use_bin_type=True)
