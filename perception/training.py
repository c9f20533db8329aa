"""Training mode (paper, section 4.1 and Fig. 4): labelled single-object views → features → SVM model.

A training directory holds one sub-directory per category, named by the category atom, each with
single-object views as PCD or PLY files::

    views/armChair/view_000.pcd
    views/stool/view_000.pcd
    ...

Each file's own normals are used when it has them (``normal_x normal_y normal_z`` in a PCD, ``nx ny nz``
in a PLY); otherwise they are estimated with the radius of the :class:`~perception.features.FeatureSettings`.
Views are in the observer floor frame of :mod:`perception.floor` (origin at the camera, which is the VFH
viewpoint; y down along the floor normal), as rendered by :func:`render_views` or as clusters cut out of
a capture by the pipeline: the classifier's shape descriptor needs to know which way is up.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

import numpy as np
from qsn3d.perception.classifier import CLUTTER, CategoryClassifier, format_confusion
from qsn3d.perception.cloud_io import read_cloud, write_pcd
from qsn3d.perception.ground_truth import TRAINING_SEED_LIMIT, match, random_layout
from qsn3d.perception.progress import ProgressBar

__all__ = [
    "DEFAULT_TRAINING_SEED",
    "DEFAULT_VIEWS_PER_CATEGORY",
    "default_model",
    "default_model_path",
    "load_training_directory",
    "render_views",
    "synthetic_training_set",
    "train_directory",
    "training_report",
]

VIEW_SUFFIXES = (".pcd", ".ply")
DEFAULT_VIEWS_PER_CATEGORY = 40
DEFAULT_TRAINING_SEED = 20180701  # the synthetic views of the bundled model; evaluation never uses it

REPOSITORY = Path(__file__).resolve().parent.parent
BUNDLED_MODEL = REPOSITORY / "models" / "qsn3d-synthetic.npz"
CACHED_MODEL = REPOSITORY / ".local" / "models" / "qsn3d-synthetic.npz"


class TrainingDataError(ValueError):
    """A training directory that cannot be used (missing, empty, unreadable views)."""


def _category_directories(directory: Path) -> list[Path]:
    if not directory.exists():
        raise TrainingDataError(f"{directory}: no such directory")
    if not directory.is_dir():
        raise TrainingDataError(f"{directory}: not a directory (expected DIR/<category>/*.pcd)")
    categories = sorted(p for p in directory.iterdir() if p.is_dir() and not p.name.startswith("."))
    if not categories:
        raise TrainingDataError(f"{directory}: no category sub-directories (expected DIR/<category>/*.pcd)")
    return categories


def load_training_directory(directory: str | os.PathLike[str], model: CategoryClassifier | None = None,
                            progress: bool = True) -> tuple[np.ndarray, np.ndarray, list[Path]]:
    """``(descriptors (n, DESCRIPTOR_LENGTH), labels (n,), files)`` of every view in ``directory/<category>/``,
    computed as ``model`` (its voxel and feature settings) computes them."""
    model = model or CategoryClassifier()
    directory = Path(directory)
    files: list[tuple[str, Path]] = []
    for category_directory in _category_directories(directory):
        views = sorted(p for p in category_directory.iterdir() if p.suffix.lower() in VIEW_SUFFIXES)
        files += [(category_directory.name, view) for view in views]
    if not files:
        raise TrainingDataError(f"{directory}: no .pcd or .ply views in its category directories")
    bar = ProgressBar(len(files), "features", enabled=progress and len(files) > 20)
    vectors, labels = [], []
    for category, path in files:
        cloud = read_cloud(path)
        try:
            vector = model.cluster_descriptor(cloud.points, cloud.normals, cloud.colours)
        except ValueError as error:
            raise TrainingDataError(f"{path}: cannot compute features ({error})") from None
        vectors.append(vector)
        labels.append(category)
        bar.step()
    return np.vstack(vectors), np.asarray(labels), [path for _, path in files]


def train_directory(directory: str | os.PathLike[str], output: str | os.PathLike[str] | None = None,
                    model: CategoryClassifier | None = None, progress: bool = True) -> CategoryClassifier:
    """Fit ``model`` (default: :class:`CategoryClassifier` defaults) on a training directory, save it to
    ``output``."""
    model = model or CategoryClassifier()
    features_matrix, labels, _ = load_training_directory(directory, model, progress)
    counts = np.unique(labels, return_counts=True)[1]
    if len(counts) < 2:
        raise TrainingDataError(f"{directory}: views of at least 2 categories are needed")
    if counts.min() < 2:
        raise TrainingDataError(f"{directory}: every category needs at least 2 views")
    model.fit(features_matrix, labels)
    if output is not None:
        model.save(output)
    return model


def training_report(model: CategoryClassifier) -> str:
    """Cross-validated accuracy, the chosen C and gamma and the confusion matrix, as text."""
    summary = model.describe()
    views = ", ".join(f"{name} {count}" for name, count in summary["views"].items())
    which = "geometry and colour" if model.uses_colour else "geometry only (the views have no colour)"
    lines = [f"views: {sum(summary['views'].values())} ({views})",
             f"SVC over {which}: grid search C = {model.C_:g}, gamma = {model.gamma_:g} ({model.cv}-fold "
             f"stratified), cross-validated accuracy {100 * model.cv_accuracy_:.1f} %"]
    if model.uses_colour:
        lines.append(f"SVC over geometry only (for clouds without colour): C = {model.geometry_C_:g}, "
                     f"gamma = {model.geometry_gamma_:g}, cross-validated accuracy "
                     f"{100 * model.geometry_cv_accuracy_:.1f} %")
    lines += ["confusion matrix (cross-validated; rows: truth, columns: prediction):",
             format_confusion(model.cv_confusion_, list(model.classes_))]
    return "\n".join(lines)


# --- synthetic training views ----------------------------------------------------------------------------


def _category_seed(seed: int, index: int) -> int:
    return int(seed) * 1009 + 7919 * (index + 1)


def render_views(directory: str | os.PathLike[str], per_category: int = DEFAULT_VIEWS_PER_CATEGORY,
                 seed: int = DEFAULT_TRAINING_SEED, categories: Sequence[str] | None = None,
                 progress: bool = True) -> dict[str, int]:
    """Render labelled single-object views into ``directory/<category>/view_XXX.pcd`` (binary PCD in the
    observer floor frame, points and colours: :func:`train_directory` estimates their normals as for a
    capture)."""
    from qsn3d.perception import synth

    if per_category < 1:
        raise ValueError("--per-category must be at least 1")
    categories = list(categories or synth.CATEGORIES)
    directory = Path(directory)
    bar = ProgressBar(per_category * len(categories), "render", enabled=progress)
    written = {}
    for index, category in enumerate(categories):
        target = directory / category
        target.mkdir(parents=True, exist_ok=True)
        for number, (view, colours) in enumerate(_views(category, per_category, _category_seed(seed, index),
                                                        bar.step)):
            write_pcd(target / f"view_{number:03d}.pcd", view, colours=colours)
        written[category] = per_category
    return written


def _views(category: str, count: int, seed: int, step: Callable[[], None],
           ) -> Iterable[tuple[np.ndarray, np.ndarray | None]]:
    """Rendered views one at a time, ``(floor-frame points, colours)`` (each ``render_training_views`` call
    renders one view, its own seed)."""
    from qsn3d.perception import synth

    rng = np.random.default_rng(seed)
    for _ in range(count):
        (view,) = synth.render_training_views(category, 1, int(rng.integers(2**31)))
        step()
        # Camera frame -> observer floor frame (same origin, so the VFH viewpoint stays the origin).
        yield view.points @ view.camera.camera_to_floor[:3, :3].T, view.colours


def render_scene_views(directory: str | os.PathLike[str], scenes: int, seed: int = DEFAULT_TRAINING_SEED,
                       clutter: bool = True, progress: bool = True) -> dict[str, int]:
    """Labelled clusters as live mode sees them (Fig. 4 recorded in scenes): render random rooms of 2-5
    objects, segment them with :func:`perception.pipeline.segment`, match each cluster to the ground truth
    and write its floor-frame points (and colours) to ``directory/<category>/scene_SEED_XXXX_K.pcd``. Training
    on these as well
    as on single-object views teaches the classifier what segmentation does (floor cut, occlusion by
    neighbours, fragments). With ``clutter``, clusters that match no object are written to
    ``directory/clutter/``: the classifier learns a background class whose clusters describe rejects like
    unsure ones. Instances use seeds below 2**31, poses a generator of their own: evaluation
    never sees them."""
    from qsn3d.perception import synth
    from qsn3d.perception.floor import NoFloorError
    from qsn3d.perception.pipeline import segment

    if scenes < 1:
        raise ValueError("--scenes must be at least 1")
    rng = np.random.default_rng([seed, 0x7EA1])
    directory = Path(directory)
    bar = ProgressBar(scenes, "scenes", enabled=progress)
    written: dict[str, int] = {}
    for index in range(scenes):
        layout = random_layout(rng, instance_seeds=(0, TRAINING_SEED_LIMIT))
        rendered = synth.render_scene(layout, int(rng.integers(TRAINING_SEED_LIMIT)))
        truth = rendered.objects
        try:
            segmentation = segment(rendered.points, seed=index, colours=rendered.colours)
        except NoFloorError:
            bar.step()
            continue
        clusters = [{"centre": list(c.geometry.centre)} for c in segmentation.clusters]
        pairs = match(truth, clusters, 0.4)
        matched = {c for _, c in pairs}
        categories = {c: truth[t]["category"] for t, c in pairs}
        for c, cluster in enumerate(segmentation.clusters):
            # A cluster that is no object (a wall remnant, a fragment far from any centre) is clutter.
            category = categories.get(c, CLUTTER if clutter and c not in matched else None)
            if category is None:
                continue
            target = directory / category
            target.mkdir(parents=True, exist_ok=True)
            write_pcd(target / f"scene_{seed}_{index:04d}_{c}.pcd", cluster.points, colours=cluster.colours)
            written[category] = written.get(category, 0) + 1
        bar.step()
    return written


def synthetic_training_set(per_category: int = DEFAULT_VIEWS_PER_CATEGORY, seed: int = DEFAULT_TRAINING_SEED,
                           model: CategoryClassifier | None = None, progress: bool = False,
                           categories: Sequence[str] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Features and labels of rendered views, without writing files (the same views as :func:`render_views`
    up to the float32 rounding of a PCD file)."""
    from qsn3d.perception import synth

    model = model or CategoryClassifier()
    categories = list(categories or synth.CATEGORIES)
    bar = ProgressBar(per_category * len(categories), "render", enabled=progress)
    vectors, labels = [], []
    for index, category in enumerate(categories):
        for points, colours in _views(category, per_category, _category_seed(seed, index), bar.step):
            vectors.append(model.cluster_descriptor(points.astype(np.float32).astype(np.float64), colours=colours))
            labels.append(category)
    return np.vstack(vectors), np.asarray(labels)


def default_model_path() -> Path:
    """The bundled model when it is there, else the one cached under ``.local/`` (which may not exist yet)."""
    return BUNDLED_MODEL if BUNDLED_MODEL.exists() else CACHED_MODEL


def default_model(threshold: float | None = None, progress: bool = True) -> CategoryClassifier:
    """The bundled model (``models/``); without it, one trained once on synthetic views with a fixed seed
    and cached under ``.local/models/`` (about a minute on two cores)."""
    path = default_model_path()
    if not path.exists():
        if progress:
            print(f"qsn3d: no bundled model; training one on synthetic views into {path} (once)", file=sys.stderr)
        features_matrix, labels = synthetic_training_set(progress=progress)
        model = CategoryClassifier().fit(features_matrix, labels)
        path.parent.mkdir(parents=True, exist_ok=True)
        temporary = path.with_suffix(".tmp")
        model.save(temporary)
        os.replace(temporary, path)
    return CategoryClassifier.load(path, threshold=threshold)
