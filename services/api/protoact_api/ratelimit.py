"""Rate limits kept in Redis (the `limits` package, fixed windows), so that they hold across every
API process: per client address, per API key, and a stricter one on failed authentications per
address. If Redis cannot be reached the limiter lets requests through (and says so in the log)
rather than taking the API down with it; it tries again after a short pause."""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

from limits import RateLimitItem, parse
from limits.aio.strategies import FixedWindowRateLimiter

log = logging.getLogger("protoact.api.ratelimit")


@dataclass(frozen=True)
class Verdict:
    allowed: bool
    retry_after_s: int = 0
    limit: str = ""


ALLOW = Verdict(True)


class RateLimiter:
    def __init__(self, storage_url: str, *, per_ip: str, per_key: str, auth_failures_per_ip: str,
                 timeout_s: float = 0.5, pause_s: float = 5.0):
        if storage_url.startswith("memory://"):
            from limits.aio.storage import MemoryStorage

            storage = MemoryStorage()
        else:
            from limits.aio.storage import RedisStorage

            storage = RedisStorage("async+" + storage_url, implementation="redispy", key_prefix="protoact-rl",
                                   socket_timeout=timeout_s, socket_connect_timeout=timeout_s)
        self.limiter = FixedWindowRateLimiter(storage)
        self.per_ip = parse(per_ip)
        self.per_key = parse(per_key)
        self.auth_failures = parse(auth_failures_per_ip)
        self.pause_s = pause_s
        self._down_until = 0.0

    async def _ask(self, item: RateLimitItem, *ids: str, consume: bool = True) -> Verdict:
        if self._down_until > time.monotonic():
            return ALLOW
        try:
            if await (self.limiter.hit(item, *ids) if consume else self.limiter.test(item, *ids)):
                return ALLOW
            stats = await self.limiter.get_window_stats(item, *ids)
        except Exception as exc:  # the limiter's store is down: serve, do not fail
            self._down_until = time.monotonic() + self.pause_s
            log.warning("rate limiter store unavailable (%s: %s); not limiting for %.0fs", type(exc).__name__, exc,
                        self.pause_s)
            return ALLOW
        return Verdict(False, max(1, math.ceil(stats.reset_time - time.time())), str(item))

    async def client(self, address: str) -> Verdict:
        return await self._ask(self.per_ip, "ip", address)

    async def key(self, key_id: str) -> Verdict:
        return await self._ask(self.per_key, "key", key_id)

    async def failures_exhausted(self, address: str) -> Verdict:
        return await self._ask(self.auth_failures, "authfail", address, consume=False)

    async def failed(self, address: str) -> None:
        await self._ask(self.auth_failures, "authfail", address)
