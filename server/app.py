"""The HTTP service: ``create_app()`` builds the service object over a scene store and wires it to
the routes (server/routes/), the middleware and the error answers.

    request ─► BodyLimit (middleware.py) ─► a route (routes/*.py) ─► SceneService (service.py)
            ─► store.py (SQLite) and kb/ (Prolog), server/capture.py (perception), render.py
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import AsyncIterator

from fastapi import FastAPI
from fastapi.staticfiles import StaticFiles
from qsn3d.kb import query
from qsn3d.server.bodies import scene_body_schema
from qsn3d.server.errors import add_error_handlers
from qsn3d.server.middleware import BodyLimit
from qsn3d.server.openapi import contract
from qsn3d.server.routes import page, pictures, reasoning, scenes
from qsn3d.server.service import SceneService
from qsn3d.server.store import SceneStore

DEFAULT_MAX_BODY = 64 * 1024 * 1024


def create_app(data_dir: str | os.PathLike[str], max_body: int = DEFAULT_MAX_BODY,
               query_limits: query.QueryLimits | None = None) -> FastAPI:
    """The service over the store in ``data_dir``, refusing bodies over ``max_body`` bytes."""
    store = SceneStore.open(data_dir)
    report = store.report
    print(f"qsn3d: {report.loaded} stored scenes loaded from {store.path} in {report.seconds:.2f} s",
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
    app.add_middleware(BodyLimit, limit=max_body)
    add_error_handlers(app)
    for group in (page, scenes, pictures, reasoning):
        app.include_router(group.router)
    app.mount("/static", StaticFiles(directory=page.STATIC), name="static")
    scene_schema = scene_body_schema(service.categories())
    app.openapi = lambda: contract(app, scene_schema)  # type: ignore[method-assign]
    return app
