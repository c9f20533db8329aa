"""The HTTP routes, one ``APIRouter`` per group: scenes, reasoning (questions, goals, diffs),
pictures, and the page with the service's health. Each route is a few lines: it reads the
request and hands it to the :class:`~qsn3d.server.service.SceneService` that ``Depends`` gives it.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Request
from qsn3d.server.service import SceneService


async def scene_service(request: Request) -> SceneService:
    """The service that create_app() built for this application (async: FastAPI would run a plain
    function in its thread pool, about 0.7 ms a request on this machine)."""
    return request.app.state.service


Service = Annotated[SceneService, Depends(scene_service)]
