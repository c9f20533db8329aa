"""Live mode end to end (paper, Fig. 5): a capture file in, perceived objects, facts and narratives out.

The application layer over both halves of the system. The data's path:

1. :func:`perception.capture.read_capture`: the capture file (cloud, depth image or layout) -> camera-frame
   points and colours;
2. :func:`perception.capture.perceive_points`: floor, clusters and the classifier's candidates for each,
   with its measured size (:class:`~perception.capture.ClusterReading`);
3. :func:`kb.api.choose_categories` (``kb/plausibility.pl``), through :func:`choose`: what each cluster
   is, knowing the sizes each category can have (the model's, stated as ``category_size_range/4`` facts)
   and what furniture cannot be: an object of a category, or set aside with the reason (``rejected``) -> a
   scene (the format of :mod:`kb.scene_format`, observer floor frame), objects of the categories that the
   knowledge base says have no front (``oriented`` false in :func:`kb.api.category_table`) left without a
   facing; a model with a fallback stage (its ranges as ``fallback_size_range/4``) names what the first
   stage sets aside because no category's size fits, when the fallback's choice is an object, and what
   the first stage calls background when the fallback's choice is an object of a category the first stage
   does not know (a sofa, a bed);
4. :func:`kb.api.derive`: the scene -> qualitative facts (Prolog clauses);
5. :func:`kb.narrative.narratives`: the scene -> narratives A and B.

:func:`perceive_file` is steps 1-3 with the knowledge base's parameters validated and kept in the scene
(the service's ``POST /scenes`` of a capture, and ``qsn3d render``); :func:`describe` is all five (``qsn3d
describe``, ``qsn3d bench``); :func:`perceive_points` (steps 2-3) is what ``qsn3d evaluate`` perceives its
rendered frames with, so that its figures are those of the same choice. See :mod:`perception.capture` for
the capture formats and the options.
"""

from __future__ import annotations

import os
from functools import lru_cache
from typing import Any

import numpy as np
from qsn3d.kb import api, narrative
from qsn3d.kb.scene_format import validate_params
from qsn3d.perception import capture
from qsn3d.perception.capture import (
    DEFAULT_OPTIONS,
    Choice,
    ClusterReading,
    DescribeError,
    Perceived,
    load_model,
    read_capture,
    timed,
)
from qsn3d.perception.classifier import CategoryClassifier

__all__ = [
    "DEFAULT_OPTIONS",
    "DescribeError",
    "Perceived",
    "camera_to_floor",
    "choose",
    "describe",
    "load_model",
    "narratives_of",
    "non_oriented_categories",
    "perceive_file",
    "perceive_points",
    "read_capture",
    "use_model_categories",
]

Model = CategoryClassifier | str | os.PathLike[str] | None


@lru_cache(maxsize=1)
def non_oriented_categories() -> frozenset[str]:
    """The categories without a front, as the knowledge base states them (the paper's stool, bin and
    table: ``is_oriented(no, O, none)`` for every one of them in Tables 2-9)."""
    return frozenset(category for category, row in api.category_table().items() if not row["oriented"])


def _non_oriented(options: dict[str, Any] | None) -> frozenset[str]:
    """What perception needs to know of the categories under ``options`` (nothing when facing is left to
    the geometry: the knowledge base is then not asked)."""
    if not {**DEFAULT_OPTIONS, **(options or {})}["orientation_by_category"]:
        return frozenset()
    return non_oriented_categories()


def use_model_categories(model: Model) -> dict[str, dict[str, Any]]:
    """Tell the knowledge base the categories ``model`` was taught (``qsn3d train``: their words and
    knowledge in the model's ``category_info``, issue 16), replacing those of another model; returns them,
    ``{name: {"parent", "noun", "plural", "article", "oriented"}}`` (the table's own categories left out)."""
    info = getattr(load_model(model), "category_info", None) or {}
    keys = ("parent", "noun", "plural", "article", "oriented")
    return {name: {key: info[name].get(key) for key in keys} for name in api.use_category_words(info)}


def _with_taught(scene: dict[str, Any], taught: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """A scene with taught categories carries their words (``"categories"``), for whoever narrates it later."""
    used = {obj["category"] for obj in scene["objects"]} & taught.keys()
    if used:
        scene["categories"] = {name: taught[name] for name in sorted(used)}
    return scene


def _without_front(taught: dict[str, dict[str, Any]], options: dict[str, Any] | None) -> frozenset[str]:
    """:func:`_non_oriented` and the taught categories without a front (not in the cached table)."""
    if not {**DEFAULT_OPTIONS, **(options or {})}["orientation_by_category"]:
        return frozenset()
    return non_oriented_categories() | {name for name, words in taught.items() if not words["oriented"]}


def _sizes(model: CategoryClassifier) -> dict[str, dict[str, Any]]:
    """``{category: {measure: [low, high]}}``: the size ranges a model (a stage) learnt."""
    return {category: info["size"] for category, info in model.category_info.items()
            if isinstance(info.get("size"), dict)}


def state_ranges(model: CategoryClassifier) -> int:
    """State ``model``'s size ranges (its stages') as the knowledge base's facts, as :func:`choose` does before
    choosing; the number of that statement (:func:`kb.api.size_range_statements`)."""
    fallback = getattr(model, "fallback", None)
    return api.state_size_ranges(_sizes(model), None if fallback is None else _sizes(fallback))


def choose(readings: list[ClusterReading] | tuple[ClusterReading, ...], threshold: float,
           model: CategoryClassifier) -> list[Choice]:
    """What each cluster of a frame is, as the knowledge base decides (``kb/plausibility.pl``,
    ``cascade_choice/6``), with ``model``'s size ranges stated as its ``category_size_range/4`` facts and,
    when it has a fallback stage, the fallback's as ``fallback_size_range/4``: a cluster the first stage
    sets aside because no category's size fits is the fallback stage's choice (over its candidates, with
    its ranges and threshold) when that is an object, ``(category, confidence, reason)`` with the first
    stage's reason; one it calls background (``clutter``) likewise when that object's category is not
    one of the first stage's (``(category, confidence, "clutter")``); an object of the first stage is
    ``(category, confidence, None)``, a cluster set aside ``(None, 0.0, reason)``. Readings' fallback
    candidates are ignored when ``model`` has no fallback stage.
    The rule of seats reads the longer horizontal side of each reading's box."""
    fallback = getattr(model, "fallback", None)
    clusters = [{"candidates": list(r.candidates),
                 "fallback_candidates": [] if fallback is None else list(r.fallback_candidates),
                 "size": {**r.size, "length": max(float(r.box[0]), float(r.box[2]))}} for r in readings]
    answers = api.choose_categories(_sizes(model), clusters, threshold,
                                    None if fallback is None else _sizes(fallback),
                                    None if fallback is None else fallback.threshold)
    return [(str(a["category"]), float(a["confidence"]), None if "set_aside" not in a else str(a["set_aside"]))
            if "category" in a else (None, 0.0, str(a["reason"])) for a in answers]


def perceive_points(points: np.ndarray, model: Model = None, options: dict[str, Any] | None = None,
                    scene_id: str = "scene", colours: np.ndarray | None = None) -> Perceived:
    """:func:`perception.capture.perceive_points` with the knowledge base's categories without a front and
    its choice of what each cluster is (:func:`choose`)."""
    taught = use_model_categories(model)
    perceived = capture.perceive_points(points, model, options, scene_id, colours,
                                        non_oriented=_without_front(taught, options), decide=choose)
    _with_taught(perceived.scene, taught)
    return perceived


def perceive_file(path: str | os.PathLike[str], model: Model = None, params: dict[str, Any] | None = None, *,
                  options: dict[str, Any] | None = None, details: bool = False) -> dict[str, Any] | Perceived:
    """The scene perceived in a capture file: ``{"id", "objects": [{"id", "category", "confidence",
    "centre", "size", "facing"}], "rejected"?: [{"centre", "size", "points", "reason"}]}`` in the observer
    floor frame (``rejected``: the clusters set aside, when there are any). ``params`` (knowledge-base parameter
    overrides, names as in kb/params.pl) are validated and stored as the scene's ``params``; ``options``
    are perception options (see :data:`perception.capture.DEFAULT_OPTIONS`). With ``details`` the whole
    :class:`~perception.capture.Perceived` is returned (rejected clusters, camera height, per-stage
    timings)."""
    checked_params = validate_params(params)
    taught = use_model_categories(model)
    perceived = capture.perceive_capture(path, model, options, non_oriented=_without_front(taught, options),
                                         decide=choose)
    _with_taught(perceived.scene, taught)
    if checked_params:
        perceived.scene["params"] = checked_params
    if perceived.rejected:  # what was set aside travels with the scene (kb.scene_format's "rejected")
        perceived.scene["rejected"] = perceived.rejected
    return perceived if details else perceived.scene


def camera_to_floor(path: str | os.PathLike[str], options: dict[str, Any] | None = None) -> np.ndarray:
    """The 4x4 transform from the capture's coordinates to the observer floor frame that :func:`describe`
    uses for the capture at ``path`` under ``options``: the segmentation's first stages (finite points, voxel
    grid, floor) again, as :func:`perception.pipeline.segment` runs them (deterministic given the seed)."""
    from dataclasses import replace

    from qsn3d.perception.floor import find_floor
    from qsn3d.perception.pipeline import SegmentSettings, drop_invalid, voxel_grid

    options = {**DEFAULT_OPTIONS, **(options or {})}
    settings = replace(options["segment"] or SegmentSettings(), background_facing=options["background_facing"])
    points = drop_invalid(read_capture(path, options)[0])
    if settings.voxel:
        points = voxel_grid(points, settings.voxel)[0]
    return find_floor(points, settings.floor, seed=int(options["seed"])).camera_to_floor


def narratives_of(scene: dict[str, Any], params: dict[str, Any] | None = None) -> dict[str, str | None]:
    """Narratives A and B of a scene."""
    texts = narrative.narratives(scene, params=params or None)
    return {"A": texts.get("A"), "B": texts.get("B")}


def describe(path: str | os.PathLike[str], model: Model = None, params: dict[str, Any] | None = None, *,
             options: dict[str, Any] | None = None, details: bool = False) -> dict[str, Any]:
    """``{"objects": [...], "facts": ["location_wrt_observer(object_0, left).", ...], "narratives": {"A",
    "B"}}`` for a capture file. ``params`` are knowledge-base parameter overrides (``--set``).

    ``"rejected"`` is always there: the clusters set aside, each ``{"centre", "size", "points", "reason"}``
    (centre and size as an object's; reason ``"clutter"``, ``"unsure"``, ``"too tall for furniture: ..."``,
    ``"wall piece: ..."``, ``"implausible size for officeChair: 3.76 m tall"``, ...). With ``details`` the
    answer also has ``"camera_height"``, ``"points"``, ``"notes"`` and ``"timings"`` (milliseconds per
    stage, from reading the file to the narratives)."""
    perceived = perceive_file(path, model, params, options=options, details=True)
    assert isinstance(perceived, Perceived)
    timings = perceived.timings
    scene = perceived.scene
    with timed(timings, "facts"):
        facts = api.derive(scene, params)["clauses"] if scene["objects"] else []
    notes: list[str] = list(getattr(load_model(model), "notes_", []))  # loaded once: the cached model
    notes += perceived.notes
    with timed(timings, "narratives"):
        if scene["objects"]:
            texts = narratives_of(scene, params)
        else:
            texts = {"A": None, "B": None}
            notes.append("no object recognised: nothing to narrate")
    if not perceived.coloured and scene["objects"]:
        notes.append("no colour used (the capture has none, or it was turned off): categories come from "
                     "geometry alone, less sure of the white chair against the wooden chair")
    if perceived.rejected:
        notes.append(f"{len(perceived.rejected)} cluster(s) set aside (see rejected: unsure, clutter, or of a "
                     f"size no furniture or no likely category has) were not further processed")
    answer: dict[str, Any] = {"objects": scene["objects"], "facts": facts, "narratives": texts,
                              "rejected": perceived.rejected}
    if "categories" in scene:  # the words of taught categories: the JSON narrates again (qsn3d narrate)
        answer["categories"] = scene["categories"]
    if details:
        answer |= {"id": scene["id"], "camera_height": perceived.camera_height,
                   "points": perceived.points, "notes": notes, "timings": timings}
    return answer
