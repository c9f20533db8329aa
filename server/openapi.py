"""The OpenAPI document, the service's contract: FastAPI's, plus the scene body that ``POST /scenes``
reads itself (``SceneIn``, from :func:`qsn3d.server.bodies.scene_body_schema`), and who may call:
the bearer scheme, the role each operation needs, and the 401/403/429 answers of the ``Gate``
(server/middleware.py), which sits in front of the routes and so is not in FastAPI's own document."""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI
from fastapi.openapi.utils import get_openapi
from qsn3d.server import auth

ERROR_BODY = {"application/json": {"schema": {"$ref": "#/components/schemas/ErrorBody"}}}
GATE_ANSWERS = {
    "401": {"description": "no token, or one the service does not know (only with a token file)",
            "content": ERROR_BODY},
    "403": {"description": "a read token on a route that needs a write token (only with a token file)",
            "content": ERROR_BODY},
    "429": {"description": "more requests a second from this client than --rate-limit allows",
            "headers": {"Retry-After": {"description": "seconds to wait", "schema": {"type": "integer"}}},
            "content": ERROR_BODY},
}
BEARER = {"type": "http", "scheme": "bearer",
          "description": "a token of the service's token file (`qsn3d serve --token-file`); `read` tokens may call "
                         "GET routes, POST /ask and GET /diff, `write` tokens every route. A service without a "
                         "token file takes none."}


def contract(app: FastAPI, scene_schema: dict[str, Any]) -> dict[str, Any]:
    """The document of ``app``, made once and kept (``app.openapi()`` answers it thereafter)."""
    if app.openapi_schema is None:
        document = get_openapi(title=app.title, version=app.version, description=app.description,
                               routes=app.routes)
        components = document.setdefault("components", {})
        components.setdefault("schemas", {})["SceneIn"] = scene_schema
        components["securitySchemes"] = {"bearer": BEARER}
        for path, operations in document.get("paths", {}).items():
            for method, operation in operations.items():
                _gated(operation, method.upper(), path)
        app.openapi_schema = document
    return app.openapi_schema


def _gated(operation: dict[str, Any], method: str, path: str) -> None:
    """Say who may call ``operation`` and what the Gate answers otherwise."""
    responses = operation.setdefault("responses", {})
    if auth.is_public(method, path):
        operation["security"] = []
        return
    # Optional ({}): a service without a token file takes requests without one.
    operation["security"] = [{"bearer": []}, {}]
    role = "write" if auth.needs_write(method, path) else "read"
    note = f"Needs a {role} token when the service has a token file."
    operation["description"] = f"{operation['description']}\n\n{note}" if operation.get("description") else note
    for status, answer in GATE_ANSWERS.items():
        if status == "403" and role == "read":
            continue
        responses.setdefault(status, answer)
