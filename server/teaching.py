"""Teaching the service the user's room over HTTP (issue 16, parts 4 and 5): the clusters a scene perceived in
an uploaded cloud keeps, their labels, models trained from the labelled clusters of all stored scenes, the
active model every posted cloud is perceived with, and a stored scene perceived again with another model.

The clusters (:func:`cluster_records`) are kept in the store beside their scene, in the same transaction
(server/store.py, server/store_postgres.py: a side table): each is its points in the observer floor frame
thinned on the bundled model's 2 cm grid (the mean point of each occupied cube, how many points it had and
their colours: the classifier thins a cluster on the same grid and takes every point's colour, so the
descriptor is the same, to 1e-6, from the kept points as from the cloud's), at most :data:`MAX_CLUSTER_POINTS`
cubes (a seeded random subset beyond), what perception made of it (centre, size, facing, the model's guess),
and the squares of the camera view its points fall in (what the page draws, ``GET /scenes/{id}/clusters?cells=
true``).

Models (:class:`Models`) live in a directory of their own, ``<data dir>/models`` for a SQLite store; for a
PostgreSQL store ``$QSN3D_MODELS``, else the default data directory's ``models`` (server/store.py
``default_data_dir``); never the bundled model's ``models/``. ``NAME.npz`` is a model, ``NAME.json`` its
status, ``active.json`` names the active one (read at every upload, its stamp checked before every goal: every
worker process follows it).
Training (:meth:`Models.start`) runs in a background thread at lower priority, one at a time (a lock file),
with :func:`perception.training.train_directory` on a training directory written from the labelled clusters
(as ``qsn3d train DIR --with-bundled`` trains: the bundled model's C/gamma grid, views brought to 40 by
perturbed copies).
"""

from __future__ import annotations

import base64
import fcntl
import json
import os
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
from qsn3d.server.stored_scenes import SceneClusters

BUNDLED = "bundled"                 # the name of the bundled model (models/qsn3d-synthetic.npz)
RESERVED = (BUNDLED, "active")      # names a trained model cannot have
VOXEL = 0.02                        # metres: the bundled model's grid (CategoryClassifier.voxel)
MAX_CLUSTER_POINTS = 10000          # cubes kept per cluster: at most 10000 x 16 B + their points' colours
                                    # (3 B each, at most 8 points a cube on the segmentation's 1 cm grid), ~0.5 MB
MAX_CLUSTERS = 64                   # clusters kept per scene (the largest first)
AUGMENT_TO = 40                     # as `qsn3d train --augment`'s default
MODELS_VARIABLE = "QSN3D_MODELS"    # the models directory of a PostgreSQL store
ACTIVE_FILE = "active.json"
LOCK_FILE = ".training.lock"
CELL = 8                            # pixels: the squares of the camera view a cluster covers (GET ...?cells=true)
NEAR = 0.1                          # metres: points nearer the camera plane are not drawn (server/render.py's)


class Conflict(RuntimeError):
    """A request the present state refuses (409): a model of that name exists, another is training."""


# --- the clusters kept with a scene ----------------------------------------------------------------------


def _encode(array: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(array).tobytes()).decode("ascii")


def _decode(text: str, dtype: Any, columns: int) -> np.ndarray:
    return np.frombuffer(base64.b64decode(text), dtype=dtype).reshape(-1, columns) if columns > 1 \
        else np.frombuffer(base64.b64decode(text), dtype=dtype)


def thin(points: np.ndarray, colours: np.ndarray | None, voxel: float = VOXEL, limit: int = MAX_CLUSTER_POINTS,
         seed: int = 0) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
    """``(mean points, colours or None, counts)`` of the occupied ``voxel`` cubes of a floor-frame cluster, at
    most ``limit`` cubes (a random subset, seeded, beyond): each cube's mean point and how many points it had,
    and the colours of those points, cube after cube (the classifier's colour columns take every point's)."""
    points = np.asarray(points, dtype=np.float64)
    finite = np.isfinite(points).all(axis=1)
    points = points[finite]
    colours = None if colours is None else np.asarray(colours, dtype=np.uint8)[finite]
    cells = np.floor(points / voxel).astype(np.int64)
    _, inverse, counts = np.unique(cells, axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.reshape(-1)
    means = np.stack([np.bincount(inverse, points[:, k]) for k in range(3)], axis=1) / counts[:, None]
    keep = np.arange(len(means))
    if len(means) > limit:
        keep = np.sort(np.random.default_rng(seed).choice(len(means), limit, replace=False))
    kept_colours = None
    if colours is not None:
        order = np.argsort(inverse, kind="stable")          # the points cube after cube
        chosen = np.zeros(len(means), dtype=bool)
        chosen[keep] = True
        kept_colours = colours[order][chosen[inverse[order]]]
    return means[keep], kept_colours, counts[keep]


def cluster_cloud(record: dict[str, Any]) -> tuple[np.ndarray, np.ndarray | None]:
    """A kept cluster's floor-frame points and colours: each cube's mean point as many times as it had points,
    beside the colours of those points."""
    cloud = record["cloud"]
    counts = _decode(cloud["count"], np.uint32, 1).astype(np.int64)
    points = np.repeat(_decode(cloud["xyz"], np.float32, 3).astype(np.float64), counts, axis=0)
    colours = None if cloud.get("rgb") is None else _decode(cloud["rgb"], np.uint8, 3)
    return points, colours


def cluster_records(perceived: Any, intrinsics: Any = None) -> list[dict[str, Any]]:
    """What to keep of the clusters of a :class:`perception.capture.Perceived` (its ``clusters``, ``readings``,
    scene objects and ``rejected``, in segmentation order): one record per cluster, the largest
    :data:`MAX_CLUSTERS`. ``intrinsics`` (a :class:`perception.camera.CameraIntrinsics`: a depth image's) is the
    camera the squares of the view are taken with (:func:`camera_cells`); None: Kinect v1's (a cloud's)."""
    camera = _camera(intrinsics)
    objects = list(perceived.scene["objects"])
    rejected = list(perceived.rejected)
    records = []
    for n, (cluster, reading) in enumerate(zip(perceived.clusters, perceived.readings, strict=True)):
        centre = [round(float(v), 4) + 0.0 for v in cluster.geometry.centre]
        made: dict[str, Any] = {"object": None, "reason": None}
        if objects and objects[0]["centre"] == centre:        # each cluster is the next object or set aside
            made["object"] = objects.pop(0)["id"]
        elif rejected:
            made["reason"] = rejected.pop(0)["reason"]
        if n >= MAX_CLUSTERS:
            continue
        points, colours, counts = thin(cluster.points, cluster.colours)
        guess, confidence = reading.candidates[0] if reading.candidates else (None, 0.0)
        geometry = cluster.geometry
        records.append({
            "n": n, "centre": centre, "size": [round(float(v), 4) + 0.0 for v in geometry.size],
            "facing": None if geometry.facing is None else [round(float(v), 6) + 0.0 for v in geometry.facing],
            "points": int(reading.points), "guess": guess, "confidence": round(float(confidence), 4),
            "seat": geometry.seat is not None, "back": geometry.back is not None,
            "camera_height": float(perceived.camera_height or 0.0), **made,
            "cells": camera_cells(cluster.points_camera, intrinsics=camera),
            "view": [int(camera.width), int(camera.height)],
            "cloud": {"xyz": _encode(points.astype(np.float32)),
                      "rgb": None if colours is None else _encode(colours),
                      "count": _encode(counts.astype(np.uint32))}})
    return records


def _camera(intrinsics: Any = None) -> Any:
    """``intrinsics``, else Kinect v1's (the camera of a cloud, whose intrinsics are not known)."""
    from qsn3d.perception.camera import KINECT_V1

    return KINECT_V1 if intrinsics is None else intrinsics


def camera_cells(points: np.ndarray, cell: int = CELL, intrinsics: Any = None) -> list[list[int]]:
    """The ``cell``-pixel squares ``[column, row]``, row after row, of the camera view (``intrinsics``: the
    capture's pinhole camera, a :class:`perception.camera.CameraIntrinsics`; default Kinect v1, 640x480) that
    camera-frame points (x right, y down, z forward) fall in: what the page draws and a click picks."""
    K = _camera(intrinsics)
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    points = points[np.isfinite(points).all(axis=1) & (points[:, 2] > NEAR)]
    u = K.fx * points[:, 0] / points[:, 2] + K.cx
    v = K.fy * points[:, 1] / points[:, 2] + K.cy
    inside = (u >= -0.5) & (u < K.width - 0.5) & (v >= -0.5) & (v < K.height - 0.5)
    columns = np.floor((u[inside] + 0.5) / cell).astype(np.int64)
    rows = np.floor((v[inside] + 0.5) / cell).astype(np.int64)
    cells = np.unique(rows * 10_000 + columns)
    return [[int(c % 10_000), int(c // 10_000)] for c in cells]


def record_cells(record: dict[str, Any]) -> list[list[int]]:
    """A kept cluster's squares of the camera view: as the camera saw it (``cells``, kept since the page
    labels clusters), else its floor-frame points projected from the observer frame's origin along +z, as
    server/render.py draws the camera view of a scene."""
    if isinstance(record.get("cells"), list):
        return record["cells"]
    return camera_cells(_decode(record["cloud"]["xyz"], np.float32, 3))


def record_view(kept: SceneClusters) -> list[int]:
    """``[width, height]`` (pixels) of the camera view the kept clusters' squares are in: the capture's own
    camera when it was known (a depth image's intrinsics), else Kinect v1's 640x480."""
    for record in kept.clusters:
        view = record.get("view")
        if isinstance(view, list) and len(view) == 2 and all(isinstance(v, int) and v > 0 for v in view):
            return view
    camera = _camera()
    return [int(camera.width), int(camera.height)]


def public_clusters(kept: SceneClusters, cells: bool = False) -> list[dict[str, Any]]:
    """``GET /scenes/{id}/clusters``: each cluster without its points (their number only) and its label;
    with ``cells``, the squares of the camera view it covers (:func:`camera_cells`)."""
    return [{"n": r["n"], "centre": r["centre"], "size": r["size"], "points": r["points"], "guess": r["guess"],
             "confidence": r["confidence"], "label": kept.labels.get(r["n"]),
             **({"cells": record_cells(r)} if cells else {})} for r in kept.clusters]


def perceive_kept(kept: SceneClusters, model: str | os.PathLike[str] | None, scene_id: str
                  ) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """A stored scene's kept clusters perceived again with ``model`` (a model file; None: the bundled one), as
    a cloud's clusters are (server/capture.py): the candidates of the model's stages
    (:func:`perception.capture.read_clusters`, from the kept points and colours), the knowledge base's choice
    (``choose``), no facing for categories without a front, the taught categories' words made known.
    Returns the scene (with ``rejected``) and the cluster records with the new model's guesses."""
    from qsn3d.perception.capture import ClusterCloud, load_model, read_clusters
    from qsn3d.server.capture import choose, non_oriented_categories, use_model_categories

    classifier = load_model(model)
    taught = use_model_categories(model)
    without_front = non_oriented_categories() | {name for name, words in taught.items() if not words["oriented"]}
    readings = read_clusters(classifier, [ClusterCloud(*cluster_cloud(record), record["centre"], record["size"],
                                                       record["points"]) for record in kept.clusters])
    choices = choose(readings, classifier.threshold, classifier)
    records: list[dict[str, Any]] = []
    objects: list[dict[str, Any]] = []
    rejected: list[dict[str, Any]] = []
    for record, reading, (category, confidence, reason) in zip(kept.clusters, readings, choices, strict=True):
        guess, best = reading.candidates[0] if reading.candidates else (None, 0.0)
        made: dict[str, Any] = {"object": None, "reason": None}
        if category is not None:
            made["object"] = f"object_{len(objects)}"
            objects.append({"id": made["object"], "category": category, "confidence": round(float(confidence), 4),
                            "centre": record["centre"], "size": record["size"],
                            "facing": None if category in without_front else record["facing"]})
        else:
            made["reason"] = str(reason or "unsure")
            rejected.append({"centre": record["centre"], "size": record["size"], "points": record["points"],
                             "reason": made["reason"]})
        records.append({**record, "guess": guess, "confidence": round(float(best), 4), **made})
    scene: dict[str, Any] = {"id": scene_id, "objects": objects}
    if rejected:
        scene["rejected"] = rejected
    return scene, records


# --- models ---------------------------------------------------------------------------------------------


def models_directory(location: str | os.PathLike[str]) -> Path:
    """Where the service keeps its trained models: ``<data dir>/models`` for a SQLite store; for a PostgreSQL
    store ``$QSN3D_MODELS``, else the default data directory's ``models``."""
    from qsn3d.server.store import default_data_dir, is_postgres_url

    if is_postgres_url(location):
        explicit = os.environ.get(MODELS_VARIABLE)
        return Path(explicit) if explicit else default_data_dir() / "models"
    return Path(location) / "models"


def _write_json(path: Path, value: Any) -> None:
    temporary = path.with_name(f".{path.name}.tmp")
    temporary.write_text(json.dumps(value), encoding="utf-8")
    os.replace(temporary, path)


# Which model's size ranges the knowledge base states (a process's, as janus's Prolog is): the key of the active
# model that Models.state_active_ranges stated last and the number of that statement
# (kb/api.py size_range_statements): the key holds while no other ranges were stated since (perceiving with
# another model states that model's).
_stated: tuple[tuple[Any, ...], int] | None = None
_stated_lock = threading.Lock()


def _file_stamp(path: str | Path) -> tuple[int, int, int] | None:
    """``(inode, size, modification ns)`` of a file, None when there is none: a file written again (as
    :func:`_write_json` does, a new file renamed over it) has another."""
    try:
        status = os.stat(path)
    except OSError:
        return None
    return status.st_ino, status.st_size, status.st_mtime_ns


class Models:
    """The models trained here, their status and the active one, in ``directory``."""

    def __init__(self, directory: str | os.PathLike[str]) -> None:
        self.directory = Path(directory)
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        # The active name as last read, and the active file's stamp then (_active_model_key).
        self._active_file = str(self.directory / ACTIVE_FILE)
        self._active_name: str | None = None
        self._active_stamp: tuple[int, int, int] | None = None

    def _status_path(self, name: str) -> Path:
        return self.directory / f"{name}.json"

    def path(self, name: str) -> Path | None:
        """The model file of ``name`` (None: the bundled model): KeyError when there is none, ValueError when
        it is not ready."""
        if name == BUNDLED:
            return None
        status = self.status(name)
        if status["status"] != "ready":
            raise ValueError(f"model {name!r} is not ready ({status['status']})")
        return self.directory / f"{name}.npz"

    def status(self, name: str) -> dict[str, Any]:
        if name == BUNDLED:
            from qsn3d.perception.capture import load_model

            model = load_model(None)
            return {"name": BUNDLED, "status": "ready", "progress": 1.0,
                    "accuracy": getattr(model, "cv_accuracy_", None),
                    "categories": [str(c) for c in model.classes_], "error": None}
        try:
            status = json.loads(self._status_path(name).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            raise KeyError(name) from None
        if status.get("status") == "training" and not self._training_somewhere():
            status = {**status, "status": "failed", "error": "the process that trained it stopped before it ended"}
        return status

    def _training_somewhere(self) -> bool:
        """Whether some process (this one or another worker) holds the training lock."""
        try:
            with open(self.directory / LOCK_FILE, "a") as lock:
                try:
                    fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except OSError:
                    return True
                fcntl.flock(lock, fcntl.LOCK_UN)
                return False
        except OSError:
            return False

    def all(self) -> list[dict[str, Any]]:
        names = sorted(p.stem for p in self.directory.glob("*.json") if p.name != ACTIVE_FILE) \
            if self.directory.is_dir() else []
        found = []
        for name in names:
            try:
                found.append(self.status(name))
            except KeyError:
                continue
        return [self.status(BUNDLED), *found]

    def active(self) -> str:
        try:
            name = json.loads((self.directory / ACTIVE_FILE).read_text(encoding="utf-8"))["name"]
        except (OSError, ValueError, KeyError, TypeError):
            return BUNDLED
        return str(name)

    def active_path(self) -> tuple[str, Path | None]:
        """The active model's name and file (None: the bundled one)."""
        name = self.active()
        if name == BUNDLED:
            return name, None
        path = self.directory / f"{name}.npz"
        return (name, path) if path.exists() else (BUNDLED, None)

    def restore_words(self) -> None:
        """At start-up: the knowledge base learns the words of the active model's taught categories (so that
        the scenes it perceived can be narrated after a restart); nothing to do for the bundled model."""
        name, path = self.active_path()
        if path is not None:
            from qsn3d.server.capture import use_model_categories

            use_model_categories(path)

    def _active_model_key(self) -> tuple[Any, ...]:
        """What names the active model's ranges: the active file (this directory's), its stamp, the active name
        (re-read only when that stamp changed: :func:`_file_stamp`) and the model file's stamp."""
        stamp = _file_stamp(self._active_file)
        if self._active_name is None or stamp != self._active_stamp:
            self._active_name, self._active_stamp = self.active(), stamp
        name = self._active_name
        model = None if name == BUNDLED else _file_stamp(self.directory / f"{name}.npz")
        return self._active_file, stamp, name, model

    def state_active_ranges(self) -> None:
        """The size ranges the active model's stages learnt become the knowledge base's ``category_size_range/4``
        and ``fallback_size_range/4`` facts (kb/plausibility.pl), as perceiving with it states them, so that a goal
        can query them (kb/sandbox.pl, knowledge_predicate/1) before anything was perceived, after the active model
        changed (here or in another worker) and after a scene was perceived with another model (which states
        that model's: :func:`kb.api.size_range_statements` changes); nothing is done when the same model's are
        stated already (two file stamps, about 10 us). The first call imports perception."""
        global _stated
        from qsn3d.kb import api

        key = self._active_model_key()
        with _stated_lock:
            if _stated == (key, api.size_range_statements()):
                return
        from qsn3d.server.capture import load_model, state_ranges

        statement = state_ranges(load_model(self.active_path()[1]))
        with _stated_lock:
            _stated = (key, statement)

    def activate(self, name: str) -> None:
        self.path(name)         # ready, or refused
        self.directory.mkdir(parents=True, exist_ok=True)
        _write_json(self.directory / ACTIVE_FILE, {"name": name})

    def start(self, name: str, with_bundled: bool, labelled: list[tuple[str, dict[str, Any], str]]
              ) -> dict[str, Any]:
        """Start training ``name`` from ``labelled`` (``(scene id, cluster record, label)``) in a background
        thread; the status it starts with.  Conflict (409) when the name
        is taken or another model is training, and (the request is well-formed, the labels are not enough)
        for no labelled cluster or fewer than two categories."""
        if name in RESERVED:
            raise Conflict(f"{name!r} is a reserved name")
        categories = {label for _, _, label in labelled}
        if not labelled:
            raise Conflict("no cluster of a stored scene is labelled yet: label some first "
                           "(POST /scenes/{id}/clusters/{n}/label)")
        if with_bundled:
            categories |= set(self.status(BUNDLED)["categories"])
        if len(categories) < 2:
            raise Conflict(f"views of at least 2 categories are needed to train (labelled: "
                           f"{', '.join(sorted(categories))}; with_bundled adds the bundled model's)")
        self.directory.mkdir(parents=True, exist_ok=True)
        with self._lock:
            if self._status_path(name).exists():
                raise Conflict(f"there is a model {name!r} already")
            lock = open(self.directory / LOCK_FILE, "w")    # noqa: SIM115 (held by the thread until it ends)
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                lock.close()
                raise Conflict("another model is training; try again when it is ready") from None
            status = {"name": name, "status": "training", "progress": 0.0, "accuracy": None,
                      "categories": sorted(categories), "error": None}
            _write_json(self._status_path(name), status)
            self._thread = threading.Thread(target=self._train, args=(name, with_bundled, labelled, lock),
                                            name=f"qsn3d-train-{name}", daemon=True)
            self._thread.start()
        return status

    def wait(self, timeout: float | None = None) -> None:
        """Wait for the training thread (tests, shutdown)."""
        thread = self._thread
        if thread is not None:
            thread.join(timeout)

    def _progress(self, name: str, **values: Any) -> None:
        status = json.loads(self._status_path(name).read_text(encoding="utf-8"))
        _write_json(self._status_path(name), {**status, **values})

    def _train(self, name: str, with_bundled: bool, labelled: list[tuple[str, dict[str, Any], str]],
               lock: Any) -> None:
        try:
            try:
                os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), 10)   # this thread only (Linux)
            except (OSError, AttributeError):
                pass
            started = time.perf_counter()
            model = train_labelled(labelled, self.directory / f"{name}.npz", with_bundled,
                                   lambda fraction: self._progress(name, progress=round(fraction, 3)))
            self._progress(name, status="ready", progress=1.0, accuracy=float(model.cv_accuracy_),
                           categories=[str(c) for c in model.classes_],
                           seconds=round(time.perf_counter() - started, 1))
        except Exception as error:  # noqa: BLE001 -- whatever it was, the model failed and says why
            (self.directory / f"{name}.npz").unlink(missing_ok=True)
            self._progress(name, status="failed", error=str(error) or type(error).__name__)
        finally:
            lock.close()


def train_labelled(labelled: list[tuple[str, dict[str, Any], str]], output: Path, with_bundled: bool,
                   progress: Any = None) -> Any:
    """Train a model from labelled kept clusters as ``qsn3d train DIR -o OUTPUT [--with-bundled]`` would from
    a directory of them: each written as ``DIR/<label>/<scene>-<n>.pcd`` (floor frame) and listed in
    ``DIR/clusters.json`` with the seat and back its geometry found and its camera's height."""
    from qsn3d.kb.api import category_table
    from qsn3d.perception.classifier import CategoryClassifier
    from qsn3d.perception.cloud_io import write_pcd
    from qsn3d.perception.training import CLUSTERS_FILE, bundled_grid, train_directory

    step = progress or (lambda _: None)
    with tempfile.TemporaryDirectory(prefix="qsn3d-teach-") as temporary:
        directory = Path(temporary)
        entries = []
        for number, (scene, record, label) in enumerate(labelled):
            (directory / label).mkdir(exist_ok=True)
            points, colours = cluster_cloud(record)
            file = f"{label}/{scene}-{record['n']}.pcd"
            write_pcd(directory / file, points.astype(np.float32), colours=colours)
            entries.append({"file": file, "camera_to_floor": np.eye(4).tolist(),
                            "camera_height": record["camera_height"], "seat": record["seat"],
                            "back": record["back"]})
            step(0.2 * (number + 1) / len(labelled))
        (directory / CLUSTERS_FILE).write_text(json.dumps(entries), encoding="utf-8")
        grids = dict(zip(("C_grid", "gamma_grid"), bundled_grid(), strict=True)) if with_bundled else {}
        model = CategoryClassifier(threshold=0.5, cv=5, **grids)
        step(0.25)
        return train_directory(directory, output, model, progress=False, with_bundled=with_bundled,
                               known_categories=set(category_table()), augment_to=AUGMENT_TO)


# --- what the routes (server/routes/teaching.py) ask for ---------------------------------------------------


class Teacher:
    """The teaching routes' work over a :class:`~qsn3d.server.service.SceneService`; ``not_found`` is the
    service's NotFound (404), given by the routes (the service imports this module)."""

    def __init__(self, service: Any, not_found: type[Exception] = LookupError) -> None:
        self.service = service
        self.not_found = not_found

    def _kept(self, identifier: str) -> SceneClusters:
        self.service.scene(identifier)      # NotFound for an unknown scene
        kept = self.service.store.clusters(identifier)
        if kept is None:
            raise self.not_found(f"scene {identifier[:40]!r} has no clusters (not perceived in a point cloud here)")
        return kept

    def clusters(self, identifier: str, cells: bool = False) -> dict[str, Any]:
        """``{"clusters", "view"?}``: the kept clusters and, with ``cells``, the ``{"width", "height"}`` of the
        camera view their squares are in."""
        kept = self._kept(identifier)
        view = dict(zip(("width", "height"), record_view(kept), strict=True))
        return {"clusters": public_clusters(kept, cells), **({"view": view} if cells else {})}

    def label(self, identifier: str, n: int, category: str | None) -> dict[str, Any]:
        from qsn3d.perception.training import valid_category_name
        if category is not None and not valid_category_name(category):
            raise ValueError(f"{category[:60]!r} is not a valid category name (letters and digits, words joined by "
                             f"- or _, a letter first, at most 40 characters)")
        kept = self._kept(identifier)
        if not any(record["n"] == n for record in kept.clusters) or not self.service.store.set_label(
                identifier, n, category):
            raise self.not_found(f"scene {identifier[:40]!r} has no cluster {n}")
        return {"n": n, "label": category}

    def train(self, name: str, with_bundled: bool) -> dict[str, Any]:
        self.service.follow_store()
        return self.service.models.start(name, with_bundled, self.service.store.labelled_clusters())

    def model(self, name: str) -> dict[str, Any]:
        try:
            return self.service.models.status(name)
        except KeyError:
            raise self.not_found(f"no model {name[:40]!r}") from None

    def models(self) -> dict[str, Any]:
        return {"active": self.service.models.active_path()[0], "models": self.service.models.all()}

    def activate(self, name: str) -> dict[str, Any]:
        try:
            self.service.models.activate(name)
        except KeyError:
            raise self.not_found(f"no model {name[:40]!r}") from None
        _, path = self.service.models.active_path()
        from qsn3d.server.capture import use_model_categories

        use_model_categories(path)      # the knowledge base knows its categories' words from now on
        return {"active": name}

    def perceive(self, identifier: str, model: str) -> Any:
        """Perceive a stored scene's kept clusters again with ``model`` and store the result as a new scene."""
        kept = self._kept(identifier)
        try:
            path = self.service.models.path(model)
        except KeyError:
            raise self.not_found(f"no model {model[:40]!r}") from None
        stored = self.service.scene(identifier)
        scene, records = perceive_kept(kept, path, identifier)
        base = stored.name or identifier
        scene["name"] = f"{base} ({model})"[:200]
        if stored.tags:
            scene["tags"] = stored.tags
        if stored.params:
            scene["params"] = stored.params
        return self.service.add_json(scene, SceneClusters(model, records))
