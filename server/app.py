"""The HTTP service: ``create_app()`` builds the service object over a scene store and wires it to
the routes (server/routes/), the middleware and the error answers.

    request ─► Gate: token, role, rate (middleware.py, auth.py, limits.py) ─► BodyLimit ─► FollowStore
            ─► a route (routes/*.py) ─► SceneService (service.py)
            ─► store.py (SQLite; store_postgres.py) and kb/ (Prolog), server/capture.py (perception), render.py
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
from collections.abc import AsyncIterator

from fastapi import FastAPI
from fastapi.staticfiles import StaticFiles
from qsn3d.kb import query
from qsn3d.server.auth import TokenTable
from qsn3d.server.bodies import scene_body_schema
from qsn3d.server.errors import add_error_handlers
from qsn3d.server.limits import RateLimiter
from qsn3d.server.middleware import BodyLimit, FollowStore, Gate
from qsn3d.server.openapi import contract
from qsn3d.server.routes import page, pictures, reasoning, scenes, teaching
from qsn3d.server.service import SceneService
from qsn3d.server.store import SceneStore

DEFAULT_MAX_BODY = 64 * 1024 * 1024
# How `qsn3d serve` hands its settings to the application that each uvicorn worker builds.
SETTINGS_VARIABLE = "QSN3D_SERVE_SETTINGS"


def create_app(data_dir: str | os.PathLike[str], max_body: int = DEFAULT_MAX_BODY,
               query_limits: query.QueryLimits | None = None, token_file: str | os.PathLike[str] | None = None,
               rate_limit: float | None = None) -> FastAPI:
    """The service over the store in ``data_dir``, refusing bodies over ``max_body`` bytes; with
    ``token_file``, only for callers with a token (auth.py); with ``rate_limit``, at most that many
    requests a second per client (limits.py)."""
    tokens = TokenTable.read(token_file) if token_file is not None else None
    limiter = RateLimiter(rate_limit) if rate_limit else None
    store = SceneStore.open(data_dir)
    report = store.report
    print(f"qsn3d: {report.loaded} stored scenes loaded from {store.location} in {report.seconds:.2f} s",
          file=sys.stderr, flush=True)
    for line in report.dropped:
        print(f"qsn3d: dropped at start-up: {line}", file=sys.stderr, flush=True)
    service = SceneService(store, query_limits=query_limits)

    @contextlib.asynccontextmanager
    async def lifespan(_: FastAPI) -> AsyncIterator[None]:
        yield
        store.close()

    app = FastAPI(title="qsn3d", version="0.1.0", lifespan=lifespan,
                  description="Qualitative spatial descriptors of 3D indoor scenes (QSn3D): stored scenes, "
                              "their Prolog facts and English narratives, questions, goals and diffs.")
    app.state.service = service
    app.add_middleware(FollowStore, follow=service.follow_store)    # innermost: after the Gate let it in
    app.add_middleware(BodyLimit, limit=max_body)
    app.add_middleware(Gate, tokens=tokens, limiter=limiter)     # added last: runs first
    add_error_handlers(app)
    for group in (page, scenes, teaching, pictures, reasoning):
        app.include_router(group.router)
    app.mount("/static", StaticFiles(directory=page.STATIC), name="static")
    scene_schema = scene_body_schema(service.categories())
    app.openapi = lambda: contract(app, scene_schema)  # type: ignore[method-assign]
    return app


def app_from_settings() -> FastAPI:
    """The application of ``qsn3d serve``, from the settings it put in ``$QSN3D_SERVE_SETTINGS``
    (uvicorn's factory: every worker process builds its own)."""
    settings = json.loads(os.environ[SETTINGS_VARIABLE])
    return create_app(settings["data"], max_body=settings["max_body"], token_file=settings.get("token_file"),
                      rate_limit=settings.get("rate_limit"))
