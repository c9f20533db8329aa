"""How the service answers what it refuses: JSON ``{"detail": ...}`` with the status of the README's
table (404 unknown scene, 422 invalid, 503 busy sandbox or unreachable store), and a 405 that lists the
path's methods."""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exception_handlers import http_exception_handler
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, Response
from qsn3d.kb import query
from qsn3d.server.middleware import STORE_RETRY_AFTER
from qsn3d.server.schemas import ErrorBody
from qsn3d.server.service import NotFound
from qsn3d.server.stored_scenes import StoreUnavailable
from starlette.exceptions import HTTPException
from starlette.routing import Match

NOT_FOUND = {404: {"model": ErrorBody, "description": "unknown scene"}}
INVALID = {422: {"model": ErrorBody, "description": "invalid input"}}
ERRORS: dict[int | str, dict[str, Any]] = NOT_FOUND | INVALID


def _routes(routes: Iterable[Any]) -> Iterator[Any]:
    """Every route, also those of included routers (FastAPI wraps them)."""
    for route in routes:
        inner = getattr(getattr(route, "original_router", None), "routes", None)
        if inner is None:
            yield route
        else:
            yield from _routes(inner)


def allowed_methods(request: Request) -> list[str]:
    """Every method some route serves at the request's path (Starlette's own 405 names only the
    first route that matched the path)."""
    methods: set[str] = set()
    for route in _routes(request.app.router.routes):
        match, _ = route.matches(request.scope)
        if match != Match.NONE:
            methods |= getattr(route, "methods", None) or set()
    return sorted(methods)


async def _bad_request(_: Request, error: RequestValidationError) -> JSONResponse:
    # FastAPI's own handler echoes the input, which may not be valid JSON (e.g. Infinity).
    detail = [{"loc": [str(part) for part in e.get("loc", ())], "msg": str(e.get("msg", "")),
               "type": str(e.get("type", ""))} for e in error.errors()]
    return JSONResponse({"detail": detail}, status_code=422)


async def _not_found(_: Request, error: NotFound) -> JSONResponse:
    return JSONResponse({"detail": str(error)}, status_code=404)


async def _invalid(_: Request, error: ValueError) -> JSONResponse:
    # SceneError, and the ValueError (and subclasses) that the knowledge base and perception raise
    # for input they refuse.
    return JSONResponse({"detail": str(error) or type(error).__name__}, status_code=422)


async def _refused(_: Request, error: query.QueryError) -> JSONResponse:
    status = 503 if error.kind == "busy" else 422
    return JSONResponse({"detail": str(error), "kind": error.kind}, status_code=status)


async def _store_unavailable(_: Request, error: StoreUnavailable) -> JSONResponse:
    # The database went away during the route (FollowStore answers those that find it gone before).
    return JSONResponse({"detail": f"the scene store is unavailable: {error}", "kind": "store_unavailable"},
                        status_code=503, headers={"Retry-After": str(STORE_RETRY_AFTER)})


async def _http(request: Request, error: HTTPException) -> Response:
    if error.status_code == 405:  # RFC 9110: a 405 lists the methods the resource has
        error.headers = {**(error.headers or {}), "Allow": ", ".join(allowed_methods(request))}
    return await http_exception_handler(request, error)


def add_error_handlers(app: FastAPI) -> None:
    app.add_exception_handler(RequestValidationError, _bad_request)
    app.add_exception_handler(NotFound, _not_found)
    app.add_exception_handler(ValueError, _invalid)
    app.add_exception_handler(query.QueryError, _refused)
    app.add_exception_handler(StoreUnavailable, _store_unavailable)
    app.add_exception_handler(HTTPException, _http)
