"""Small client for the policy server (openpi style): `infer(obs)` and `reset(task)`.

Each client is its own session on the server (a random `X-Session-Id` unless one is given), so
several clients can evaluate against one server at once. `done` is the server's done signal for
the chunk just returned."""

from __future__ import annotations

import time
import uuid

import httpx
import numpy as np

from . import wire
from .errors import PolicyServerError


class PolicyClient:
    def __init__(self, url: str, timeout: float = 30.0, fmt: str = wire.MSGPACK, session_id: str | None = None):
        self.url = url.rstrip("/")
        self.fmt = fmt
        self.session_id = session_id or uuid.uuid4().hex
        self._http = httpx.Client(timeout=timeout, headers={"x-session-id": self.session_id})
        self.done = False
        self.last_timing: dict = {}
        self.last_roundtrip_ms: float = 0.0

    def _call(self, method: str, path: str, body=None) -> dict:
        t0 = time.perf_counter()
        try:
            if method == "GET":
                r = self._http.get(self.url + path, headers={"accept": self.fmt})
            else:
                r = self._http.post(self.url + path, content=wire.pack(body or {}, self.fmt),
                                    headers={"content-type": self.fmt, "accept": self.fmt})
        except httpx.HTTPError as exc:
            raise PolicyServerError(f"policy server at {self.url} unreachable ({type(exc).__name__}: {exc})") from None
        self.last_roundtrip_ms = (time.perf_counter() - t0) * 1000.0
        if r.status_code >= 400:
            try:
                detail = r.json().get("detail", r.text)
            except ValueError:
                detail = r.text[:300]
            err = PolicyServerError(f"{path} -> HTTP {r.status_code}: {detail}")
            err.http_status = r.status_code
            raise err
        ctype = r.headers.get("content-type", wire.JSON)
        data = wire.unpack(r.content, wire.MSGPACK if wire.MSGPACK in ctype else wire.JSON)
        self.last_timing = data.get("timing", {}) if isinstance(data, dict) else {}
        return data

    def health(self) -> dict:
        return self._call("GET", "/healthz")

    def metadata(self) -> dict:
        return self._call("GET", "/metadata")

    def reset(self, task: str | None = None) -> dict:
        self.done = False
        return self._call("POST", "/reset", {"task": task})

    def infer(self, obs: dict) -> np.ndarray:
        data = self._call("POST", "/infer", obs)
        if not isinstance(data, dict) or "actions" not in data:
            raise PolicyServerError("/infer reply has no 'actions'")
        self.done = bool(data.get("done", False))
        return np.asarray(data["actions"], dtype=np.float32)

    def close(self) -> None:
        self._http.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
