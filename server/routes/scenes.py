"""``/scenes``: store a scene (JSON, a point cloud or a depth image), list, get and delete stored scenes, and
their narratives and facts."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Query, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import PlainTextResponse, Response
from qsn3d.kb.scene_format import SceneError
from qsn3d.server.bodies import cloud_suffix, parse_json, read_scene_body
from qsn3d.server.errors import ERRORS
from qsn3d.server.routes import Service
from qsn3d.server.schemas import (
    Deleted,
    Description,
    ErrorBody,
    Saliency,
    SceneCreated,
    SceneList,
    StoredSceneOut,
    Style,
)

router = APIRouter(prefix="/scenes", tags=["scenes"])

# The route reads its body itself (a scene JSON or a point cloud), so the document says what it takes.
SCENE_BODY: dict[str, Any] = {
    "requestBody": {
        "required": True,
        "description": "a scene JSON, or a point cloud (PCD or PLY) as the raw body or as a multipart file, or "
                       "(multipart only) a depth image with its camera's intrinsics, perceived as `qsn3d describe "
                       "IMAGE --intrinsics JSON [--depth-scale S]` perceives it (a colour image registered to "
                       "it, pixel for pixel, gives the points their colours)",
        "content": {
            "application/json": {"schema": {"$ref": "#/components/schemas/SceneIn"}},
            "application/octet-stream": {"schema": {"type": "string", "format": "binary"}},
            "multipart/form-data": {"schema": {"type": "object", "properties": {
                "file": {"type": "string", "format": "binary",
                         "description": "a scene JSON, a PCD/PLY point cloud, or a depth image (with intrinsics)"},
                "depth": {"type": "string", "format": "binary",
                          "description": "a depth image: a 16-bit PNG or a PGM (P5/P2), one value a pixel, 0 for "
                                         "no reading"},
                "intrinsics": {"type": "string", "format": "binary",
                               "description": "with a depth image, required: JSON {width, height, fx, fy, cx, "
                                              "cy} or Open3D's {width, height, intrinsic_matrix} (column-major), "
                                              "optionally depth_scale_units_per_metre"},
                "colour": {"type": "string", "format": "binary",
                           "description": "with a depth image, optional: an 8-bit RGB image (PNG, JPEG) of the "
                                          "same size registered to it"},
                "depth_scale": {"type": "number", "exclusiveMinimum": 0,
                                "description": "with a depth image, optional: depth units per metre (default the "
                                               "intrinsics' own, else 1000 for integer images)"}}}},
        },
    }
}
# GET /scenes/{id}/facts answers Prolog text, and its errors JSON like every other route's.
JSON_ERRORS = {status: {"description": response["description"],
                        "content": {"application/json": {"schema": {"$ref": "#/components/schemas/ErrorBody"}}}}
               for status, response in ERRORS.items()}


@router.post("", status_code=201, response_model=SceneCreated, openapi_extra=SCENE_BODY,
             responses=ERRORS | {413: {"model": ErrorBody, "description": "body too large"}})
async def post_scene(request: Request, service: Service) -> SceneCreated:
    """Store a scene (JSON) or the scene perceived in a point cloud or a depth image; answer its facts and
    narratives."""
    body = await read_scene_body(request)
    if body.depth is not None:
        depth = body.depth
        options = {"intrinsics": depth.intrinsics, "depth_scale": depth.depth_scale}
        return await run_in_threadpool(service.add_cloud, depth.data, depth.suffix, body.file_name,
                                       options=options, colour=depth.colour)
    if body.is_json:
        return await run_in_threadpool(service.add_json, parse_json(body.data))
    suffix = cloud_suffix(body.data)
    if suffix is None:
        raise SceneError("the body is neither a scene JSON, a PCD/PLY point cloud nor a depth image (PNG, PGM)")
    return await run_in_threadpool(service.add_cloud, body.data, suffix, body.file_name)


@router.get("", response_model=SceneList)
def list_scenes(service: Service, tag: str | None = Query(None, max_length=200), offset: int = Query(0, ge=0),
                limit: int = Query(1000, ge=1, le=100_000)) -> SceneList:
    return service.summaries(tag, offset, limit)


@router.get("/{scene_id}", response_model=StoredSceneOut, responses=ERRORS)
def get_scene(scene_id: str, service: Service) -> StoredSceneOut:
    return service.stored(scene_id)


@router.delete("/{scene_id}", response_model=Deleted, responses=ERRORS)
def delete_scene(scene_id: str, service: Service) -> Deleted:
    service.delete(scene_id)
    return Deleted(id=scene_id)


@router.get("/{scene_id}/describe", response_model=Description, response_model_exclude_none=True,
            responses=ERRORS)
async def describe(scene_id: str, service: Service, saliency: Saliency = "both", style: Style = "paper"
                   ) -> Description:
    """The scene's narratives A and B (cached: a stored scene never changes)."""
    narratives = service.cached_narratives(scene_id, saliency, style)
    if narratives is None:
        narratives = await run_in_threadpool(service.narratives, scene_id, saliency, style)
    return Description(id=scene_id, narratives=narratives)


@router.get("/{scene_id}/facts", response_class=PlainTextResponse, responses=JSON_ERRORS | {
    200: {"content": {"text/plain": {}}, "description": "Prolog text that swipl consults"}})
def facts(scene_id: str, service: Service) -> Response:
    return PlainTextResponse(service.facts_text(scene_id))
