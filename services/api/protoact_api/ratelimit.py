"""Rate limits kept in Redis, so that they hold across every API process: per client address, per
API key, and a stricter one on failed authentications per address. Limits are written in the
`limits` notation ("600/minute") and counted in fixed windows; the address and the key of one
request are counted in a single pipelined round trip (the limiter sits on every request). If
Redis cannot be reached the limiter lets requests through (and says so in the log) rather than
taking the API down with it; it tries again after a short pause."""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass

from limits import RateLimitItem, parse

log = logging.getLogger("protoact.api.ratelimit")
PREFIX = "protoact-rl"


@dataclass(frozen=True)
class Verdict:
    allowed: bool
    retry_after_s: int = 0
    limit: str = ""


ALLOW = Verdict(True)


class _MemoryCounter:
    """The three Redis calls the limiter makes, on a dict (windows expire when their key changes)."""

    def __init__(self) -> None:
        self.counts: dict[str, int] = {}

    def pipeline(self, transaction: bool = False) -> _MemoryCounter:
        self.ops: list[str] = []
        return self

    def incr(self, key: str) -> None:
        self.ops.append(key)

    def expire(self, key: str, seconds: int, nx: bool = False) -> None:
        self.ops.append("")

    async def execute(self) -> list[int]:
        if len(self.counts) > 100_000:
            self.counts.clear()
        out = []
        for key in self.ops:
            if key:
                self.counts[key] = self.counts.get(key, 0) + 1
                out.append(self.counts[key])
            else:
                out.append(1)
        return out

    async def get(self, key: str) -> int | None:
        return self.counts.get(key)


class RateLimiter:
    def __init__(self, storage_url: str, *, per_ip: str, per_key: str, auth_failures_per_ip: str,
                 timeout_s: float = 0.5, pause_s: float = 5.0):
        import redis.asyncio as aioredis

        # memory://: counted in this process only (a single-process API, tests).
        self.redis = (_MemoryCounter() if storage_url.startswith("memory://") else
                      aioredis.Redis.from_url(storage_url, socket_timeout=timeout_s, socket_connect_timeout=timeout_s))
        self.per_ip = parse(per_ip)
        self.per_key = parse(per_key)
        self.auth_failures = parse(auth_failures_per_ip)
        self.pause_s = pause_s
        self._down_until = 0.0

    @staticmethod
    def _window(item: RateLimitItem, kind: str, ident: str, now: float) -> tuple[str, int, int]:
        span = item.get_expiry()
        start = int(now // span)
        return f"{PREFIX}:{kind}:{item.amount}/{span}:{ident}:{start}", span, span - int(now % span)

    def _unavailable(self, exc: Exception) -> Verdict:
        self._down_until = time.monotonic() + self.pause_s
        log.warning("rate limiter store unavailable (%s: %s); not limiting for %.0fs", type(exc).__name__, exc,
                    self.pause_s)
        return ALLOW

    async def hit(self, *checks: tuple[RateLimitItem, str, str]) -> Verdict:
        """Count one request against every (limit, kind, id); the first limit exceeded refuses it."""
        if self._down_until > time.monotonic():
            return ALLOW
        now = time.time()
        windows = [(item, *self._window(item, kind, ident, now)) for item, kind, ident in checks]
        try:
            pipe = self.redis.pipeline(transaction=False)
            for _, key, span, _ in windows:
                pipe.incr(key)
                pipe.expire(key, span + 1, nx=True)
            counts = (await pipe.execute())[::2]
        except Exception as exc:  # the limiter's store is down: serve, do not fail
            return self._unavailable(exc)
        for (item, _, _, retry), count in zip(windows, counts, strict=True):
            if count > item.amount:
                return Verdict(False, max(1, retry), str(item))
        return ALLOW

    async def client(self, address: str) -> Verdict:
        return await self.hit((self.per_ip, "ip", address))

    async def client_and_key(self, address: str, key_id: str) -> Verdict:
        return await self.hit((self.per_ip, "ip", address), (self.per_key, "key", key_id))

    async def failures_exhausted(self, address: str) -> Verdict:
        if self._down_until > time.monotonic():
            return ALLOW
        key, _, retry = self._window(self.auth_failures, "authfail", address, time.time())
        try:
            count = int(await self.redis.get(key) or 0)
        except Exception as exc:
            return self._unavailable(exc)
        return Verdict(False, max(1, retry), str(self.auth_failures)) if count >= self.auth_failures.amount else ALLOW

    async def failed(self, address: str) -> None:
        await self.hit((self.auth_failures, "authfail", address))
