"""Small client for the policy server (openpi style): `infer(obs)` and `reset(task)`."""

from __future__ import annotations

import time

import httpx
import numpy as np

from . import wire
from .errors import PolicyServerError


class PolicyClient:
    def __init__(self, url: str, timeout: float = 30.0, fmt: str = wire.MSGPACK):
        self.url = url.rstrip("/")
        self.fmt = fmt
        self._http = httpx.Client(timeout=timeout)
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
        return self._call("POST", "/reset", {"task": task})

    def infer(self, obs: dict) -> np.ndarray:
        data = self._call("POST", "/infer", obs)
        return np.asarray(data["actions"], dtype=np.float32)

    def close(self) -> None:
        self._http.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
