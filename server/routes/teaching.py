"""Teaching it the user's room (issue 16, parts 4 and 5): the clusters kept with a scene perceived in a cloud
and their labels, models trained from them in the background, the active model, and a stored scene
perceived again with another model.  The work is server/teaching.py's."""

from __future__ import annotations

from fastapi import APIRouter, HTTPException, Path, Query
from fastapi.concurrency import run_in_threadpool
from qsn3d.server.errors import ERRORS
from qsn3d.server.routes import Service
from qsn3d.server.schemas import (
    ActiveIn,
    ActiveOut,
    CameraView,
    ClusterList,
    ClusterOut,
    ErrorBody,
    LabelIn,
    LabelOut,
    ModelIn,
    ModelList,
    ModelStatus,
    PerceiveIn,
    SceneCreated,
)
from qsn3d.server.service import NotFound
from qsn3d.server.teaching import Conflict, Teacher

router = APIRouter(tags=["teaching"])
# A body that is not JSON is FastAPI's 400 (as for POST /ask).
BODY_ERRORS = ERRORS | {400: {"model": ErrorBody, "description": "the body is not JSON"}}
CONFLICT = {409: {"model": ErrorBody, "description": "a model of that name exists, another is training, or the "
                                                     "labelled clusters are not enough (none, or one category)"}}


@router.get("/scenes/{scene_id}/clusters", response_model=ClusterList, response_model_exclude_unset=True,
            responses=ERRORS)
def clusters(scene_id: str, service: Service,
             cells: bool = Query(False, description="add each cluster's squares of the camera view (the page "
                                                    "draws them and a click on one picks the cluster)")
             ) -> ClusterList:
    """The clusters perception kept of the cloud the scene was perceived in, with their labels."""
    listing = Teacher(service, NotFound).clusters(scene_id, cells)
    return ClusterList(clusters=[ClusterOut(**c) for c in listing["clusters"]],
                       **({"view": CameraView(**listing["view"])} if "view" in listing else {}))


@router.post("/scenes/{scene_id}/clusters/{n}/label", response_model=LabelOut, responses=BODY_ERRORS)
def label(scene_id: str, body: LabelIn, service: Service, n: int = Path(ge=0, le=1_000_000)) -> LabelOut:
    """Give a cluster a category (existing or new; ``clutter``: background), or take its label back (null)."""
    return LabelOut(**Teacher(service, NotFound).label(scene_id, n, body.category))


@router.post("/scenes/{scene_id}/perceive", status_code=201, response_model=SceneCreated, responses=BODY_ERRORS)
async def perceive(scene_id: str, body: PerceiveIn, service: Service) -> SceneCreated:
    """Perceive a stored scene's clusters again with another model; the result is stored as a new scene."""
    return await run_in_threadpool(Teacher(service, NotFound).perceive, scene_id, body.model)


@router.post("/models", status_code=202, response_model=ModelStatus, responses=BODY_ERRORS | CONFLICT)
def train(body: ModelIn, service: Service) -> ModelStatus:
    """Train a model from the labelled clusters of all stored scenes, in the background."""
    try:
        return ModelStatus(**Teacher(service, NotFound).train(body.name, body.with_bundled))
    except Conflict as error:
        raise HTTPException(409, str(error)) from None


@router.get("/models", response_model=ModelList)
def models(service: Service) -> ModelList:
    return ModelList(**Teacher(service, NotFound).models())


@router.put("/models/active", response_model=ActiveOut, responses=BODY_ERRORS)
def activate(body: ActiveIn, service: Service) -> ActiveOut:
    """Perceive every cloud posted from now on with this model (``bundled``: the bundled one)."""
    return ActiveOut(**Teacher(service, NotFound).activate(body.name))


@router.get("/models/active", response_model=ModelStatus)
def active(service: Service) -> ModelStatus:
    """The model every posted cloud is perceived with."""
    return ModelStatus(**Teacher(service, NotFound).model(service.models.active_path()[0]))


@router.get("/models/{name}", response_model=ModelStatus, responses=ERRORS)
def model(name: str, service: Service) -> ModelStatus:
    return ModelStatus(**Teacher(service, NotFound).model(name))
