"""Reading a capture and perceiving it (paper, Fig. 5, the perception half of live mode).

The data's path: a capture file -> :func:`read_capture` (camera-frame points and colours) ->
:func:`perceive_points` (:func:`perception.pipeline.segment`: floor, walls, clusters in the observer floor
frame; then the category of each cluster by a :class:`~perception.classifier.CategoryClassifier`) -> a
scene in the format of :mod:`kb.scene_format`. :func:`perceive_capture` is the two in one. This module knows
nothing of the knowledge base: the application layer (:mod:`server.capture`) validates parameters, hands in
the categories the knowledge base says have no front, and adds facts and narratives.

:func:`read_capture` accepts

- point clouds: PCD (ascii, binary, binary_compressed) and PLY, in the camera optical frame (x right, y
  down, z forward, metres), organised or not, with their colours when they have them (``rgb``/``rgba``,
  ``red green blue``);
- depth images: 16-bit PNG or PGM (NYU style), 32-bit TIFF or ``.npy``, back-projected with pinhole
  intrinsics: ``options={"intrinsics": PATH}``, else an ``*_intrinsics*.json`` beside the image whose name
  starts the image's name (``nyu_diningroom_intrinsics.json`` for ``nyu_diningroom_f5_depth.pgm``), else
  Kinect v1's; the depth scale (units per metre) comes from ``options["depth_scale"]``, the intrinsics
  file, or 1000 (millimetres); the colour image registered to it, when there is one beside it
  (``X_depth.png`` -> ``X_color.png``, NYU Depth v2's naming), gives the colours;
- layouts (``*.layout.json``, see :mod:`perception.synth`): rendered on the fly as a synthetic Kinect v1
  frame (seed ``options["seed"]``, default 0), then perceived like a capture. This is how ``make demo``
  describes a bundled scene without a multi-megabyte cloud in the repository.

Each cluster of the segmentation is classified on its floor-frame points and, when the capture has them, its
colours (geometry alone otherwise), by :func:`read_clusters` (which also reads the clusters the service kept of
an uploaded cloud, server/teaching.py, a :class:`ClusterCloud` each): a :class:`ClusterReading` holds its
candidates (every class of the model with its probability, most probable first), its measured size and top above
the floor, its centre and its number of points. What each cluster is, an object of a category or set aside with
a reason, is then chosen by ``decide`` (:mod:`server.capture` hands in the knowledge base's choice,
``kb/plausibility.pl``, which also weighs the categories' sizes); without one, by the paper's rule
(:func:`paper_choices`): a cluster the classifier rejects (confidence below its threshold, or its background
class) is not further processed (section 4.1). A model with a fallback stage
(:attr:`~perception.classifier.CategoryClassifier.fallback`) gives each reading the fallback's candidates as
well (``fallback_candidates``, from the same descriptors in one more batched SVM call), for ``decide`` to weigh;
the paper's rule ignores them. Set-aside clusters are kept in :attr:`Perceived.rejected` with their reason.
Facing comes from the geometry (section 4.3: seat and back planes), with two documented refinements (options
``background_facing`` and ``orientation_by_category``, see DEFAULT_OPTIONS): an object whose back alone was
found faces along that back's normal, away from the observer, and an object of a category without a front
(``non_oriented``: the knowledge base's stool, bin and table) is never oriented. On the evaluation scenes they
raise the facing-sector agreement from about 78 % to about 86 %.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Collection, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
from qsn3d.perception.classifier import CLUTTER, FEATURE_LENGTH, GEOMETRY_LENGTH, CategoryClassifier, shape_descriptor
from qsn3d.perception.cloud_io import (
    DEFAULT_MAX_POINTS,
    CameraIntrinsics,
    CloudFormatError,
    read_cloud,
    read_depth_image,
    read_intrinsics,
)
from qsn3d.perception.training import default_model, default_model_path

__all__ = [
    "DEFAULT_OPTIONS",
    "DEPTH_SUFFIXES",
    "LAYOUT_SUFFIX",
    "Choice",
    "ClusterCloud",
    "ClusterReading",
    "Decide",
    "DescribeError",
    "Perceived",
    "load_model",
    "paper_choices",
    "perceive_capture",
    "perceive_points",
    "read_capture",
    "read_clusters",
    "scene_id_of",
    "timed",
]

DEPTH_SUFFIXES = (".png", ".pgm", ".tif", ".tiff", ".npy")
LAYOUT_SUFFIX = ".layout.json"

# Perception options and their defaults (``options`` of perceive_capture / perceive_points, and of
# server.capture's perceive_file / describe).
DEFAULT_OPTIONS: dict[str, Any] = {
    "intrinsics": None,  # depth images: a CameraIntrinsics or a path to an intrinsics JSON
    "depth_scale": None,  # depth images: units per metre
    "seed": 0,  # layouts: the rendering seed; and the RANSAC seed of the segmentation
    "threshold": None,  # overrides the model's rejection threshold
    "max_points": DEFAULT_MAX_POINTS,
    "segment": None,  # a perception.pipeline.SegmentSettings (None: its defaults; background_facing below wins)
    # Only a back found (section 4.3, "oriented towards the background"): "plane" faces along the back's
    # normal away from the observer (back, back_left or back_right), "paper" straight away ([0, 0, 1]).
    "background_facing": "plane",
    # Categories that have no front (``non_oriented`` of perceive_points: the paper's stool, bin and table,
    # as the knowledge base states them) are never oriented, whatever planes the geometry found in their
    # cluster; False keeps the geometry's answer.
    "orientation_by_category": True,
    # False: the capture's colours are ignored and categories come from geometry alone (the paper's features).
    "colour": True,
}

class DescribeError(ValueError):
    """Input that cannot be described (reported as one line, exit status 2, by the command line)."""


@dataclass(frozen=True)
class ClusterReading:
    """What the classifier and the geometry say of one cluster, before anything is chosen.

    ``size`` has the measures of a category's size ranges (:data:`perception.classifier.SIZE_MEASURES`):
    ``height``, from the cluster's lowest to its highest point; ``width`` and ``depth``, its larger and
    smaller horizontal extent (all three the shape descriptor's, robust percentiles, as the categories'
    ranges were learnt from: the reported box's sides, over all the points, are a few centimetres more);
    ``top``, the height of its top above the floor (the reported box's height)."""

    candidates: tuple[tuple[str, float], ...]  # (category, probability), most probable first; () undescribed
    size: dict[str, float]  # height, width, depth, top (metres)
    centre: list[float]  # the centre of its box, observer floor frame
    box: list[float]  # [width (x), height, depth (z)]: the size it is reported with
    points: int  # points in the cluster
    # The model's fallback stage's candidates (CategoryClassifier.fallback), as ``candidates``: () when the
    # model has no fallback stage or the cluster could not be described.
    fallback_candidates: tuple[tuple[str, float], ...] = ()


# What a cluster is: (category, confidence, None) for an object, (None, confidence, reason) set aside, and
# (category, confidence, reason) for an object of the model's fallback stage, which the first stage set
# aside for ``reason`` (server.capture.choose).
Choice = tuple[str | None, float, str | None]
# Chooses for the clusters of a frame, given the classifier's rejection threshold and its size knowledge.
Decide = Callable[[Sequence[ClusterReading], float, CategoryClassifier], "list[Choice]"]


def paper_choices(readings: Sequence[ClusterReading], threshold: float, model: CategoryClassifier | None = None,
                  ) -> list[Choice]:
    """The paper's rule (section 4.1), sizes not weighed: the most probable category, unless it is the
    background class (reason ``clutter``) or below ``threshold`` (``unsure``)."""
    choices: list[Choice] = []
    for reading in readings:
        if not reading.candidates:
            choices.append((None, 0.0, "unsure"))
            continue
        best, probability = reading.candidates[0]
        if best == CLUTTER:
            choices.append((None, probability, "clutter"))
        elif probability < threshold:
            choices.append((None, probability, "unsure"))
        else:
            choices.append((best, probability, None))
    return choices


@dataclass
class Perceived:
    """What perception made of a capture: the scene and how it was obtained."""

    scene: dict[str, Any]  # scene format: {"id", "objects": [...]} (and "params" when given)
    points: int  # points read from the file (NaN rows of an organised cloud included)
    # Clusters set aside: {"centre", "size" ([w, h, d] as an object's), "points", "reason"}.
    rejected: list[dict[str, Any]] = field(default_factory=list)
    camera_height: float | None = None
    timings: dict[str, float] = field(default_factory=dict)  # stage -> milliseconds
    coloured: bool = False  # whether the capture had colours (else categories come from geometry alone)
    readings: list[ClusterReading] = field(default_factory=list)  # every cluster, in segmentation order
    # Objects of another category than the classifier's most probable one, and why: "object_2: ...".
    notes: list[str] = field(default_factory=list)
    # The segmentation's clusters (perception.pipeline.Cluster), in the order of ``readings``: what the
    # service keeps of an uploaded cloud for the user to label (server/teaching.py).
    clusters: list[Any] = field(default_factory=list)


@contextmanager
def timed(timings: dict[str, float], stage: str) -> Iterator[None]:
    start = time.perf_counter()
    yield
    timings[stage] = timings.get(stage, 0.0) + 1000.0 * (time.perf_counter() - start)


# --- the model ------------------------------------------------------------------------------------------


@lru_cache(maxsize=4)
def _load_cached(path: str, modified: float, size: int) -> CategoryClassifier:
    return CategoryClassifier.load(path)


def load_model(model: CategoryClassifier | str | os.PathLike[str] | None = None) -> CategoryClassifier:
    """A classifier: ``model`` itself, the model file at ``model``, or the default model (the bundled one
    in ``models/``, else one trained once on synthetic views and cached under ``.local/``). Files are
    loaded once per process (keyed by path, size and modification time)."""
    if isinstance(model, CategoryClassifier):
        return model
    if model is None:
        path = default_model_path()
        if not path.exists():
            default_model()
    else:
        path = Path(model)
    try:
        status = os.stat(path)
    except FileNotFoundError:
        raise DescribeError(f"{path}: no such model file") from None
    return _load_cached(str(Path(path).resolve()), status.st_mtime, status.st_size)


# --- reading -------------------------------------------------------------------------------------------


def _is_layout(path: Path) -> bool:
    return path.name.lower().endswith(LAYOUT_SUFFIX) or path.suffix.lower() == ".json"


def _sibling_intrinsics(path: Path) -> Path | None:
    """An ``<prefix>_intrinsics*.json`` beside a depth image whose name starts with ``<prefix>``."""
    best: Path | None = None
    for candidate in path.parent.glob("*intrinsics*.json"):
        prefix = candidate.name.split("_intrinsics")[0].split("intrinsics")[0].rstrip("_-")
        if prefix and path.name.startswith(prefix) and (best is None or len(candidate.name) > len(best.name)):
            best = candidate
    return best


def read_capture(path: str | os.PathLike[str], options: dict[str, Any] | None = None,
                 ) -> tuple[np.ndarray, np.ndarray | None]:
    """``(points (N, 3), colours (N, 3) uint8 or None)``: the camera-frame points of a capture file (cloud,
    depth image or layout), NaN rows allowed, and their colours when the file has them (a cloud's ``rgb``,
    the colour image registered to a depth image, a rendered layout's colour image)."""
    options = {**DEFAULT_OPTIONS, **(options or {})}
    path = Path(path)
    if not path.exists():
        raise DescribeError(f"{path}: no such file")
    if path.is_dir():
        raise DescribeError(f"{path}: is a directory, not a point cloud")
    if _is_layout(path):
        return _render_layout_file(path, int(options["seed"]))
    if path.suffix.lower() in DEPTH_SUFFIXES:
        intrinsics = options["intrinsics"]
        if intrinsics is None:
            sibling = _sibling_intrinsics(path)
            intrinsics = read_intrinsics(sibling) if sibling is not None else None
        elif not isinstance(intrinsics, CameraIntrinsics):
            intrinsics = read_intrinsics(intrinsics)
        cloud = read_depth_image(path, intrinsics, options["depth_scale"], colour=_sibling_colour(path))
    else:
        cloud = read_cloud(path, max_points=int(options["max_points"]))
    if len(cloud) > int(options["max_points"]):
        raise CloudFormatError(f"{path}: {len(cloud)} points is over the limit of {options['max_points']}")
    return cloud.points, cloud.colours


def _sibling_colour(path: Path) -> Path | None:
    """The colour image registered to a depth image: ``X_depth.png`` -> ``X_color.png`` or ``X_colour.png``
    (NYU Depth v2's and ESANet's naming), when it exists."""
    stem = path.stem
    for marker in ("_depth", "-depth"):
        if marker in stem:
            for word in ("color", "colour", "rgb"):
                candidate = path.with_name(stem.replace(marker, marker[0] + word) + ".png")
                if candidate.exists():
                    return candidate
    return None


def _render_layout_file(path: Path, seed: int) -> tuple[np.ndarray, np.ndarray | None]:
    from qsn3d.perception import synth

    try:
        layout = json.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise DescribeError(f"{path}: not a UTF-8 layout JSON") from None
    except json.JSONDecodeError as error:
        raise DescribeError(f"{path}: invalid JSON ({error.msg} at line {error.lineno})") from None
    if not isinstance(layout, dict) or not isinstance(layout.get("objects"), list):
        raise DescribeError(f"{path}: a layout is a JSON object with 'objects' (see perception/synth/)")
    if layout["objects"] and all(isinstance(item, dict) and "centre" in item for item in layout["objects"]):
        try:  # a scene file (scene format): re-created as a layout in a room with the default walls
            layout = synth.layout_from_scene(layout, walls=layout.get("walls", True))
        except (KeyError, TypeError, ValueError) as error:
            raise DescribeError(f"{path}: cannot render this scene ({error})") from None
    for index, item in enumerate(layout["objects"]):
        if not isinstance(item, dict) or not {"category", "x", "z"} <= item.keys():
            raise DescribeError(f"{path}: objects[{index}] needs 'category', 'x' and 'z' (a layout, not a scene)")
        if item["category"] not in synth.FURNITURE:
            raise DescribeError(f"{path}: objects[{index}] has unknown category {item['category']!r} "
                                f"(known: {', '.join(synth.CATEGORIES)})")
    try:
        rendered = synth.render_scene(layout, seed)
    except (KeyError, TypeError) as error:
        raise DescribeError(f"{path}: bad layout ({type(error).__name__}: {error})") from None
    except ValueError as error:  # e.g. a bad "colour"
        raise DescribeError(f"{path}: bad layout ({error})") from None
    return rendered.points, rendered.colours


# --- perceiving ----------------------------------------------------------------------------------------


def ranked(classes: np.ndarray, probabilities: np.ndarray | None) -> tuple[tuple[str, float], ...]:
    """``((category, probability), ...)`` of a row of class probabilities, most probable first (ties in
    ``classes`` order); () for None."""
    if probabilities is None:
        return ()
    order = np.argsort(-probabilities, kind="stable")
    return tuple((str(classes[i]), float(probabilities[i])) for i in order)


@dataclass(frozen=True)
class ClusterCloud:
    """A cluster as the classifier reads it: a segmented cluster (:func:`perceive_points`), or one the service
    kept of an uploaded cloud (server/teaching.py, ``perceive_kept``)."""

    points: np.ndarray  # (N, 3) observer floor frame
    colours: np.ndarray | None  # (N, 3) uint8 RGB, or None: geometry alone
    centre: Sequence[float]  # the centre of its box, observer floor frame
    box: Sequence[float]  # [width (x), height, depth (z)]: the size it is reported with
    count: int  # its number of points


def read_clusters(classifier: CategoryClassifier, clusters: Sequence[ClusterCloud]) -> list[ClusterReading]:
    """The :class:`ClusterReading` of each cluster: its descriptor (:meth:`CategoryClassifier.cluster_descriptor`;
    undescribed when too few of its points have a normal or its geometry columns are not finite: no candidates),
    the candidates of the model and of its fallback stage, when it has one, for all described clusters in one
    batched SVM call each, and its size (the shape descriptor's height, width and depth; the box's height as
    ``top``). BLAS runs on one thread meanwhile (:func:`perception.numeric.one_blas_thread`)."""
    from qsn3d.perception.numeric import one_blas_thread

    # The SVM's kernel is a small product ((clusters, 374) by (374, support vectors)): BLAS threads only
    # contend for the cores, as in the segmentation (5 clusters by 1207 support vectors on the busy 2-core
    # machine: 8 ms with OpenBLAS's 2 threads, 1.5-2.6 ms with one).
    with one_blas_thread():
        vectors: list[np.ndarray | None] = []
        for cluster in clusters:
            try:
                vector = classifier.cluster_descriptor(cluster.points, colours=cluster.colours)
            except ValueError:  # too few points with a normal to describe
                vector = None
            vectors.append(vector if vector is not None and np.isfinite(vector[:GEOMETRY_LENGTH]).all() else None)
        described = [i for i, vector in enumerate(vectors) if vector is not None]
        rows: list[np.ndarray | None] = [None] * len(vectors)
        fallback_rows: list[np.ndarray | None] = [None] * len(vectors)
        fallback = getattr(classifier, "fallback", None)
        if described:  # one SVM call for all clusters of the frame (and one of the fallback stage)
            stacked = np.stack([vectors[i] for i in described])
            for i, row in zip(described, classifier.predict_proba(stacked), strict=True):
                rows[i] = row
            if fallback is not None:  # the same descriptors: the stages describe clusters alike
                for i, row in zip(described, fallback.predict_proba(stacked), strict=True):
                    fallback_rows[i] = row
        readings = []
        for cluster, vector, row, fallback_row in zip(clusters, vectors, rows, fallback_rows, strict=True):
            shape = (vector[FEATURE_LENGTH:FEATURE_LENGTH + 3] if vector is not None
                     else shape_descriptor(cluster.points)[:3])
            box = [float(value) for value in cluster.box]
            size = {"height": float(shape[0]), "width": float(shape[1]), "depth": float(shape[2]), "top": box[1]}
            readings.append(ClusterReading(
                ranked(classifier.classes_, row), size, [float(value) for value in cluster.centre], box,
                int(cluster.count), ranked(fallback.classes_, fallback_row) if fallback is not None else ()))
    return readings


def perceive_points(points: np.ndarray, model: CategoryClassifier | str | os.PathLike[str] | None = None,
                    options: dict[str, Any] | None = None, scene_id: str = "scene",
                    colours: np.ndarray | None = None, *, non_oriented: Collection[str] = frozenset(),
                    decide: Decide | None = None) -> Perceived:
    """Perceive a camera-frame cloud (N, 3), with its colours (N, 3) when it has them: segmentation, the
    classifier's candidates for each cluster (:class:`ClusterReading`), then what each cluster is, chosen by
    ``decide(readings, threshold, model)`` (default :func:`paper_choices`). An object of a category in
    ``non_oriented`` (categories without a front; :mod:`server.capture` passes the knowledge base's) gets no
    facing when the option ``orientation_by_category`` is on."""
    from qsn3d.perception.pipeline import SegmentSettings, perceived_object, segment

    options = {**DEFAULT_OPTIONS, **(options or {})}
    timings: dict[str, float] = {}
    settings = replace(options["segment"] or SegmentSettings(), background_facing=options["background_facing"])
    segmentation = segment(points, settings, seed=int(options["seed"]), colours=colours)
    classifier = load_model(model)  # after the segmentation: bad input fails before a model is loaded
    timings.update({stage: value for stage, value in segmentation.timings.items() if stage != "total"})
    threshold = classifier.threshold if options["threshold"] is None else float(options["threshold"])
    with timed(timings, "classify"):
        readings = read_clusters(classifier, [
            ClusterCloud(cluster.points, cluster.colours, cluster.geometry.centre, cluster.geometry.size,
                         len(cluster.points)) for cluster in segmentation.clusters])
    with timed(timings, "choose"):
        choices = (decide or paper_choices)(readings, threshold, classifier)
    objects: list[dict[str, Any]] = []
    rejected: list[dict[str, Any]] = []
    notes: list[str] = []
    for cluster, reading, (category, confidence, reason) in zip(segmentation.clusters, readings, choices,
                                                                strict=True):
        if category is not None:
            perceived = perceived_object(cluster, len(objects), category, confidence)
            if options["orientation_by_category"] and category in non_oriented:
                perceived["facing"] = None
            if reason is not None:  # the fallback stage's object
                notes.append(f"{perceived['id']}: {category} ({confidence:.2f}) by the model's fallback stage; "
                             f"the first stage set it aside: {reason}")
            elif reading.candidates and reading.candidates[0][0] != category:
                best, probability = reading.candidates[0]
                notes.append(f"{perceived['id']}: {category} ({confidence:.2f}), the most probable category "
                             f"whose sizes it fits; {best} ({probability:.2f}) does not")
            objects.append(perceived)
        else:  # "not further processed" (section 4.1), with the reason
            unknown = perceived_object(cluster, len(rejected), "unknown", 0.0)
            rejected.append({"centre": unknown["centre"], "size": unknown["size"], "points": reading.points,
                             "reason": str(reason or "unsure")})
    scene = {"id": scene_id, "objects": objects}
    return Perceived(scene, len(points), rejected, segmentation.camera_height, timings, colours is not None,
                     readings, notes, list(segmentation.clusters))


def perceive_capture(path: str | os.PathLike[str],
                     model: CategoryClassifier | str | os.PathLike[str] | None = None,
                     options: dict[str, Any] | None = None, *, non_oriented: Collection[str] = frozenset(),
                     decide: Decide | None = None) -> Perceived:
    """Read a capture file and perceive it (:func:`read_capture`, then :func:`perceive_points` with
    ``decide``): the scene is named after the file, and the timings start with ``read`` (milliseconds)."""
    path = Path(path)
    start = time.perf_counter()
    points, colours = read_capture(path, options)
    if options is not None and options.get("colour") is False:
        colours = None
    read_ms = 1000.0 * (time.perf_counter() - start)
    perceived = perceive_points(points, model, options, scene_id=scene_id_of(path), colours=colours,
                                non_oriented=non_oriented, decide=decide)
    perceived.timings = {"read": read_ms, **perceived.timings}
    return perceived


def scene_id_of(path: str | os.PathLike[str]) -> str:
    """The scene id of a capture file: its name without the capture suffix (``living-room.pcd`` ->
    ``living-room``)."""
    name = Path(path).name
    for suffix in (LAYOUT_SUFFIX, *DEPTH_SUFFIXES, ".pcd", ".ply", ".json"):
        if name.lower().endswith(suffix):
            name = name[: -len(suffix)]
            break
    return name or "scene"
