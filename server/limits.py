"""How often one client may call: a token bucket per client (``qsn3d serve --rate-limit N``), and
how many of its requests may be in the routes at once (:class:`FairAdmission`).

Each client (its token, or its address when the service has no tokens) has a bucket of ``N``
requests that refills at ``N`` a second: bursts up to ``N`` pass, a steady rate above ``N`` a
second gets 429 with ``Retry-After`` (whole seconds until the next request would pass).  Buckets of
clients that have been quiet for a minute are forgotten, so the table cannot grow without bound.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import threading
import time
from collections.abc import AsyncIterator, Callable

FORGET_AFTER = 60.0     # seconds of quiet after which a client's bucket is dropped
MOST_CLIENTS = 100_000  # buckets kept at most; beyond, the quietest are dropped first


class RateLimiter:
    """At most ``rate`` requests a second per client key, in bursts of at most ``rate``."""

    def __init__(self, rate: float, clock: Callable[[], float] = time.monotonic) -> None:
        if not rate > 0:
            raise ValueError(f"the rate limit must be positive, got {rate}")
        self.rate = rate
        self.clock = clock
        self._buckets: dict[str, tuple[float, float]] = {}   # key -> (tokens left, when counted)
        self._lock = threading.Lock()
        self._last_sweep = clock()

    def check(self, key: str) -> float:
        """0 when the request of ``key`` may pass (and is counted), else the seconds to wait."""
        now = self.clock()
        with self._lock:
            if now - self._last_sweep > FORGET_AFTER or len(self._buckets) > MOST_CLIENTS:
                self._sweep(now)
            tokens, then = self._buckets.get(key, (self.rate, now))
            tokens = min(self.rate, tokens + (now - then) * self.rate)
            if tokens >= 1:
                self._buckets[key] = (tokens - 1, now)
                return 0.0
            self._buckets[key] = (tokens, now)
            return (1 - tokens) / self.rate

    def _sweep(self, now: float) -> None:
        self._last_sweep = now
        for key in [key for key, (_, then) in self._buckets.items() if now - then > FORGET_AFTER]:
            del self._buckets[key]
        if len(self._buckets) > MOST_CLIENTS:
            quietest = sorted(self._buckets, key=lambda key: self._buckets[key][1])
            for key in quietest[:len(self._buckets) - MOST_CLIENTS]:
                del self._buckets[key]


def retry_after(wait: float) -> str:
    """The ``Retry-After`` value (RFC 9110: whole seconds) for a wait of ``wait`` seconds."""
    return str(max(1, math.ceil(wait)))


class FairAdmission:
    """At most ``capacity`` requests in the routes at once (below the thread pool's 40 threads, which
    the routes' blocking work runs in), shared between clients as the sandbox's slots are: while
    ``n`` clients have requests in or waiting, each may have at most ``ceil(capacity / n)`` in. The
    rest wait here, in the event loop, holding no thread: one client's flood of slow requests cannot
    take every thread from the others."""

    def __init__(self, capacity: int = 32) -> None:
        self.capacity = capacity
        self._inside: dict[str, int] = {}
        self._waiting: dict[str, int] = {}
        self._changed: asyncio.Condition | None = None     # made in the event loop that serves

    def _may_enter(self, key: str) -> bool:
        if sum(self._inside.values()) >= self.capacity:
            return False
        clients = len(set(self._inside) | set(self._waiting) | {key})
        return self._inside.get(key, 0) < -(-self.capacity // clients)

    @contextlib.asynccontextmanager
    async def admit(self, key: str) -> AsyncIterator[None]:
        if self._changed is None:
            self._changed = asyncio.Condition()
        changed = self._changed
        async with changed:
            self._waiting[key] = self._waiting.get(key, 0) + 1
            try:
                await changed.wait_for(lambda: self._may_enter(key))
                self._inside[key] = self._inside.get(key, 0) + 1
            finally:
                self._waiting[key] -= 1
                if not self._waiting[key]:
                    del self._waiting[key]
                changed.notify_all()
        try:
            yield
        finally:
            async with changed:
                self._inside[key] -= 1
                if not self._inside[key]:
                    del self._inside[key]
                changed.notify_all()
