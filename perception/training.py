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

Teaching it the user's room (issue 16)
--------------------------------------
``qsn3d segment CAPTURE... -o DIR`` cuts captures into clusters, ``DIR/unlabelled/<capture>-<n>.pcd`` in the
capture's own frame, and lists them in ``DIR/clusters.json`` with the capture's camera -> floor transform.
The user moves each file into ``DIR/<category>/`` (``DIR/clutter/`` is the background class: what is no
furniture); ``unlabelled/`` is ignored. A view listed in ``DIR/clusters.json`` (by its file name) is put back
in the floor frame with its capture's transform; any other view is taken to be in the floor frame already.

A category the user names gets words and knowledge, written into the model file
(``CategoryClassifier.category_info``, one dict per category) for the knowledge base to take from there:

- ``DIR/categories.json`` (optional): ``{"dining-chair": {"parent": "chair", "noun": "dining chair",
  "plural": "dining chairs", "article": "a", "oriented": true}}``, every key optional;
- without it, the noun comes from the name (``dining-chair`` -> "dining chair", ``sideTable`` -> "side
  table"), the plural by the usual English rules on the head noun ("chests of drawers"), the article by
  the first sound ("an armoire", "a unit"), the parent is none, and ``oriented`` is decided from the views:
  true when the geometry stage (:mod:`perception.geometry`) found a seat or a back in at least half of them
  (a front: a view from behind hides the seat, one from the side shows the back edge-on, so one view seldom
  has both; of the NYU dining room's labelled clusters, f1 and f3, a seat and a back were found together in
  2 of 4 dining chairs' views and in neither of the armchair's, one of them in 3 of 4 and 1 of 2).

A category taught from fewer than :data:`FEW_VIEWS` views gets wider size ranges than the classifier learns
from them (:func:`few_view_ranges`): a few clusters of real captures are seldom a piece's whole extent, so
another frame's cluster of it may be taller, and seen from another side, deeper.

``train_directory(..., with_bundled=True)`` adds the bundled model's stored training descriptors and
labels to the user's views, so that a user who teaches only dining chairs keeps the other categories.
"""

from __future__ import annotations

import json
import os
import re
import sys
from collections.abc import Callable, Collection, Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from qsn3d.perception.classifier import CLUTTER, CategoryClassifier, format_confusion
from qsn3d.perception.cloud_io import read_cloud, write_pcd
from qsn3d.perception.features import FEATURE_LENGTH
from qsn3d.perception.ground_truth import TRAINING_SEED_LIMIT, match, random_layout
from qsn3d.perception.progress import ProgressBar

__all__ = [
    "CATEGORIES_FILE",
    "CLUSTERS_FILE",
    "DEFAULT_TRAINING_SEED",
    "FEW_VIEWS",
    "FEW_VIEW_HEIGHT_MARGIN",
    "FEW_VIEW_WIDTH_MARGIN",
    "UNLABELLED",
    "DEFAULT_VIEWS_PER_CATEGORY",
    "default_model",
    "bundled_grid",
    "default_model_path",
    "derived_words",
    "few_view_ranges",
    "perturbed_view",
    "load_training_directory",
    "read_categories_file",
    "render_views",
    "synthetic_training_set",
    "train_directory",
    "training_report",
    "valid_category_name",
]

VIEW_SUFFIXES = (".pcd", ".ply")
DEFAULT_VIEWS_PER_CATEGORY = 40
DEFAULT_TRAINING_SEED = 20180701  # the synthetic views of the bundled model; evaluation never uses it

REPOSITORY = Path(__file__).resolve().parent.parent
BUNDLED_MODEL = REPOSITORY / "models" / "qsn3d-synthetic.npz"
CACHED_MODEL = REPOSITORY / ".local" / "models" / "qsn3d-synthetic.npz"


class TrainingDataError(ValueError):
    """A training directory that cannot be used (missing, empty, unreadable views, bad categories.json)."""


UNLABELLED = "unlabelled"  # DIR/unlabelled/: what `qsn3d segment` wrote and the user has not labelled yet
CLUSTERS_FILE = "clusters.json"  # DIR/clusters.json: the clusters `qsn3d segment` wrote, with their frames
CATEGORIES_FILE = "categories.json"  # DIR/categories.json: the words and knowledge of the user's categories
FEW_VIEWS = 10  # the report warns about categories with fewer views
# A category taught from fewer than FEW_VIEWS views of the user's captures: the high ends of its size ranges
# (few_view_ranges). Chosen on the NYU dining room's f1 and f3 alone, each frame's labelled clusters against
# the other's: a piece's cluster in one frame was up to 1.33 times as tall as in the other (the chest, the
# sideboard: cut by the frame's edge or hidden in one), and its larger horizontal extent up to 1.4 times
# (the armchair: seen from behind in one, from three quarters in the other); the other frame's depth was up
# to 1.26 times the first's larger extent (a view from the side shows the width as depth).
FEW_VIEW_HEIGHT_MARGIN = 0.35
FEW_VIEW_WIDTH_MARGIN = 0.5
# A category name: letters and digits, words joined by single hyphens or underscores, a letter first
# (``dining-chair``, ``sideTable``, ``chest_of_drawers``); it becomes a Prolog atom and a directory name.
CATEGORY_NAME = re.compile(r"[A-Za-z][A-Za-z0-9]*(?:[-_][A-Za-z0-9]+)*")
MAX_CATEGORY_NAME = 40
WORD_KEYS = {"parent": (str, type(None)), "noun": str, "plural": str, "article": str, "oriented": bool}
NOUN_WORDS = re.compile(r"[a-z][a-z0-9'-]*(?: [a-z][a-z0-9'-]*)*")


def valid_category_name(name: str) -> bool:
    """Whether ``name`` can name a category (see :data:`CATEGORY_NAME`)."""
    return len(name) <= MAX_CATEGORY_NAME and CATEGORY_NAME.fullmatch(name) is not None


def _category_directories(directory: Path) -> list[Path]:
    if not directory.exists():
        raise TrainingDataError(f"{directory}: no such directory")
    if not directory.is_dir():
        raise TrainingDataError(f"{directory}: not a directory (expected DIR/<category>/*.pcd)")
    categories = sorted(p for p in directory.iterdir()
                        if p.is_dir() and not p.name.startswith(".") and p.name != UNLABELLED)
    if not categories:
        raise TrainingDataError(f"{directory}: no category sub-directories (expected DIR/<category>/*.pcd)")
    for category in categories:
        if not valid_category_name(category.name):
            raise TrainingDataError(f"{category}: {category.name!r} is not a valid category name (letters and "
                                    f"digits, words joined by - or _, a letter first, at most "
                                    f"{MAX_CATEGORY_NAME} characters)")
    return categories


def _cluster_frames(directory: Path) -> dict[str, dict[str, Any]]:
    """File name -> its clusters.json entry (with ``camera_to_floor`` and ``camera_height``)."""
    path = directory / CLUSTERS_FILE
    if not path.exists():
        return {}
    try:
        entries = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise TrainingDataError(f"{path}: not a clusters.json written by qsn3d segment ({error})") from None
    frames = {}
    for entry in entries if isinstance(entries, list) else [None]:
        try:
            transform = np.asarray(entry["camera_to_floor"], dtype=np.float64)
            if transform.shape != (4, 4) or not np.isfinite(transform).all():
                raise ValueError("camera_to_floor is not a 4x4 matrix")
            frames[Path(str(entry["file"])).name] = {**entry, "camera_to_floor": transform}
        except (KeyError, TypeError, ValueError) as error:
            raise TrainingDataError(f"{path}: not a clusters.json written by qsn3d segment ({error})") from None
    return frames


def load_training_directory(directory: str | os.PathLike[str], model: CategoryClassifier | None = None,
                            progress: bool = True) -> tuple[np.ndarray, np.ndarray, list[Path]]:
    """``(descriptors (n, DESCRIPTOR_LENGTH), labels (n,), files)`` of every view in ``directory/<category>/``
    (not ``unlabelled/``), computed as ``model`` (its voxel and feature settings) computes them."""
    features_matrix, labels, files, _ = _load_views(Path(directory), model or CategoryClassifier(), progress)
    return features_matrix, labels, files


def _load_views(directory: Path, model: CategoryClassifier, progress: bool, augment_to: int = 0, seed: int = 0,
                ) -> tuple[np.ndarray, np.ndarray, list[Path], list[bool]]:
    """:func:`load_training_directory` and, per view, whether it shows a front, a seat or a back (what
    :func:`derived_words` decides ``oriented`` from). With ``augment_to``, a category with fewer views is
    brought to about that many rows by perturbed copies of its views (:func:`perturbed_view`, seeded by
    ``seed``), appended after the views themselves (the files and seat-and-back lists cover only those)."""
    from qsn3d.perception.floor import to_frame

    files: list[tuple[str, Path]] = []
    for category_directory in _category_directories(directory):
        views = sorted(p for p in category_directory.iterdir() if p.suffix.lower() in VIEW_SUFFIXES)
        files += [(category_directory.name, view) for view in views]
    if not files:
        raise TrainingDataError(f"{directory}: no .pcd or .ply views in its category directories")
    frames = _cluster_frames(directory)
    counts: dict[str, int] = {}
    for category, _ in files:
        counts[category] = counts.get(category, 0) + 1
    copies = {category: -(-max(0, augment_to - count) // count) for category, count in counts.items()}
    bar = ProgressBar(len(files) + sum(copies[c] for c, _ in files), "features",
                      enabled=progress and len(files) > 20)
    vectors, labels, oriented = [], [], []
    extra_vectors, extra_labels = [], []
    for number, (category, path) in enumerate(files):
        cloud = read_cloud(path)
        points, normals = cloud.points, cloud.normals
        frame = frames.get(path.name)
        if frame is not None:  # a cluster of `qsn3d segment`, in its capture's frame
            transform = frame["camera_to_floor"]
            points = to_frame(transform, points)
            normals = None if normals is None else normals @ transform[:3, :3].T
        try:
            vector = model.cluster_descriptor(points, normals, cloud.colours)
        except ValueError as error:
            raise TrainingDataError(f"{path}: cannot compute features ({error})") from None
        vectors.append(vector)
        labels.append(category)
        oriented.append(_shows_a_front(points, frame))
        bar.step()
        if copies[category]:
            floor = float(frame["camera_height"]) if frame is not None and "camera_height" in frame else None
            rng = np.random.default_rng([seed, number])
            for _ in range(copies[category]):
                moved, colours = perturbed_view(points, cloud.colours, rng, floor)
                try:
                    extra_vectors.append(model.cluster_descriptor(moved, None, colours))
                    extra_labels.append(category)
                except ValueError:  # too few points left: the copy is skipped
                    pass
                bar.step()
    return (np.vstack(vectors + extra_vectors), np.asarray(labels + extra_labels), [path for _, path in files],
            oriented)


def perturbed_view(points: np.ndarray, colours: np.ndarray | None, rng: np.random.Generator,
                   floor: float | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """A perturbed copy of a floor-frame view, as another view of a like object might be: a random 60-95 %
    of its points, turned about the vertical through its centre by up to 15 degrees, scaled by up to 8 % on
    the floor and in height (about the floor, ``floor`` = its y, default the view's lowest point), and
    jittered by 3 mm."""
    points = np.asarray(points, dtype=np.float64)
    finite = np.isfinite(points).all(axis=1)
    points = points[finite]
    colours = None if colours is None else np.asarray(colours)[finite]
    keep = rng.random(len(points)) < rng.uniform(0.6, 0.95)
    points = points[keep]
    colours = None if colours is None else colours[keep]
    if len(points) == 0:
        return points.reshape(0, 3), colours
    floor = float(points[:, 1].max()) if floor is None else floor
    centre = points.mean(axis=0)
    angle = np.radians(rng.uniform(-15.0, 15.0))
    cos, sin = np.cos(angle), np.sin(angle)
    x, z = points[:, 0] - centre[0], points[:, 2] - centre[2]
    across, height = rng.uniform(0.92, 1.08), rng.uniform(0.92, 1.08)
    moved = np.stack([centre[0] + across * (cos * x - sin * z),
                      floor - height * (floor - points[:, 1]),
                      centre[2] + across * (sin * x + cos * z)], axis=1)
    return moved + rng.normal(0.0, 0.003, moved.shape), colours


def _shows_a_front(points: np.ndarray, frame: dict[str, Any] | None) -> bool:
    """Whether the geometry stage finds a seat or a back in a floor-frame view: as `qsn3d segment` found
    them, or (a view of another origin) on its points, the floor taken at its lowest point."""
    if frame is not None and isinstance(frame.get("seat"), bool) and isinstance(frame.get("back"), bool):
        return bool(frame["seat"] or frame["back"])
    from qsn3d.perception.geometry import object_geometry

    points = points[np.isfinite(points).all(axis=1)]
    if len(points) < 10:
        return False
    geometry = object_geometry(points, float(np.percentile(points[:, 1], 99.5)))
    return geometry.seat is not None or geometry.back is not None


# --- the words of the user's categories --------------------------------------------------------------------


def read_categories_file(directory: str | os.PathLike[str]) -> dict[str, dict[str, Any]]:
    """The entries of ``directory/categories.json`` ({} when there is none), checked: every name a valid
    category name, every entry an object of ``parent`` (a category name; null or "none": no parent),
    ``noun`` and ``plural`` (lower-case words), ``article`` ("a" or "an") and ``oriented`` (a boolean), each
    optional (null as if it were missing)."""
    path = Path(directory) / CATEGORIES_FILE
    if not path.exists():
        return {}
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise TrainingDataError(f"{path}: not UTF-8 text") from None
    except json.JSONDecodeError as error:
        raise TrainingDataError(f"{path}: invalid JSON ({error.msg} at line {error.lineno})") from None
    if not isinstance(document, dict):
        raise TrainingDataError(f'{path}: expected an object {{"<category>": {{"parent", "noun", "plural", '
                                f'"article", "oriented"}}}}')
    checked: dict[str, dict[str, Any]] = {}
    for name, entry in document.items():
        if not valid_category_name(name):
            raise TrainingDataError(f"{path}: {name!r} is not a valid category name")
        if not isinstance(entry, dict):
            raise TrainingDataError(f"{path}: {name}: expected an object of parent, noun, plural, article, oriented")
        for key, value in entry.items():
            if key not in WORD_KEYS:
                raise TrainingDataError(f"{path}: {name}: unknown key {key!r} (known: {', '.join(WORD_KEYS)})")
            if value is not None and (not isinstance(value, WORD_KEYS[key])
                                      or (key != "oriented" and isinstance(value, bool))):
                raise TrainingDataError(f"{path}: {name}.{key}: wrong type {type(value).__name__}")
        # null, like a missing key, leaves the value to be derived; "parent": "none" is no parent
        entry = {key: value for key, value in entry.items() if value is not None
                 and not (key == "parent" and value == "none")}
        if entry.get("parent") is not None and not valid_category_name(entry["parent"]):
            raise TrainingDataError(f"{path}: {name}.parent: {entry['parent']!r} is not a valid category name")
        if entry.get("parent") == name:
            raise TrainingDataError(f"{path}: {name}.parent: a category is not its own parent")
        for key in ("noun", "plural"):
            if key in entry and (len(entry[key]) > 60 or not NOUN_WORDS.fullmatch(entry[key])):
                raise TrainingDataError(f"{path}: {name}.{key}: {entry[key]!r} is not lower-case words "
                                        f"separated by single spaces")
        if "article" in entry and entry["article"] not in ("a", "an"):
            raise TrainingDataError(f"{path}: {name}.article: {entry['article']!r} is not 'a' or 'an'")
        checked[name] = dict(entry)
    return checked


def noun_of(name: str) -> str:
    """The noun phrase of a category name: hyphens, underscores and camelCase become spaces, lower case
    (``dining-chair`` -> "dining chair", ``sideTable`` -> "side table")."""
    spaced = re.sub(r"(?<=[a-z0-9])(?=[A-Z])", " ", name)
    return " ".join(word for word in re.split(r"[-_ ]+", spaced.lower()) if word)


def plural_of(noun: str) -> str:
    """The plural of a noun phrase: its head (the last word, or the word before "of") by the usual rules."""
    words = noun.split()
    head = words.index("of") - 1 if "of" in words[1:] else len(words) - 1
    word = words[head]
    if re.search(r"(s|x|z|ch|sh)$", word):
        word += "es"
    elif re.search(r"(lf|[^f]fe)$", word):  # shelf, knife
        word = re.sub(r"fe?$", "ves", word)
    elif re.search(r"[^aeiou]y$", word):
        word = word[:-1] + "ies"
    else:
        word += "s"
    return " ".join([*words[:head], word, *words[head + 1:]])


_AN_EXCEPTIONS = ("hour", "honest", "honour", "honor", "heir")
_A_EXCEPTIONS = ("uni", "use", "usu", "uten", "eu", "one", "once", "ewe")


def article_of(noun: str) -> str:
    """"a" or "an" by the first sound of ``noun`` (spelling rules with the usual exceptions: "an hour",
    "a unit", "a one-seater")."""
    word = noun.split()[0] if noun.split() else noun
    if word.startswith(_AN_EXCEPTIONS):
        return "an"
    if word.startswith(_A_EXCEPTIONS):
        return "a"
    return "an" if word[:1] in "aeiou" else "a"


def derived_words(name: str, given: dict[str, Any] | None = None, fronts: Sequence[bool] = ()) -> dict[str, Any]:
    """The words and knowledge of a category the user named: ``given`` (its categories.json entry) where it
    says, otherwise derived: noun from the name, plural and article from the noun, no parent, oriented
    when a front (a seat or a back) was found in at least half of its views ``fronts``. (Oriented only lets
    an object of it have a facing: the geometry stage gives one only where it finds a back.)"""
    given = given or {}
    noun = given.get("noun") or noun_of(name)
    oriented = given.get("oriented")
    if oriented is None:
        oriented = bool(fronts) and 2 * sum(bool(v) for v in fronts) >= len(fronts)
    return {"parent": given.get("parent"), "noun": noun, "plural": given.get("plural") or plural_of(noun),
            "article": given.get("article") or article_of(noun), "oriented": bool(oriented)}


# --- training --------------------------------------------------------------------------------------------


def bundled_training_set(model: CategoryClassifier, path: str | os.PathLike[str] | None = None,
                         ) -> tuple[np.ndarray, np.ndarray]:
    """The bundled model's stored training descriptors and labels (see :mod:`perception.classifier`), checked
    to be computed as ``model`` computes descriptors."""
    bundled = _bundled(path)
    if bundled.settings != model.settings or (bundled.voxel or None) != (model.voxel or None):
        raise TrainingDataError("the bundled model's views were described with other feature settings or "
                                "voxel than this model's: they cannot be trained on together")
    return bundled.training_features_, np.asarray(bundled.training_labels_, dtype=str)


def bundled_grid(path: str | os.PathLike[str] | None = None) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """``(C grid, gamma grid)`` for training with the bundled model's views: its chosen C and a tenth of
    it, its chosen gamma. Its hundreds of views per category weigh most in the search, and the full grid
    (12 points) takes several times as long on two cores."""
    bundled = _bundled(path)
    return (bundled.C_ / 10.0, bundled.C_), (bundled.gamma_,)


def _bundled(path: str | os.PathLike[str] | None) -> CategoryClassifier:
    """The model at ``path``, else the bundled one (trained once and cached when it is not there)."""
    return CategoryClassifier.load(path) if path is not None else default_model(progress=False)


def train_directory(directory: str | os.PathLike[str], output: str | os.PathLike[str] | None = None,
                    model: CategoryClassifier | None = None, progress: bool = True, *,
                    with_bundled: bool = False, known_categories: Collection[str] | None = None,
                    augment_to: int = 0) -> CategoryClassifier:
    """Fit ``model`` (default: :class:`CategoryClassifier` defaults) on a training directory, save it to
    ``output`` (atomically: a temporary file beside it, then renamed).

    With ``with_bundled`` the bundled model's stored views are added to the directory's. The words and
    knowledge of the directory's categories (not ``clutter``; :func:`derived_words`, from
    ``categories.json`` and the views) go into the model's ``category_info``. ``known_categories`` (the
    knowledge base's, given by the application layer) are the parents a category may name besides the
    directory's own; None: any parent. ``augment_to``: a category of the directory with fewer views is
    brought to about that many by perturbed copies of them (:func:`perturbed_view`), so that a few real
    views weigh against the bundled model's hundreds (the cross-validated accuracy of such a category is
    then optimistic: copies of one view fall in different folds). ``model.training_sources_`` is set to
    the number of views per category that came from the directory, ``model.training_copies_`` to the
    number of perturbed copies."""
    model = model or CategoryClassifier()
    directory = Path(directory)
    given = read_categories_file(directory)  # a bad categories.json fails before any feature is computed
    features_matrix, labels, files, fronts = _load_views(directory, model, progress, augment_to,
                                                                model.random_state)
    own = dict(zip(*np.unique(labels[:len(files)], return_counts=True), strict=True))
    taught = sorted(str(name) for name in own if name != CLUTTER)
    for name, entry in given.items():
        parent = entry.get("parent")
        if parent is not None and known_categories is not None and parent not in known_categories \
                and parent not in own and parent not in given:
            raise TrainingDataError(f"{directory / CATEGORIES_FILE}: {name}.parent: {parent!r} is no category the "
                                    f"knowledge base knows, nor one of this directory's")
    if with_bundled:
        bundled_features, bundled_labels = bundled_training_set(model)
        features_matrix = np.vstack([features_matrix, bundled_features])
        labels = np.concatenate([labels, bundled_labels])
    counts = dict(zip(*np.unique(labels, return_counts=True), strict=True))
    if len(counts) < 2:
        raise TrainingDataError(f"{directory}: views of at least 2 categories are needed (found only "
                                f"{', '.join(map(str, counts))}; --with-bundled adds the bundled model's)")
    few = sorted(str(name) for name, count in counts.items() if count < 2)
    if few:
        raise TrainingDataError(f"{directory}: every category needs at least 2 views ({', '.join(few)} has 1)")
    model.fit(features_matrix, labels)
    # Trained with the bundled model's views, it carries the bundled model's fallback stage (the furniture of
    # ordinary rooms, perception/classifier.py); without them, none.
    model.with_fallback(_bundled(None).fallback if with_bundled else None)
    info = dict(getattr(model, "category_info", None) or {})
    shapes = features_matrix[:len(files), FEATURE_LENGTH:FEATURE_LENGTH + 3]
    for name in taught:
        votes = [bool(v) for v, label in zip(fronts, labels, strict=False) if label == name]
        info[name] = {**info.get(name, {}), **derived_words(name, given.get(name), votes)}
        if own[name] < FEW_VIEWS and "size" in info[name]:
            info[name]["size"] = few_view_ranges(shapes[labels[:len(files)] == name], info[name]["size"],
                                                 model.size_settings.absolute_margin)
    # A category of categories.json with no views of its own is a parent only ("seat" of "bench-seat"): its
    # words go with the model too, unless the knowledge base has it already.
    parents = {entry.get("parent") for name, entry in given.items() if name in taught}
    for name in sorted(parents & given.keys() - set(taught) - set(known_categories or ())):
        info[name] = {**info.get(name, {}), **derived_words(name, given[name])}
    model.category_info = info
    model.training_sources_ = {str(name): int(count) for name, count in own.items()}
    copies = dict(zip(*np.unique(labels[len(files):len(labels) - (len(bundled_labels) if with_bundled else 0)],
                                 return_counts=True), strict=True))
    model.training_copies_ = {str(name): int(count) for name, count in copies.items()}
    if output is not None:
        output = Path(output)
        temporary = output.with_name(f".{output.name}.tmp")
        try:
            model.save(temporary)
            os.replace(temporary, output)
        finally:
            temporary.unlink(missing_ok=True)
    return model


def few_view_ranges(shapes: np.ndarray, learnt: dict[str, list[float]] | None,
                    absolute_margin: float = 0.03) -> dict[str, list[float]]:
    """The size ranges of a category taught from a few views of real captures (``shapes``: their (n, 3)
    height, width and depth, the shape descriptor's), as the knowledge base reads them (``kb/plausibility.pl``):
    ``learnt`` (the classifier's, :func:`perception.classifier.size_ranges`, from the views and their
    perturbed copies) with its high ends raised to what the views allow of another view of the same piece.

    A few real views are seldom its whole extent: a piece cut by the frame's edge, hidden in part by a nearer
    one, seen from another side in the next frame. So the height may reach :data:`FEW_VIEW_HEIGHT_MARGIN`
    more than the tallest view's, and both horizontal extents (width, the larger, and depth) the largest
    view width and :data:`FEW_VIEW_WIDTH_MARGIN` more (seen from the side, a sideboard's length is its
    depth); ``top`` follows ``height``. The low ends stay the classifier's (already halved for occlusion)."""
    shapes = np.asarray(shapes, dtype=np.float64).reshape(-1, 3)
    shapes = shapes[np.isfinite(shapes).all(axis=1)]
    out = {key: list(value) for key, value in (learnt or {}).items()}
    if not len(shapes):
        return out
    height = float(shapes[:, 0].max()) * (1.0 + FEW_VIEW_HEIGHT_MARGIN) + absolute_margin
    across = float(shapes[:, 1:3].max()) * (1.0 + FEW_VIEW_WIDTH_MARGIN) + absolute_margin
    for measure, high in (("height", height), ("top", height), ("width", across), ("depth", across)):
        low, old = out.get(measure, [0.0, 0.0])
        out[measure] = [round(float(low), 3), round(max(float(old), high), 3)]
    return out


def training_report(model: CategoryClassifier) -> str:
    """Cross-validated accuracy (overall and per category), the chosen C and gamma, the confusion matrix,
    the words of the taught categories, and a warning for each category with fewer than :data:`FEW_VIEWS`
    views, as text."""
    summary = model.describe()
    own = getattr(model, "training_sources_", None)
    copies = getattr(model, "training_copies_", None) or {}

    def origin(name: str, count: int) -> str:
        parts = [f"{own.get(name, 0)} yours"] if own is not None and own.get(name, 0) != count and own.get(name, 0) \
            else []
        parts += [f"{copies[name]} perturbed copies"] if copies.get(name) else []
        return f" ({', '.join(parts)})" if parts else ""

    views = ", ".join(f"{name} {count}{origin(name, count)}" for name, count in summary["views"].items())
    which = "geometry and colour" if model.uses_colour else "geometry only (the views have no colour)"
    folds = max(2, min(model.cv, min(summary["views"].values())))
    lines = [f"views: {sum(summary['views'].values())} ({views})",
             f"SVC over {which}: grid search C = {model.C_:g}, gamma = {model.gamma_:g} ({folds}-fold "
             f"stratified), cross-validated accuracy {100 * model.cv_accuracy_:.1f} %"]
    if model.uses_colour:
        lines.append(f"SVC over geometry only (for clouds without colour): C = {model.geometry_C_:g}, "
                     f"gamma = {model.geometry_gamma_:g}, cross-validated accuracy "
                     f"{100 * model.geometry_cv_accuracy_:.1f} %")
    confusion = model.cv_confusion_
    if confusion is not None:
        rows = confusion.sum(axis=1)
        lines.append("cross-validated accuracy per category: " + ", ".join(
            f"{name} {100 * confusion[i, i] / rows[i]:.1f} %" if rows[i] else f"{name} -"
            for i, name in enumerate(model.classes_)))
    lines += ["confusion matrix (cross-validated; rows: truth, columns: prediction):",
             format_confusion(model.cv_confusion_, list(model.classes_))]
    for name, words in sorted((getattr(model, "category_info", None) or {}).items()):
        if "noun" in words:
            lines.append(f"category {name}: {words['article']} {words['noun']}, {words['plural']}; parent "
                         f"{words.get('parent') or 'none'}; {'oriented' if words['oriented'] else 'not oriented'}")
    for name, count in summary["views"].items():
        real = count - copies.get(name, 0)
        if real < FEW_VIEWS:
            lines.append(f"warning: {name} has only {real} view(s) (fewer than {FEW_VIEWS})"
                         + (f", brought to {count} by perturbed copies: its cross-validated accuracy is "
                            f"optimistic (copies of one view fall in different folds)" if count > real else
                            ": its accuracy is a guess") + "; segment more captures of it")
    if summary.get("fallback"):
        lines.append(f"fallback stage (the bundled model's, for clusters no category's size fits): "
                     f"{len(summary['fallback']['classes'])} classes ({', '.join(summary['fallback']['classes'])})")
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
