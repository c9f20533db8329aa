"""Cutting captures into their clusters, for a user to label (issue 16: "teach it your room").

The paper trains its SVM on labelled views of the furniture of the room where the robot works (section
4.1, Fig. 4). :func:`cut_capture` runs live mode's perception up to the clusters (:func:`perception.pipeline
.segment`: floor, walls, clusters, geometry; then the model's guess of each cluster, as
:func:`perception.capture.perceive_points` makes it, without rejection) and keeps, for each cluster, what a
training view needs:

- its points in the capture's own frame (the camera frame of a cloud or of a back-projected depth image,
  on the segmentation's 1 cm voxel grid), with their colours when the capture has them;
- the capture's camera -> observer floor frame transform and the camera's height above the floor, with
  which :mod:`perception.training` puts the view back in the floor frame (the classifier's shape
  descriptor needs to know which way is up);
- the cluster's centre and size in the floor frame, the model's guess and confidence, and whether the
  geometry stage found a seat and a back in it (:mod:`perception.geometry`): a category with either in at
  least half of its views is oriented (:func:`perception.training.derived_words`).

:func:`cluster_picture` draws a small picture of one cluster: the capture's frame (its colour image, or its
depth in grey), dimmed, with the cluster's points over it and a box around them.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from qsn3d.perception.camera import KINECT_V1, CameraIntrinsics
from qsn3d.perception.capture import (
    DEFAULT_OPTIONS,
    DEPTH_SUFFIXES,
    _sibling_intrinsics,
    load_model,
    read_capture,
    scene_id_of,
)
from qsn3d.perception.classifier import GEOMETRY_LENGTH, CategoryClassifier
from qsn3d.perception.cloud_io import read_intrinsics

__all__ = ["CutCapture", "CutCluster", "cluster_picture", "cut_capture"]

PICTURE_WIDTH = 320  # pixels: the small picture of a cluster (the frame scaled to this width)
HIGHLIGHT = np.array([255, 40, 40], dtype=np.uint8)  # the cluster's points where the capture has no colour


@dataclass(frozen=True)
class CutCluster:
    """One cluster of a capture, as :func:`cut_capture` found it."""

    number: int  # its index in the capture (largest first)
    points: np.ndarray  # (M, 3) in the capture's own frame (camera frame)
    colours: np.ndarray | None  # (M, 3) uint8 RGB, when the capture has colour
    centre: list[float]  # floor frame, metres: the centre of the perceived box
    size: list[float]  # width, height, depth, metres
    guess: str | None  # the model's best category (``clutter`` included), None when it cannot be described
    confidence: float  # the guess's probability (0 without a guess)
    seat: bool  # whether the geometry stage found a seat ...
    back: bool  # ... and a back in it


@dataclass(frozen=True)
class CutCapture:
    """The clusters of one capture and what is needed to draw them and to train on them."""

    path: Path
    stem: str  # the capture's name without its suffix (scene_id_of): the clusters' files are <stem>-<n>
    camera_to_floor: np.ndarray  # (4, 4) the capture's frame -> observer floor frame
    camera_height: float  # metres above the floor
    intrinsics: CameraIntrinsics  # the camera the frame is drawn with
    image: np.ndarray  # (H, W, 3) uint8: the frame (its colours, else its depth in grey) for the pictures
    clusters: list[CutCluster]


def _rounded(values: Any, digits: int = 4) -> list[float]:
    return [round(float(value), digits) + 0.0 for value in values]


def capture_intrinsics(path: Path, options: dict[str, Any]) -> CameraIntrinsics:
    """The pinhole camera of a capture, as :func:`perception.capture.read_capture` back-projects it (a depth
    image's intrinsics option or sibling file), else Kinect v1's (clouds and layouts)."""
    intrinsics = options.get("intrinsics")
    if path.suffix.lower() in DEPTH_SUFFIXES:
        if intrinsics is None:
            sibling = _sibling_intrinsics(path)
            intrinsics = read_intrinsics(sibling) if sibling is not None else None
        elif not isinstance(intrinsics, CameraIntrinsics):
            intrinsics = read_intrinsics(intrinsics)
    return intrinsics if isinstance(intrinsics, CameraIntrinsics) else KINECT_V1


def cut_capture(path: str | os.PathLike[str], model: CategoryClassifier | str | os.PathLike[str] | None = None,
                options: dict[str, Any] | None = None) -> CutCapture:
    """The clusters of the capture at ``path`` (cloud, depth image or layout, as :func:`read_capture` reads
    them), each with the guess of ``model`` (default: the bundled model). ``options`` as for
    :func:`perception.capture.perceive_capture`; raises ValueError on bad input (no floor, empty cloud,
    unreadable file)."""
    from qsn3d.perception.numeric import one_blas_thread
    from qsn3d.perception.pipeline import SegmentSettings, segment

    path = Path(path)
    options = {**DEFAULT_OPTIONS, **(options or {})}
    points, colours = read_capture(path, options)
    if options.get("colour") is False:
        colours = None
    settings = replace(options["segment"] or SegmentSettings(), background_facing=options["background_facing"])
    segmentation = segment(points, settings, seed=int(options["seed"]), colours=colours)
    classifier = load_model(model)
    vectors: list[np.ndarray | None] = []
    for cluster in segmentation.clusters:
        try:
            vector = classifier.cluster_descriptor(cluster.points, colours=cluster.colours)
        except ValueError:  # too few points with a normal
            vector = None
        vectors.append(vector if vector is not None and np.isfinite(vector[:GEOMETRY_LENGTH]).all() else None)
    guesses: list[tuple[str | None, float]] = [(None, 0.0)] * len(vectors)
    described = [index for index, vector in enumerate(vectors) if vector is not None]
    if described:
        with one_blas_thread():
            labels, confidences = classifier.predict_with_confidence(
                np.stack([vectors[index] for index in described]), reject=False)
        for index, label, confidence in zip(described, labels, confidences, strict=True):
            guesses[index] = (str(label), float(confidence))
    clusters = []
    for number, (cluster, (guess, confidence)) in enumerate(zip(segmentation.clusters, guesses, strict=True)):
        geometry = cluster.geometry
        clusters.append(CutCluster(number, cluster.points_camera, cluster.colours, _rounded(geometry.centre),
                                   _rounded(geometry.size), guess, round(confidence, 4),
                                   geometry.seat is not None, geometry.back is not None))
    camera = capture_intrinsics(path, options)
    return CutCapture(path, scene_id_of(path), segmentation.camera_to_floor, float(segmentation.camera_height),
                      camera, frame_image(points, colours, camera), clusters)


def frame_image(points: np.ndarray, colours: np.ndarray | None, camera: CameraIntrinsics) -> np.ndarray:
    """(H, W, 3) uint8: the capture's frame as a picture. An organised capture of the camera's size (a depth
    image, an organised cloud) with colour is its colour image; other clouds with colour are projected;
    without colour, the depth in grey (nearer brighter)."""
    size = camera.width * camera.height
    if colours is not None and len(colours) == size:
        return np.ascontiguousarray(np.asarray(colours, dtype=np.uint8).reshape(camera.height, camera.width, 3))
    image = np.zeros((camera.height, camera.width, 3), dtype=np.uint8)
    rows, columns, inside = _project(points, camera)
    depth = np.asarray(points, dtype=np.float64)[inside, 2]
    if not len(depth):
        return image
    order = np.argsort(-depth)  # far first: near points win a pixel
    if colours is not None:
        shown = np.asarray(colours, dtype=np.uint8)[inside]
    else:
        shade = 60.0 + 150.0 * (1.0 - np.clip((depth - depth.min()) / max(float(np.ptp(depth)), 1e-6), 0.0, 1.0))
        shown = np.repeat(shade[:, None], 3, axis=1).astype(np.uint8)
    image[rows[order], columns[order]] = shown[order]
    return image


def cluster_picture(capture: CutCapture, cluster: CutCluster, width: int = PICTURE_WIDTH) -> Any:
    """A PIL image of one cluster: the capture's frame, dimmed, the cluster's points drawn over it (their
    colours brightened, red without colour) and a yellow box around them, scaled to ``width`` pixels."""
    from PIL import Image, ImageDraw

    camera = capture.intrinsics
    image = (capture.image.astype(np.float64) * 0.4).astype(np.uint8)
    rows, columns, inside = _project(cluster.points, camera)
    if cluster.colours is not None:
        shown = np.asarray(cluster.colours)[inside]
        # Brightened towards white, so that the cluster stands out of the dimmed frame.
        shown = (0.5 * shown.astype(np.float64) + 0.5 * np.array([255.0, 230.0, 120.0])).astype(np.uint8)
    else:
        shown = np.broadcast_to(HIGHLIGHT, (int(inside.sum()), 3))
    image[rows, columns] = shown
    picture = Image.fromarray(image, "RGB")
    draw = ImageDraw.Draw(picture)
    if len(rows):
        draw.rectangle([int(columns.min()) - 2, int(rows.min()) - 2, int(columns.max()) + 2, int(rows.max()) + 2],
                       outline=(255, 255, 0), width=3)
    height = max(1, round(camera.height * width / camera.width))
    return picture.resize((width, height), Image.Resampling.LANCZOS)


def _project(points: np.ndarray, camera: CameraIntrinsics) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(rows, columns, inside)``: the pixels of camera-frame points in front of the camera, and which
    points they are."""
    points = np.asarray(points, dtype=np.float64)
    z = points[:, 2]
    inside = np.isfinite(points).all(axis=1) & (z > 1e-3)
    safe = np.where(inside, z, 1.0)
    columns = np.rint(camera.fx * points[:, 0] / safe + camera.cx).astype(np.int64)
    rows = np.rint(camera.fy * points[:, 1] / safe + camera.cy).astype(np.int64)
    inside &= (columns >= 0) & (columns < camera.width) & (rows >= 0) & (rows < camera.height)
    return rows[inside], columns[inside], inside

