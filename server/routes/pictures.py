"""``/scenes/{id}/render``: the pictures of a stored scene (server/render.py)."""

from __future__ import annotations

import hashlib
from typing import Annotated, Literal

from fastapi import APIRouter, Query, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import Response
from qsn3d.server.errors import ERRORS
from qsn3d.server.routes import Service

View = Literal["top", "camera", "both"]
PictureFormat = Literal["png", "svg"]
MEDIA_TYPES = {"png": "image/png", "svg": "image/svg+xml"}

router = APIRouter(tags=["scenes"])


@router.get("/scenes/{scene_id}/render", response_class=Response, responses=ERRORS | {
    200: {"content": {"image/png": {}, "image/svg+xml": {}}, "description": "the picture"},
    304: {"description": "the picture named by If-None-Match has not changed"}})
async def render(request: Request, scene_id: str, service: Service, view: View = "both",
                 picture_format: Annotated[PictureFormat, Query(alias="format")] = "png") -> Response:
    """The top view (LoRS and DRS regions, Figs. 6 and 7) and/or the camera view of a stored scene."""
    picture = service.cached_picture(scene_id, view, picture_format)
    if picture is None:
        picture = await run_in_threadpool(service.picture, scene_id, view, picture_format)
    # A stored scene never changes, but an id can name another scene in another store.
    tag = '"' + hashlib.sha256(picture).hexdigest()[:32] + '"'
    headers = {"etag": tag, "cache-control": "no-cache"}
    if request.headers.get("if-none-match") == tag:
        return Response(status_code=304, headers=headers)
    return Response(picture, media_type=MEDIA_TYPES[picture_format], headers=headers)
