"""The OpenAPI document, the service's contract: FastAPI's, plus the scene body that ``POST /scenes``
reads itself (``SceneIn``, from :func:`qsn3d.server.bodies.scene_body_schema`)."""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI
from fastapi.openapi.utils import get_openapi


def contract(app: FastAPI, scene_schema: dict[str, Any]) -> dict[str, Any]:
    """The document of ``app``, made once and kept (``app.openapi()`` answers it thereafter)."""
    if app.openapi_schema is None:
        document = get_openapi(title=app.title, version=app.version, description=app.description,
                               routes=app.routes)
        document.setdefault("components", {}).setdefault("schemas", {})["SceneIn"] = scene_schema
        app.openapi_schema = document
    return app.openapi_schema
