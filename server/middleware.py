"""ASGI middleware of the service: who may call and how often (:class:`Gate`), a request body over
a limit answered 413 before any route runs (:class:`BodyLimit`), and the process's copy of the stored
scenes brought up to date before a route answers, or 503 when the store cannot be reached
(:class:`FollowStore`)."""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

from qsn3d.kb import query
from qsn3d.server import auth
from qsn3d.server.auth import TokenTable
from qsn3d.server.limits import FairAdmission, RateLimiter, retry_after
from qsn3d.server.stored_scenes import StoreUnavailable

# Seconds a client is told to wait (Retry-After) when the store cannot be reached.
STORE_RETRY_AFTER = 2


class BodyLimit:
    """ASGI middleware: a request body over ``limit`` bytes is answered 413, whether it says its
    length (Content-Length) or streams it (chunked)."""

    def __init__(self, app: Any, limit: int) -> None:
        self.app = app
        self.limit = limit

    async def __call__(self, scope: dict[str, Any], receive: Callable[..., Any], send: Callable[..., Any]) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        for name, value in scope.get("headers", []):
            if name == b"content-length":
                try:
                    too_large = int(value) > self.limit
                except ValueError:
                    too_large = False
                if too_large:
                    await self._refuse(send)
                    return
        chunks: list[bytes] = []
        size = 0
        more = True
        while more:
            message = await receive()
            if message["type"] != "http.request":
                break
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > self.limit:
                await self._refuse(send)
                return
            chunks.append(chunk)
            more = message.get("more_body", False)
        body = b"".join(chunks)
        replayed = False

        async def replay() -> dict[str, Any]:
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)

    async def _refuse(self, send: Callable[..., Any]) -> None:
        payload = json.dumps({"detail": f"the request body is larger than {self.limit} bytes"}).encode()
        await send({"type": "http.response.start", "status": 413,
                    "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(payload)).encode()),
                                (b"connection", b"close")]})
        await send({"type": "http.response.body", "body": payload})


class Gate:
    """ASGI middleware in front of every route: who the caller is (:mod:`qsn3d.server.auth`), how
    often it may call (:mod:`qsn3d.server.limits`), and whose sandboxed goals the request runs
    (:data:`qsn3d.kb.query.client`, which shares the sandbox's slots fairly between clients), and
    how many of a client's requests may be in the routes at once (:class:`FairAdmission`).

    Without ``tokens`` every request may do everything and the client is its address; without
    ``limiter`` there is no rate limit.  ``GET /health`` and the web page are open to all and not
    counted.  Answers: 401 (no or an unknown token), 403 (a read token on a write route), 429 (over
    the rate, with ``Retry-After``); each JSON ``{"detail"}`` that never repeats the token."""

    def __init__(self, app: Any, tokens: TokenTable | None = None, limiter: RateLimiter | None = None) -> None:
        self.app = app
        self.tokens = tokens
        self.limiter = limiter
        self.admission = FairAdmission()

    async def __call__(self, scope: dict[str, Any], receive: Callable[..., Any], send: Callable[..., Any]) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        method, path = scope["method"], scope["path"]
        if auth.is_public(method, path):
            await self.app(scope, receive, send)
            return
        address = (scope.get("client") or ("unknown", 0))[0]
        if self.tokens is None:
            caller = auth.Caller("write", f"address:{address}")
        else:
            header = next((value for name, value in scope.get("headers", []) if name == b"authorization"), None)
            caller = self.tokens.caller(header.decode("latin-1") if header is not None else None, address)
        if self.limiter is not None:
            wait = self.limiter.check(caller.key)
            if wait:
                await _answer(send, 429, f"more than {self.limiter.rate:g} requests a second from this client",
                              [(b"retry-after", retry_after(wait).encode())])
                return
        if caller.role is None:
            await _answer(send, 401, "this service needs a token: send 'Authorization: Bearer <token>'"
                          if not any(name == b"authorization" for name, _ in scope.get("headers", []))
                          else "the token is not one this service knows",
                          [(b"www-authenticate", b'Bearer realm="qsn3d"')])
            return
        if caller.role == "read" and auth.needs_write(method, path):
            await _answer(send, 403, f"a read token may not {method} {path[:80]}; it needs a write token",
                          [(b"www-authenticate", b'Bearer realm="qsn3d", error="insufficient_scope"')])
            return
        reset = query.client.set(caller.key)
        try:
            async with self.admission.admit(caller.key):
                await self.app(scope, receive, send)
        finally:
            query.client.reset(reset)


async def _answer(send: Callable[..., Any], status: int, detail: str, headers: list[tuple[bytes, bytes]],
                  kind: str | None = None) -> None:
    payload = json.dumps({"detail": detail} if kind is None else {"detail": detail, "kind": kind}).encode()
    await send({"type": "http.response.start", "status": status,
                "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(payload)).encode()),
                            *headers]})
    await send({"type": "http.response.body", "body": payload})


class FollowStore:
    """ASGI middleware: before a request is answered, the process's copy of the stored scenes catches
    up with what other processes (``qsn3d serve --workers N``) stored or deleted (``follow``: a cheap
    check when nothing changed).  When the store cannot be reached (:class:`StoreUnavailable`: PostgreSQL
    down, the SQLite file gone), the request is answered 503 with the reason and ``Retry-After``; the
    next request tries again.  ``GET /health`` and the web page need no store and are not held up."""

    def __init__(self, app: Any, follow: Callable[[], None]) -> None:
        self.app = app
        self.follow = follow

    async def __call__(self, scope: dict[str, Any], receive: Callable[..., Any], send: Callable[..., Any]) -> None:
        if scope["type"] == "http" and not auth.is_public(scope["method"], scope["path"]):
            try:
                self.follow()
            except StoreUnavailable as error:
                await store_unavailable(send, error)
                return
        await self.app(scope, receive, send)


async def store_unavailable(send: Callable[..., Any], error: StoreUnavailable) -> None:
    """503: the store cannot be reached just now, with the reason (never a password: the back ends say
    where the store is without it) and ``Retry-After``."""
    await _answer(send, 503, f"the scene store is unavailable: {error}",
                  [(b"retry-after", str(STORE_RETRY_AFTER).encode())], kind="store_unavailable")
