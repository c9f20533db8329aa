"""The HTTP service's request and response models: the OpenAPI document is the contract.

The body of ``POST /scenes`` is not here: the route reads it itself (it also takes point clouds),
and its schema, ``SceneIn``, comes from the scene format that validates it (server/bodies.py).
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

Saliency = Literal["size", "proximity", "both"]
Style = Literal["paper", "extended"]


class PerceivedObject(BaseModel):
    """One stored object, as kb.scene_format normalised it (metres; x right, y down, z forward)."""

    id: str
    category: str = Field(examples=["armChair"])
    centre: list[float] = Field(min_length=3, max_length=3, examples=[[-1.1, 0.55, 3.2]])
    size: list[float] = Field(min_length=3, max_length=3, description="width (x), height (y), depth (z)")
    facing: list[float] | None = Field(None, min_length=3, max_length=3,
                                       description="the object's front as a vector; null if not oriented")
    confidence: float | None = Field(None, ge=0, le=1)


class RejectedCluster(BaseModel):
    """A cluster perception set aside: no object of the scene, no facts (kb/plausibility.pl says why)."""

    centre: list[float] = Field(min_length=3, max_length=3, description="x, y, z (metres, observer floor frame)")
    size: list[float] = Field(min_length=3, max_length=3, description="width (x), height (y), depth (z)")
    points: int | None = Field(None, ge=0, description="points in the cluster")
    reason: str = Field(examples=["clutter", "unsure", "wall piece: 0.04 m thin, 1.63 m tall or wide",
                                  "implausible size for officeChair: 3.76 m tall"])


class Narratives(BaseModel):
    """The two narratives of the paper (section 6): A by saliency, B along the observer's view."""

    A: str | None = Field(None, description="by saliency (size); left out when saliency=proximity")
    B: str | None = Field(None, description="from the closest object; left out when saliency=size")


class SceneCreated(BaseModel):
    id: str = Field(examples=["s1"])
    objects: list[PerceivedObject]
    facts: list[str] = Field(description="the paper's facts (Table 1) as Prolog clauses")
    narratives: Narratives
    rejected: list[RejectedCluster] = Field(default_factory=list, description="what perception set aside in a "
                                            "point cloud (or the scene's own \"rejected\"), and why")
    model: str | None = Field(None, description="the model that perceived it ('bundled' or a trained one); "
                                                "null for a scene posted as JSON")


class SceneSummary(BaseModel):
    id: str
    name: str | None
    tags: list[str]
    time: str = Field(description="ISO 8601, UTC")
    objects: int = Field(description="number of perceived objects")


class SceneList(BaseModel):
    count: int = Field(description="scenes matching, before offset and limit")
    scenes: list[SceneSummary]


class StoredSceneOut(BaseModel):
    id: str
    name: str | None
    tags: list[str]
    time: str
    params: dict[str, Any]
    objects: list[PerceivedObject]
    rejected: list[RejectedCluster] = Field(default_factory=list, description="the clusters set aside when the "
                                            "scene was perceived, as long as the process that stored it runs")
    model: str | None = Field(None, description="the model that perceived it ('bundled' or a trained one); "
                                                "null for a scene posted as JSON")


class Deleted(BaseModel):
    id: str
    deleted: bool = True


class Description(BaseModel):
    id: str
    narratives: Narratives


# Exactly one of the two is a string (the other absent or null): what _one_of below checks.
_ONE_OF = [{"required": [name], "properties": {name: {"type": "string"}}} for name in ("question", "query")]


class AskRequest(BaseModel):
    """Either an English question or a Prolog goal about a stored scene."""

    model_config = ConfigDict(extra="forbid", json_schema_extra={"oneOf": _ONE_OF})

    question: str | None = Field(None, max_length=2000, examples=["where is the armchair?"])
    query: str | None = Field(None, max_length=4000, examples=["location_wrt_observer(O, left)"])
    scene: str | None = Field(None, max_length=40, description="a stored scene id; default the most recent")

    @model_validator(mode="after")
    def _one_of(self) -> AskRequest:
        if (self.question is None) == (self.query is None):
            raise ValueError("give exactly one of 'question' (English) or 'query' (a Prolog goal)")
        return self


class Answer(BaseModel):
    answer: str
    facts: list[Any]


class AskNotUnderstood(BaseModel):
    """A question the grammar cannot read (422)."""

    detail: str = Field(description="where the parser stopped, and the suggestions")
    suggestions: list[str] = Field(description="two or three questions of the grammar closest to the one asked")


class QueryAnswer(BaseModel):
    bindings: list[dict[str, Any]] = Field(description="one object per answer: variable name to value")
    truncated: bool = Field(description="true when there were more answers than the cap")


class TidyStep(BaseModel):
    """One step of a tidy plan, in the order to carry it out (kb/diff.pl, tidy_steps/5)."""

    action: Literal["move", "turn", "bring", "remove"] = Field(
        description="move: to its place in the earlier scene; turn: stays, turns to its facing there; bring: a "
                    "missing object back to its place; remove: take away an object the earlier scene lacks")
    object: str = Field(description="the object's id in the later scene (for bring, its id in the earlier one)")
    category: str
    to: list[float] | None = Field(min_length=3, max_length=3, description="the floor-frame centre to put it at "
                                   "(metres; x right, y down, z forward); null for turn and remove")
    facing: list[float] | None = Field(min_length=3, max_length=3, description="the facing to give it; null: "
                                       "leave it as it is (a non-oriented object, or remove)")
    relative_to: str | None = Field(description="the anchor: an object already in place that no later step "
                                    "touches, never the object itself; null: the observer")
    text: str = Field(description="the step as one English sentence naming its anchor")


class DiffOut(BaseModel):
    changes: list[Any]
    plan: list[Any]
    steps: list[TidyStep] = Field(description="the plan in the order to carry it out")
    verified: bool = Field(description="true when the steps, applied to the later scene, give the earlier "
                                       "scene's facts (checked in Prolog before answering)")
    unrestored: list[str] = Field(description="when not verified: the facts that differ, 'missing: F' (of the "
                                              "earlier scene) or 'extra: F'")
    text: str = Field(description="the changes in one sentence, then one sentence per step")


class Health(BaseModel):
    status: Literal["ok"] = "ok"
    scenes: int
    loaded_in_seconds: float
    dropped: list[str] = Field(description="what the store could not recover at start-up")
    available: dict[str, bool] = Field(description="the parts of qsn3d: narrative, reasoning, perception (always "
                                                   "true; kept for the clients that read it)")


class ErrorBody(BaseModel):
    detail: Any = Field(description="what is wrong")


# --- teaching it the user's room (issue 16; server/teaching.py) ---------------------------------------------

# A category or model name (perception/training.py CATEGORY_NAME): letters and digits, words joined by single
# hyphens or underscores, a letter first, at most 40 characters.
NAME_PATTERN = r"^[A-Za-z][A-Za-z0-9]*(?:[-_][A-Za-z0-9]+)*$"


class ClusterOut(BaseModel):
    """A cluster kept with a scene perceived in a cloud: what a user labels."""

    n: int = Field(ge=0, description="its number in the scene (segmentation order, largest first)")
    centre: list[float] = Field(min_length=3, max_length=3, description="x, y, z (metres, observer floor frame)")
    size: list[float] = Field(min_length=3, max_length=3, description="width (x), height (y), depth (z)")
    points: int = Field(ge=0, description="points in the cluster")
    guess: str | None = Field(description="the perceiving model's most probable category (clutter included)")
    confidence: float = Field(ge=0, le=1)
    label: str | None = Field(description="the category the user gave it ('clutter': background); null until given")
    cells: list[list[int]] | None = Field(None, description="with ?cells=true only: the 8-pixel squares [column, "
                                          "row] of the camera view (see ClusterList.view) that its points fall "
                                          "in, seen from the capture's camera: a depth image's intrinsics, else "
                                          "Kinect v1's (640x480)")


class CameraView(BaseModel):
    width: int = Field(gt=0, description="pixels")
    height: int = Field(gt=0, description="pixels")


class ClusterList(BaseModel):
    clusters: list[ClusterOut]
    view: CameraView | None = Field(None, description="with ?cells=true only: the size of the camera image the "
                                                      "squares are in (a depth image's own, else 640x480)")


class LabelIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    category: str | None = Field(max_length=40, pattern=NAME_PATTERN, examples=["dining-chair", "clutter"],
                                 description="a category (existing or new), 'clutter' for background; null takes "
                                             "the label back")


class LabelOut(BaseModel):
    n: int
    label: str | None


class ModelIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str = Field(max_length=40, pattern=NAME_PATTERN, examples=["my-room"])
    with_bundled: bool = Field(False, description="add the bundled model's training views (keep its categories)")


class ModelStatus(BaseModel):
    name: str
    status: Literal["training", "ready", "failed"]
    progress: float = Field(ge=0, le=1)
    accuracy: float | None = Field(None, ge=0, le=1, description="cross-validated accuracy")
    categories: list[str]
    error: str | None = None


class ModelList(BaseModel):
    active: str = Field(description="the model every posted cloud is perceived with")
    models: list[ModelStatus]


class ActiveIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str = Field(max_length=40, pattern=NAME_PATTERN, examples=["my-room", "bundled"])


class ActiveOut(BaseModel):
    active: str


class PerceiveIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    model: str = Field(max_length=40, pattern=NAME_PATTERN, examples=["my-room", "bundled"])
