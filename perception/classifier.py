"""Object categories from cluster features: an RBF support vector machine (paper, section 4.1).

The paper trains LIBSVM on the VFH + GRSD vectors of labelled single-object views; scikit-learn's
:class:`~sklearn.svm.SVC` *is* LIBSVM. :class:`CategoryClassifier` standardises the features, picks C and
gamma by a grid search with stratified cross-validation and fits an RBF SVC with Platt-scaled
probabilities, whose largest value is the confidence. "If the SVM is not able to classify a cluster, it is
not further processed": a cluster whose confidence is below ``threshold`` is rejected (category ``None``),
and so is one classified as :data:`CLUTTER`, the background class, when the model was trained with one.

The feature vector
------------------
:func:`descriptor` is the paper's VFH + GRSD (329 values, :func:`perception.features.features`) followed by
a small shape descriptor (:data:`SHAPE_LENGTH` values: the cluster's height, its footprint's two extents,
and, in 10 cm bands from its top down, the share of its points and the width of the band) and a colour
descriptor (:data:`COLOUR_LENGTH` values, :func:`colour_descriptor`: saturation-weighted hue sectors,
saturation and brightness bands; NaN when the cloud has no colour). Both are deliberate additions to the
paper. VFH is scale invariant and, on single partial views from 1-4 m, VFH + GRSD alone separate the seven
categories only about 60 % of the time in cross-validation (a stool and a table, or the three small chairs,
have similar normal distributions); with the shape descriptor, which needs the observer floor frame's "up"
(y down), it is about 90 %. What geometry still confuses most is the two chairs the paper names by their
material, the white chair and the wooden chair: at 3-4 m a Kinect's depth steps are 3-5 cm, and a
ladder back and a solid back look alike. The RGB half of the RGB-D frame tells them apart (cross-validated
accuracy 93.4 % with colour, 90.2 % without, on the bundled model's views). ``shape_weight=0`` gives the
paper's features only. Histogram values are square-rooted (the Hellinger map, usual for histograms under
an RBF kernel) and every column is standardised; the shape and colour columns are then multiplied by
``shape_weight`` and ``colour_weight`` so that 23 and 22 values are not drowned by 329.

Two SVCs
--------
A model holds one SVC over geometry and colour, for clusters with colour, and one over geometry alone, for
clouds without colour (a depth image without its colour image, a colourless PCD or PLY) and for models
trained on colourless views. Both are fitted on the same training set (the colourless views only train
the second); each has its own grid-searched C and gamma.

A trained model is a file with its settings, not a pickle
------------------------------------------------------------
:meth:`CategoryClassifier.save` writes one ``.npz`` (read with ``allow_pickle=False``) holding

- ``features`` (n, 374) float32 and ``labels`` (n,) unicode: the training set itself (raw descriptors,
  NaN colour columns for colourless views);
- ``geometry_svc.*`` and, for a model with colour, ``colour_svc.*``: each fitted SVC as arrays
  (:class:`FittedSVC`: standardisation and column weights, the training rows that are its support
  vectors, dual coefficients, intercepts, gamma, the Platt sigmoid of each class);
- ``settings``: a JSON document with the format version (4), the chosen ``C`` and ``gamma`` of each SVC,
  the grid, the threshold, the weights, the :class:`~perception.features.FeatureSettings` the features
  were computed with, the cross-validated accuracy and confusion matrix, and the library versions that
  fitted it;
- ``categories`` (optional): a JSON document of what the model knows of each category beyond its SVCs,
  :attr:`CategoryClassifier.category_info`: ``{"<category>": {"size": {"height": [low, high], "width": [...],
  "depth": [...], "top": [...]}, ...}}`` (see *Sizes* below). It is read and written whole: keys this
  module does not know (words, a parent) are kept as they are. A file without it, or a category without
  a ``size``, gets the sizes from its stored training descriptors when it is loaded (milliseconds), so
  the entry changes nothing older readers need (it came with version 3);
- ``fallback.*`` (version 4, optional): the model's fallback stage (*A fallback stage* below), a whole
  model's entries (``fallback.settings``, ``fallback.categories``, ``fallback.labels``,
  ``fallback.geometry_svc.*``, ...) but for its training rows: ``fallback.shared`` (n,) int32 gives for
  each the first stage's row with the same bits, or -1, and ``fallback.features`` holds the rows with -1
  in order (a fallback trained with the first stage's views, ``--with-bundled``, stores them once).

:meth:`CategoryClassifier.load` reads the SVCs back and fits nothing (tens of milliseconds, and no
scikit-learn import: :class:`FittedSVC` evaluates the RBF kernel, the one-vs-one votes and the sigmoids
with numpy, as scikit-learn does; its probabilities agree with scikit-learn's to about 1e-15). The arrays
are read from the fitted scikit-learn objects' public attributes, never written into them, so a file does
not depend on scikit-learn's private state; the training set stays in the file so that a model can be
retrained with other settings or extended with new categories. Files of versions 1 (before colour: read
as colourless models) and 2 (the training set only) still load: their SVCs are refitted with the stored
C and gamma (LIBSVM with a fixed ``random_state`` is deterministic, so the refit is the fitted model; a
second or two for each SVC, the geometry one when a colourless cluster first comes), with a note in
``notes_``; ``qsn3d train --convert OLD -o NEW`` (:meth:`CategoryClassifier.convert`) rewrites one in
the present format. Version 3 differs from 4 only in having no fallback stage: such a file loads as a
model without one.

A fallback stage
----------------
A model may carry a second model, :attr:`CategoryClassifier.fallback` (:meth:`CategoryClassifier.with_fallback`),
for the clusters its own sizes set aside: the bundled model of the paper's seven categories carries one
trained on the furniture of ordinary rooms as well (sofas, cabinets, desks, wing-back armchairs...), which
loses points of the paper's accuracy as a first stage but names what the first stage cannot be. The fallback
describes clusters as the first stage does (the same feature settings and voxel: one descriptor serves
both), has its own threshold, classes and size ranges (its ``category_info``) and no fallback of its own.
This module only carries it: perception computes both stages' probabilities for each cluster
(:mod:`perception.capture`) and the knowledge base decides when the fallback's answer is taken
(``kb/plausibility.pl``). ``scripts/attach_fallback.py`` attaches one to a model file.

Sizes
-----
Each category of a model has the range of sizes its training views have (:func:`size_ranges`, settings
:class:`SizeRangeSettings`), read from the shape descriptor of the stored training descriptors, so that
the knowledge base can say whether a cluster can be what the classifier says it is (``kb/plausibility.pl``):

- ``height``: from the cluster's lowest to its highest point (0.5th to 99.5th percentile of its heights);
- ``width`` and ``depth``: the footprint's larger and smaller horizontal extent (along its principal axes,
  2nd to 98th percentile);
- ``top``: the height of its top above the floor. A training view is an object standing on the floor, so
  its top is its height (its lowest points are just above the floor's band): the ``top`` range is the
  ``height`` range; a cluster whose lower part is hidden has a top higher than its height.

Each range is ``[low, high]``: the ``low_percentile`` and ``high_percentile`` of the category's views,
widened by a share of the value (``relative_margin`` up, ``low_relative_margin`` down: a part of an object
that a nearer one hides is smaller than any whole view, seldom bigger) and ``absolute_margin`` metres (low
not below 0). The
background class (:data:`CLUTTER`) has no sizes. Sizes are computed when a model is fitted and, for a
file without them, when it is loaded, so that a retrained model's ranges follow its training views.
"""

from __future__ import annotations

import copy
import json
import os
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from qsn3d.perception.features import FEATURE_LENGTH, FeatureSettings, features
from qsn3d.perception.numeric import finite_rows, percentile, percentile_columns

__all__ = ["CLUTTER", "COLOUR_LENGTH", "DESCRIPTOR_LENGTH", "FORMAT", "FORMAT_VERSION", "GEOMETRY_LENGTH",
           "SHAPE_LENGTH", "SIZE_MEASURES", "CategoryClassifier", "FittedSVC", "ModelFormatError",
           "SizeRangeSettings", "colour_descriptor", "descriptor", "shape_descriptor", "shape_measures",
           "size_ranges"]

FORMAT = "qsn3d-category-model"
FORMAT_VERSION = 4
# Version 1: no colour columns (read as colourless training views); 1 and 2: no fitted SVCs (refitted at load);
# 1-3: no fallback stage.
READABLE_VERSIONS = (1, 2, 3, 4)
# The entries of a model's fallback stage in its file: "fallback.settings", "fallback.colour_svc.mean", ...
FALLBACK_PREFIX = "fallback."

# Normals on a 2 cm grid need a wider radius than PCL's 3 cm on a 1 cm grid to have enough neighbours.
# GRSD's reference normal is the nearest neighbour's, not the one PCL's search happens to find first: the
# histograms are as informative (evaluate: category 96.4 % against 97.0 % with PCL's, seed 2) and GRSD
# costs 10 ms a frame instead of 24 (`qsn3d features` keeps PCL's exact choice).
DEFAULT_FEATURE_SETTINGS = FeatureSettings(normal_radius=0.04, grsd_radius=0.05, grsd_reference="nearest")

DEFAULT_C_GRID = (1.0, 10.0, 100.0)
# gamma for standardised ~350-dimensional vectors: 1/350 ~ 3e-3 is scikit-learn's "scale".
DEFAULT_GAMMA_GRID = (1e-4, 3e-4, 1e-3, 3e-3)

_BAND = 0.1  # metres: the height bands of the shape descriptor
_BANDS = 10
SHAPE_LENGTH = 3 + 2 * _BANDS
GEOMETRY_LENGTH = FEATURE_LENGTH + SHAPE_LENGTH
_HUES, _SATURATIONS, _VALUES = 12, 5, 5
COLOUR_LENGTH = _HUES + _SATURATIONS + _VALUES
DESCRIPTOR_LENGTH = GEOMETRY_LENGTH + COLOUR_LENGTH


def shape_descriptor(points: np.ndarray) -> np.ndarray:
    """(SHAPE_LENGTH,) of a cluster (M, 3) in the observer floor frame (y down): height, the footprint's
    extents along its principal axes (2nd-98th percentile), then for each 10 cm band from the top the
    share of the points in it and its width along the footprint's main axis (5th-95th percentile)."""
    points = _finite_only(np.asarray(points, dtype=np.float64))
    out = np.zeros(SHAPE_LENGTH)
    if len(points) < 3:
        return out
    heights = -points[:, 1]
    # numeric's percentiles are np.percentile's, bit for bit, without its per-call overhead.
    top, bottom = percentile(heights, [99.5, 0.5])
    footprint = points[:, [0, 2]] - points[:, [0, 2]].mean(axis=0)
    _, axes = np.linalg.eigh(footprint.T @ footprint)
    along = footprint @ axes[:, ::-1]  # (M, 2), main axis first
    low, high = percentile_columns(along, [2, 98])
    out[0] = top - bottom
    out[1:3] = high - low
    band = np.clip(((top - heights) / _BAND).astype(np.int64), 0, _BANDS)  # _BANDS: below the last band
    counts = np.bincount(band, minlength=_BANDS + 1)[:_BANDS]
    out[3:3 + _BANDS] = counts / len(points)
    # Each band's 5th and 95th order statistics along the main axis: a partition per band gives the values a
    # sort gives (ties are equal values), without sorting all the points by band and position.
    order = np.argsort(band, kind="stable")
    starts = np.searchsorted(band[order], np.arange(_BANDS))
    main = np.ascontiguousarray(along[:, 0])
    for index in np.flatnonzero(counts >= 5):  # 10 bands: a short loop, not one over points
        values = main[order[starts[index]: starts[index] + counts[index]]]
        low_rank, high_rank = int(0.05 * (len(values) - 1)), int(0.95 * (len(values) - 1))
        values = np.partition(values, [low_rank, high_rank])
        out[3 + _BANDS + index] = values[high_rank] - values[low_rank]
    return out


def _finite_only(points: np.ndarray) -> np.ndarray:
    """The rows of a float (M, 3) array whose coordinates are all finite (the array itself when all are)."""
    keep = finite_rows(points)
    return points if keep.all() else points[keep]


# The measures of a category's size (module docstring, "Sizes"), in the order the knowledge base reads them.
SIZE_MEASURES = ("height", "width", "depth", "top")


@dataclass(frozen=True)
class SizeRangeSettings:
    """How :func:`size_ranges` turns a category's training views into ``[low, high]`` ranges."""

    low_percentile: float = 2.0  # robust ends: a few odd views (a fragment, a merged pair) do not widen ...
    high_percentile: float = 98.0  # ... the range
    relative_margin: float = 0.1  # the high end is widened by this share of its value ...
    low_relative_margin: float = 0.5  # ... the low end by this share (occlusion leaves parts of objects) ...
    absolute_margin: float = 0.03  # ... and both by this many metres (the depth noise of a real frame)
    min_views: int = 2  # a category with fewer training views has no sizes


DEFAULT_SIZE_RANGES = SizeRangeSettings()


def shape_measures(shape: np.ndarray) -> dict[str, float]:
    """``{"height", "width", "depth", "top"}`` of a view standing on the floor, from its shape descriptor
    (:func:`shape_descriptor`, or the shape columns of :func:`descriptor`): its top is its height."""
    height, width, depth = (float(value) for value in np.asarray(shape)[:3])
    return {"height": height, "width": width, "depth": depth, "top": height}


def size_ranges(features_matrix: np.ndarray, labels: Sequence[str],
                settings: SizeRangeSettings = DEFAULT_SIZE_RANGES) -> dict[str, dict[str, list[float]]]:
    """``{category: {"height": [low, high], "width": ..., "depth": ..., "top": ...}}`` of the training views
    (rows of full descriptors, :data:`DESCRIPTOR_LENGTH` or :data:`GEOMETRY_LENGTH` wide), categories in
    sorted order, :data:`CLUTTER` left out (see the module docstring, "Sizes")."""
    features_matrix = np.atleast_2d(np.asarray(features_matrix, dtype=np.float64))
    labels = np.asarray([str(label) for label in labels])
    shape = features_matrix[:, FEATURE_LENGTH:FEATURE_LENGTH + 3]
    out: dict[str, dict[str, list[float]]] = {}
    for category in np.unique(labels):
        rows = shape[labels == category]
        rows = rows[np.isfinite(rows).all(axis=1)]
        if category == CLUTTER or len(rows) < settings.min_views:
            continue
        low = np.percentile(rows, settings.low_percentile, axis=0)
        high = np.percentile(rows, settings.high_percentile, axis=0)
        low = np.maximum(0.0, low * (1.0 - settings.low_relative_margin) - settings.absolute_margin)
        high = high * (1.0 + settings.relative_margin) + settings.absolute_margin
        ranges = {measure: [round(float(low[i]), 3), round(float(high[i]), 3)]
                  for i, measure in enumerate(("height", "width", "depth"))}
        ranges["top"] = list(ranges["height"])  # views stand on the floor: their top is their height
        out[str(category)] = ranges
    return out


def _with_sizes(info: dict[str, dict[str, Any]], ranges: dict[str, dict[str, list[float]]],
                replace: bool) -> dict[str, dict[str, Any]]:
    """``info`` (a deep copy) with each category's ``size`` from ``ranges``: every one when ``replace``,
    else only those without one. Other keys are kept as they are."""
    out = copy.deepcopy(info)
    for category, size in ranges.items():
        entry = out.setdefault(category, {})
        if replace or not isinstance(entry.get("size"), dict):
            entry["size"] = size
    return out


def _checked_category_info(value: Any) -> dict[str, dict[str, Any]]:
    """The ``categories`` entry of a model file: a JSON object of JSON objects, sizes well formed."""
    if not isinstance(value, dict) or not all(isinstance(k, str) and isinstance(v, dict) for k, v in value.items()):
        raise ValueError("its categories entry is not an object of objects")
    for category, entry in value.items():
        size = entry.get("size")
        if size is None:
            continue
        if not isinstance(size, dict) or not all(
                isinstance(pair, list) and len(pair) == 2
                and all(isinstance(v, int | float) and not isinstance(v, bool) and np.isfinite(v) for v in pair)
                and pair[0] <= pair[1] for pair in size.values()):
            raise ValueError(f"the size of {category} is not ranges [low, high]")
    return value


def colour_descriptor(colours: np.ndarray | None) -> np.ndarray:
    """(COLOUR_LENGTH,) of a cluster's colours ((M, 3) RGB, uint8): the share of its points in each of 12
    hue sectors weighted by their saturation (greys vote for no hue), then the shares in 5 saturation and 5
    brightness bands.  All NaN when the cloud has no colour (``None`` or no rows)."""
    if colours is None or len(colours) == 0:
        return np.full(COLOUR_LENGTH, np.nan)
    rgb = np.asarray(colours, dtype=np.float64) / 255.0
    # Column by column: the same maxima and minima as rgb.max(axis=1), several times quicker.
    red, green, blue = (np.ascontiguousarray(rgb[:, channel]) for channel in range(3))
    value = np.maximum(np.maximum(red, green), blue)
    chroma = value - np.minimum(np.minimum(red, green), blue)
    saturation = np.divide(chroma, value, out=np.zeros_like(value), where=value > 0)
    safe = np.where(chroma > 0, chroma, 1.0)
    hue = np.where(value == red, (green - blue) / safe % 6.0,
                   np.where(value == green, (blue - red) / safe + 2.0, (red - green) / safe + 4.0))  # sixths
    n = len(rgb)
    hues = np.bincount(np.minimum((hue * _HUES / 6.0).astype(np.int64), _HUES - 1), saturation, _HUES) / n
    saturations = np.bincount(np.minimum((saturation * _SATURATIONS).astype(np.int64), _SATURATIONS - 1),
                              minlength=_SATURATIONS) / n
    values = np.bincount(np.minimum((value * _VALUES).astype(np.int64), _VALUES - 1), minlength=_VALUES) / n
    return np.concatenate([hues, saturations, values])


def descriptor(points: np.ndarray, normals: np.ndarray, settings: FeatureSettings | None = None,
               colours: np.ndarray | None = None) -> np.ndarray:
    """(DESCRIPTOR_LENGTH,): the paper's VFH + GRSD of a floor-frame cluster, its shape descriptor, then its
    colour descriptor (NaN without colours)."""
    return np.concatenate([features(points, normals, settings), shape_descriptor(points),
                           colour_descriptor(colours)])


def thinned(points: np.ndarray, normals: np.ndarray | None, voxel: float | None,
            ) -> tuple[np.ndarray, np.ndarray | None]:
    """The cluster on a ``voxel`` grid: the mean point of each occupied cube (and, when given, the normal of
    the cube's first point). Features on a 2 cm grid cost a quarter of those on the pipeline's 1 cm grid."""
    points = np.asarray(points, dtype=np.float64)
    keep = finite_rows(points)
    if normals is not None:
        normals = np.asarray(normals, dtype=np.float64)
        keep &= finite_rows(normals)
    if not keep.all():
        points = points[keep]
        normals = None if normals is None else normals[keep]
    if not voxel or len(points) == 0:
        return points, normals
    cells = np.floor(points / voxel).astype(np.int64)
    # Column by column: numpy's axis-0 reductions of an (N, 3) array are several times slower.
    lowest = np.array([cells[:, axis].min() for axis in range(3)])
    spans = np.array([cells[:, axis].max() for axis in range(3)]) - lowest + 1
    if float(np.prod(spans.astype(np.float64))) < 2.0 ** 62:
        # One linear key per cube, x most significant: the same order, first occurrences and counts as
        # np.unique(cells, axis=0), at a fraction of its cost.
        cells = cells - lowest
        key = (cells[:, 0] * spans[1] + cells[:, 1]) * spans[2] + cells[:, 2]
        _, first, inverse, counts = np.unique(key, return_index=True, return_inverse=True, return_counts=True)
    else:
        _, first, inverse, counts = np.unique(cells, axis=0, return_index=True, return_inverse=True,
                                              return_counts=True)
    inverse = inverse.ravel()
    means = np.stack([np.bincount(inverse, points[:, axis], len(counts)) for axis in range(3)], axis=1)
    return means / counts[:, None], None if normals is None else normals[first]


def cluster_descriptor(points: np.ndarray, normals: np.ndarray | None, settings: FeatureSettings,
                       voxel: float | None, colours: np.ndarray | None = None) -> np.ndarray:
    """Thin a floor-frame cluster to ``voxel``, estimate its normals unless given, and describe it (colour:
    from all of its points' ``colours``, when given)."""
    from qsn3d.perception.normals import estimate_normals

    thin_points, normals = thinned(points, normals, voxel)
    if normals is None:
        normals, _ = estimate_normals(thin_points, settings.normal_radius, settings.viewpoint)
    if colours is not None:
        keep = finite_rows(np.asarray(points, dtype=np.float64))
        colours = np.asarray(colours) if keep.all() else np.asarray(colours)[keep]
    return descriptor(thin_points, normals, settings, colours)


def _weighted(matrix: np.ndarray, weights: np.ndarray) -> np.ndarray:
    return matrix * weights


def _hellinger(matrix: np.ndarray) -> np.ndarray:
    """Square root of the histogram columns (VFH, GRSD, and colour shares when there: all non-negative);
    shape columns untouched."""
    out = np.array(matrix, dtype=np.float64)
    out[:, :FEATURE_LENGTH] = np.sqrt(np.clip(out[:, :FEATURE_LENGTH], 0.0, None))
    out[:, GEOMETRY_LENGTH:] = np.sqrt(np.clip(out[:, GEOMETRY_LENGTH:], 0.0, None))
    return out


_LAZY_FIT = threading.Lock()  # guards the first fit of a model's geometry-only SVC
_LAZY_SUPPORT = threading.Lock()  # guards the first computing of a loaded SVC's support vectors

# The background class: clusters that are no piece of furniture (wall remnants, fragments, clutter). A model
# trained with views labelled so rejects such clusters like unsure ones.
CLUTTER = "clutter"


class ModelFormatError(ValueError):
    """A file that is not a category model written by :meth:`CategoryClassifier.save`."""


def _svc_input(features_matrix: np.ndarray, mean: np.ndarray, scale: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """What :meth:`CategoryClassifier._pipeline`'s steps before the SVC make of descriptors, operation for
    operation (so that the support vectors rebuilt from the training set are the fitted ones, bit for bit)."""
    out = _hellinger(features_matrix)
    out -= mean
    out /= scale
    return _weighted(out, weights)


# The arrays of one fitted SVC in the model file (format version 3), under "<svc>.<name>" ("colour_svc." or
# "geometry_svc."): everything prediction needs, so that loading fits nothing.
_SVC_ARRAYS = ("mean", "scale", "weights", "support", "n_support", "dual_coef", "intercept", "gamma",
               "sigmoid_a", "sigmoid_b")


class FittedSVC:
    """One fitted probability SVC of a model as arrays, answered with numpy alone.

    It is what :meth:`CategoryClassifier._pipeline` fits (Hellinger map, standardisation, column weights,
    LIBSVM's RBF SVC, a sigmoid calibration of its one-vs-rest decisions), read from the fitted
    scikit-learn objects' public attributes and evaluated the way scikit-learn evaluates them, so that
    prediction needs neither a refit nor scikit-learn itself (``import sklearn.svm`` took 4 s on the busy
    2-core machine of issue 14):

    - ``mean``, ``scale``, ``weights`` (d,): the standardisation and the column weights;
    - ``support`` (s,) int: the training-set rows that are the support vectors (the model file already
      holds the training set; their transformed descriptors are ``support_vectors``, (s, d));
    - ``n_support`` (k,): support vectors per class, in ``classes_`` order, as LIBSVM groups them;
    - ``dual_coef`` (k - 1, s), ``intercept`` (k (k - 1) / 2,): scikit-learn's ``dual_coef_`` and
      ``intercept_`` (one-vs-one pairs in LIBSVM's order); ``gamma``: the RBF kernel's;
    - ``sigmoid_a``, ``sigmoid_b`` (k,), or (1,) for two classes: Platt's P = 1 / (1 + exp(a f + b)) of each
      class's decision f.
    """

    def __init__(self, arrays: dict[str, np.ndarray], support_vectors: np.ndarray | Callable[[], np.ndarray]) -> None:
        """``support_vectors`` (s, d), or a function that computes them, called the first time prediction
        needs them (a model file's SVCs rebuild theirs from the training set: loading a model does not
        spend that on an SVC the captures at hand never ask, the geometry-only one of a frame with colour)."""
        self.mean = np.asarray(arrays["mean"], dtype=np.float64)
        self.scale = np.asarray(arrays["scale"], dtype=np.float64)
        self.weights = np.asarray(arrays["weights"], dtype=np.float64)
        self.support = np.asarray(arrays["support"], dtype=np.int64)
        self.n_support = np.asarray(arrays["n_support"], dtype=np.int64)
        self.dual_coef = np.asarray(arrays["dual_coef"], dtype=np.float64)
        self.intercept = np.asarray(arrays["intercept"], dtype=np.float64)
        self.gamma = float(arrays["gamma"])
        self.sigmoid_a = np.asarray(arrays["sigmoid_a"], dtype=np.float64)
        self.sigmoid_b = np.asarray(arrays["sigmoid_b"], dtype=np.float64)
        self._support_vectors: np.ndarray | None = None
        self._compute_support_vectors: Callable[[], np.ndarray] | None = None
        if callable(support_vectors):
            self._compute_support_vectors = support_vectors
            shape = (len(self.support), len(self.mean))  # what the function makes (from_arrays)
        else:
            self._keep_support_vectors(support_vectors)
            shape = self.support_vectors.shape
        classes = len(self.n_support)
        width = len(self.mean)
        if (classes < 2 or self.scale.shape != (width,) or self.weights.shape != (width,)
                or shape != (len(self.support), width)
                or int(self.n_support.sum()) != len(self.support)
                or self.dual_coef.shape != (classes - 1, len(self.support))
                or self.intercept.shape != (classes * (classes - 1) // 2,)
                or self.sigmoid_a.shape != ((1,) if classes == 2 else (classes,))
                or self.sigmoid_b.shape != self.sigmoid_a.shape or not self.gamma > 0.0):
            raise ValueError("the arrays of a fitted SVC do not fit together")

    def _keep_support_vectors(self, support_vectors: np.ndarray) -> None:
        self._support_vectors = np.ascontiguousarray(support_vectors, dtype=np.float64)
        self._squares = np.einsum("ij,ij->i", self._support_vectors, self._support_vectors)

    @property
    def support_vectors(self) -> np.ndarray:
        """(s, d) the support vectors as the SVC sees them (computed on first use when loaded from a file)."""
        if self._support_vectors is None:
            with _LAZY_SUPPORT:  # once, when the service's threads ask together
                if self._support_vectors is None and self._compute_support_vectors is not None:
                    self._keep_support_vectors(self._compute_support_vectors())
                    self._compute_support_vectors = None
        assert self._support_vectors is not None
        return self._support_vectors

    @classmethod
    def from_pipeline(cls, pipeline: Any, rows: np.ndarray, training_features: np.ndarray) -> FittedSVC:
        """The arrays of a fitted :meth:`CategoryClassifier._pipeline` (``probability=True``) whose training
        rows were ``training_features[rows]``."""
        calibrated = pipeline.named_steps["svc"].calibrated_classifiers_[0]  # ensemble=False: the only one
        svc = calibrated.estimator
        arrays = {"mean": pipeline.named_steps["scale"].mean_, "scale": pipeline.named_steps["scale"].scale_,
                  "weights": pipeline.named_steps["weight"].kw_args["weights"],
                  "support": np.asarray(rows)[svc.support_], "n_support": svc.n_support_,
                  "dual_coef": svc.dual_coef_, "intercept": svc.intercept_, "gamma": np.float64(svc.gamma),
                  "sigmoid_a": np.array([c.a_ for c in calibrated.calibrators], dtype=np.float64),
                  "sigmoid_b": np.array([c.b_ for c in calibrated.calibrators], dtype=np.float64)}
        fitted = cls(arrays, svc.support_vectors_)
        if not np.array_equal(fitted.transform(training_features[arrays["support"], :len(fitted.mean)]),
                              fitted.support_vectors):  # what load() rebuilds them from
            raise RuntimeError("the support vectors are not the transformed training rows")
        return fitted

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], training_features: np.ndarray) -> FittedSVC:
        """The SVC of a model file: its arrays, the support vectors rebuilt from the training set."""
        support = np.asarray(arrays["support"])
        if support.ndim != 1 or not np.issubdtype(support.dtype, np.integer) or (
                len(support) and (support.min() < 0 or support.max() >= len(training_features))):
            raise ValueError("the support vector rows are not rows of the training set")
        mean, scale, weights = (np.asarray(arrays[key], dtype=np.float64) for key in ("mean", "scale", "weights"))
        width = len(mean)
        if width not in (GEOMETRY_LENGTH, DESCRIPTOR_LENGTH) or scale.shape != (width,) or weights.shape != (width,):
            raise ValueError("the standardisation of a fitted SVC has the wrong width")
        return cls(arrays, lambda: _svc_input(training_features[support, :width], mean, scale, weights))

    def arrays(self) -> dict[str, np.ndarray]:
        """What the model file stores of this SVC (see :data:`_SVC_ARRAYS`)."""
        return {"mean": self.mean, "scale": self.scale, "weights": self.weights,
                "support": self.support.astype(np.int32), "n_support": self.n_support.astype(np.int32),
                "dual_coef": self.dual_coef, "intercept": self.intercept, "gamma": np.float64(self.gamma),
                "sigmoid_a": self.sigmoid_a, "sigmoid_b": self.sigmoid_b}

    def transform(self, features_matrix: np.ndarray) -> np.ndarray:
        """(n, d) descriptors as the SVC sees them: Hellinger map, standardised (as StandardScaler: minus
        the mean, then divided by the scale), weighted."""
        return _svc_input(features_matrix, self.mean, self.scale, self.weights)

    def decision_function(self, features_matrix: np.ndarray) -> np.ndarray:
        """(n, k) one-vs-rest decisions of scikit-learn's SVC (votes of the one-vs-one pairs, ties broken by
        their summed confidences); (n,) for two classes."""
        transformed = self.transform(features_matrix)
        support_vectors = self.support_vectors
        squared = (np.einsum("ij,ij->i", transformed, transformed)[:, None] + self._squares[None, :]
                   - 2.0 * (transformed @ support_vectors.T))  # (n, s) squared distances
        kernel = np.exp(-self.gamma * np.maximum(squared, 0.0))
        classes = len(self.n_support)
        if classes == 2:
            return kernel @ self.dual_coef[0] + self.intercept[0]
        starts = np.concatenate([[0], np.cumsum(self.n_support)])
        votes = np.zeros((len(transformed), classes))
        confidences = np.zeros((len(transformed), classes))
        pair = 0
        for i in range(classes):
            for j in range(i + 1, classes):
                first, second = slice(starts[i], starts[i + 1]), slice(starts[j], starts[j + 1])
                decision = (kernel[:, first] @ self.dual_coef[j - 1, first]
                            + kernel[:, second] @ self.dual_coef[i, second] + self.intercept[pair])
                confidences[:, i] += decision
                confidences[:, j] -= decision
                votes[:, i] += decision >= 0
                votes[:, j] += decision < 0
                pair += 1
        return votes + confidences / (3.0 * (np.abs(confidences) + 1.0))

    def predict_proba(self, features_matrix: np.ndarray) -> np.ndarray:
        """(n, k) calibrated probabilities: each class's sigmoid of its decision, normalised to sum 1."""
        decisions = self.decision_function(features_matrix)
        with np.errstate(over="ignore"):
            if decisions.ndim == 1:
                positive = 1.0 / (1.0 + np.exp(self.sigmoid_a[0] * decisions + self.sigmoid_b[0]))
                probabilities = np.stack([1.0 - positive, positive], axis=1)
            else:
                probabilities = 1.0 / (1.0 + np.exp(self.sigmoid_a * decisions + self.sigmoid_b))
                total = probabilities.sum(axis=1, keepdims=True)
                uniform = np.full_like(probabilities, 1.0 / probabilities.shape[1])  # every sigmoid 0
                probabilities = np.divide(probabilities, total, out=uniform, where=total != 0)
        probabilities[(probabilities > 1.0) & (probabilities <= 1.0 + 1e-5)] = 1.0
        return probabilities


class CategoryClassifier:
    """RBF SVC over standardised cluster features, with a confidence and a rejection threshold.

    Two SVCs share the training set: one over geometry and colour, for clusters with colour, and one over
    geometry alone (the paper's situation), for clouds without colour (depth images, colourless PCD/PLY)
    and for models trained on colourless views.  Parameters are only stored here (scikit-learn style);
    :meth:`fit` learns.

    - ``C_grid``, ``gamma_grid``: the values tried by the grid search;
    - ``cv``: number of stratified folds (reduced to the smallest class size when that is smaller);
    - ``threshold``: clusters whose confidence (largest class probability) is below it are rejected;
    - ``voxel``: clusters are thinned to this grid (metres) before their normals and features;
    - ``shape_weight``: weight of the shape descriptor's standardised columns (0: the paper's features only);
    - ``colour_weight``: weight of the colour descriptor's standardised columns;
    - ``feature_settings``: how the features were (and must be) computed, stored with the model;
    - ``random_state``: seeds the folds and LIBSVM's probability calibration;
    - ``size_settings``: how the categories' size ranges are learnt (:class:`SizeRangeSettings`).

    :attr:`category_info` is what the model knows of each category beyond its SVCs (``{category: {"size":
    {...}, ...}}``, the model file's ``categories`` entry): :meth:`fit` sets each category's ``size`` from
    its training views and keeps the other keys; :meth:`save` and :meth:`load` write and read it whole.
    """

    def __init__(self, C_grid: Sequence[float] = DEFAULT_C_GRID, gamma_grid: Sequence[float] = DEFAULT_GAMMA_GRID,
                 cv: int = 5, threshold: float = 0.5, shape_weight: float = 3.0, voxel: float | None = 0.02,
                 feature_settings: FeatureSettings | None = None, random_state: int = 0,
                 colour_weight: float = 2.0, size_settings: SizeRangeSettings = DEFAULT_SIZE_RANGES) -> None:
        self.C_grid = C_grid
        self.gamma_grid = gamma_grid
        self.cv = cv
        self.threshold = threshold
        self.shape_weight = shape_weight
        self.colour_weight = colour_weight
        self.voxel = voxel
        self.feature_settings = feature_settings
        self.random_state = random_state
        self.size_settings = size_settings
        self.category_info: dict[str, dict[str, Any]] = {}
        # A second stage for the clusters this model's sizes set aside (module docstring, "A fallback stage").
        self.fallback: CategoryClassifier | None = None

    # --- learning ----------------------------------------------------------------------------------------

    def fit(self, X: np.ndarray, y: Sequence[str]) -> CategoryClassifier:
        """Grid search over C and gamma (stratified k-fold accuracy) for each SVC, then probability SVCs.

        Rows of ``X`` whose colour columns are NaN are colourless views: they train the geometry SVC only.
        The colour SVC is trained when every category has at least 2 views with colour."""
        features_matrix, labels = self._checked_training_set(X, y)
        self.geometry_C_, self.geometry_gamma_, geometry_accuracy, geometry_confusion = self._search(
            features_matrix[:, :GEOMETRY_LENGTH], labels, colour=False)
        coloured = _has_colour(features_matrix)
        self.colour_ = _trainable(labels, coloured)
        if self.colour_:
            self.C_, self.gamma_, self.cv_accuracy_, self.cv_confusion_ = self._search(
                features_matrix[coloured], labels[coloured], colour=True)
        else:
            self.C_, self.gamma_ = self.geometry_C_, self.geometry_gamma_
            self.cv_accuracy_, self.cv_confusion_ = geometry_accuracy, geometry_confusion
        self.geometry_cv_accuracy_ = geometry_accuracy
        self.notes_: list[str] = []
        self._fit_final(features_matrix, labels)
        self.category_info = _with_sizes(self.category_info,
                                         size_ranges(features_matrix, labels, self.size_settings), replace=True)
        return self

    def _search(self, features_matrix: np.ndarray, labels: np.ndarray, colour: bool,
                ) -> tuple[float, float, float, np.ndarray]:
        """``(C, gamma, cross-validated accuracy, confusion)`` of the best grid point for one SVC."""
        from sklearn.model_selection import GridSearchCV, StratifiedKFold, cross_val_predict

        folds = self._folds(labels)
        search = GridSearchCV(
            self._pipeline(1.0, 1e-3, probability=False, colour=colour),
            {"svc__C": list(self.C_grid), "svc__gamma": list(self.gamma_grid)},
            cv=StratifiedKFold(folds, shuffle=True, random_state=self.random_state),
            scoring="accuracy", refit=False, n_jobs=1)
        search.fit(features_matrix, labels)
        C, gamma = float(search.best_params_["svc__C"]), float(search.best_params_["svc__gamma"])
        # Cross-validated predictions with the chosen C and gamma: what training reports.
        predicted = cross_val_predict(
            self._pipeline(C, gamma, probability=False, colour=colour), features_matrix, labels,
            cv=StratifiedKFold(folds, shuffle=True, random_state=self.random_state))
        return C, gamma, float(np.mean(predicted == labels)), _confusion(labels, predicted, np.unique(labels))

    def _fit_final(self, features_matrix: np.ndarray, labels: np.ndarray) -> None:
        """Fit the SVC used for coloured clusters now; the geometry-only one when first needed (it is not
        needed at all for colour captures, and each fit costs a second or two). Both are kept as
        :class:`FittedSVC` arrays, which :meth:`save` writes and :meth:`load` reads back unchanged."""
        self.training_features_ = features_matrix
        self.training_labels_ = labels
        self.classes_ = np.unique(labels)
        self._geometry_svc: FittedSVC | None = None
        if getattr(self, "colour_", False):
            rows = np.flatnonzero(_has_colour(features_matrix))
            pipeline = self._pipeline(self.C_, self.gamma_, probability=True, colour=True, labels=labels[rows])
            pipeline.fit(features_matrix[rows], labels[rows])
            self.svc_ = FittedSVC.from_pipeline(pipeline, rows, features_matrix)
        else:
            self.svc_ = self.geometry_svc()

    def geometry_svc(self) -> FittedSVC:
        """The geometry-only SVC (fitted on first use when it was not in the model file; once, when the
        service's threads ask for it together)."""
        with _LAZY_FIT:
            if self._geometry_svc is None:
                pipeline = self._pipeline(self.geometry_C_, self.geometry_gamma_, probability=True, colour=False,
                                          labels=self.training_labels_)
                pipeline.fit(self.training_features_[:, :GEOMETRY_LENGTH], self.training_labels_)
                self._geometry_svc = FittedSVC.from_pipeline(pipeline, np.arange(len(self.training_labels_)),
                                                             self.training_features_)
        return self._geometry_svc

    def _pipeline(self, C: float, gamma: float, probability: bool, colour: bool,
                  labels: np.ndarray | None = None) -> Any:
        """Hellinger map, standardisation, shape (and colour) weighting, RBF SVC; with ``probability`` the SVC
        is wrapped in a sigmoid (Platt) calibration fitted on cross-validated decisions, as LIBSVM's ``-b 1``
        does."""
        from sklearn.calibration import CalibratedClassifierCV
        from sklearn.model_selection import StratifiedKFold
        from sklearn.pipeline import Pipeline
        from sklearn.preprocessing import FunctionTransformer, StandardScaler
        from sklearn.svm import SVC

        weights = np.ones(DESCRIPTOR_LENGTH if colour else GEOMETRY_LENGTH)
        weights[FEATURE_LENGTH:GEOMETRY_LENGTH] = self.shape_weight
        weights[GEOMETRY_LENGTH:] = self.colour_weight
        svc = SVC(kernel="rbf", C=C, gamma=gamma, random_state=self.random_state)
        if probability:
            folds = self._folds(labels) if labels is not None else self.cv
            svc = CalibratedClassifierCV(
                svc, method="sigmoid", ensemble=False,
                cv=StratifiedKFold(folds, shuffle=True, random_state=self.random_state))
        return Pipeline([("hellinger", FunctionTransformer(_hellinger)),
                         ("scale", StandardScaler()),
                         ("weight", FunctionTransformer(_weighted, kw_args={"weights": weights})),
                         ("svc", svc)])

    def _folds(self, labels: np.ndarray) -> int:
        smallest = int(np.unique(labels, return_counts=True)[1].min())
        if smallest < 2:
            raise ValueError("every category needs at least 2 training views for cross-validation")
        return max(2, min(self.cv, smallest))

    @staticmethod
    def _checked_training_set(X: np.ndarray, y: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        # Rounded to float32, as the model file stores them, so that a loaded model is the fitted one exactly.
        features_matrix = np.asarray(X, dtype=np.float32).astype(np.float64)
        labels = np.asarray([str(label) for label in y])
        if features_matrix.ndim != 2 or features_matrix.shape[1] != DESCRIPTOR_LENGTH:
            raise ValueError(f"features must be (n, {DESCRIPTOR_LENGTH}) descriptors, got {features_matrix.shape}")
        if len(features_matrix) != len(labels):
            raise ValueError(f"{len(features_matrix)} feature vectors but {len(labels)} labels")
        if not np.isfinite(features_matrix[:, :GEOMETRY_LENGTH]).all():
            raise ValueError("training features hold NaN or infinite values")
        colour = features_matrix[:, GEOMETRY_LENGTH:]
        if (np.isfinite(colour).any(axis=1) != np.isfinite(colour).all(axis=1)).any():
            raise ValueError("a training view's colour descriptor is partly NaN (all or nothing)")
        if len(np.unique(labels)) < 2:
            raise ValueError("training needs views of at least 2 categories")
        return features_matrix, labels

    # --- answering ---------------------------------------------------------------------------------------

    def _check_fitted(self) -> None:
        if not hasattr(self, "svc_"):
            raise RuntimeError("the classifier is not fitted: call fit() or load() first")

    def predict_proba(self, X: np.ndarray) -> np.ndarray:
        """(n, n_classes) class probabilities, columns in ``classes_`` order.  Rows with colour go to the
        colour SVC (when the model has one), the others to the geometry SVC."""
        self._check_fitted()
        features_matrix = np.atleast_2d(np.asarray(X, dtype=np.float64))
        if features_matrix.shape[1] == GEOMETRY_LENGTH:  # geometry only
            features_matrix = _colourless(features_matrix)
        coloured = _has_colour(features_matrix) if self.colour_ else np.zeros(len(features_matrix), dtype=bool)
        probabilities = np.zeros((len(features_matrix), len(self.classes_)))
        if coloured.any():
            probabilities[coloured] = self.svc_.predict_proba(features_matrix[coloured])
        if not coloured.all():
            probabilities[~coloured] = self.geometry_svc().predict_proba(
                features_matrix[~coloured, :GEOMETRY_LENGTH])
        return probabilities

    def prepare(self, colour: bool = True) -> CategoryClassifier:
        """Compute now what predicting will need, for captures with colour (``colour``) or without: the support
        vectors of the SVCs they ask, of this stage and of its fallback stage (a loaded model computes them at
        the first prediction otherwise: ``qsn3d describe`` prepares the model in a thread while it imports
        the perception). Returns self."""
        self._check_fitted()
        for stage in (self, self.fallback):
            if stage is not None:
                _ = (stage.svc_ if colour and stage.colour_ else stage.geometry_svc()).support_vectors
        return self

    def predict_with_confidence(self, X: np.ndarray, reject: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Labels (n,) object array and confidences (n,) float; with ``reject`` a label whose confidence is
        below ``threshold`` is ``None`` (the cluster is not further processed, paper section 4.1)."""
        probabilities = self.predict_proba(X)
        best = probabilities.argmax(axis=1)
        confidences = probabilities[np.arange(len(best)), best]
        labels = self.classes_[best].astype(object)
        if reject:
            labels[(confidences < self.threshold) | (labels == CLUTTER)] = None
        return labels, confidences

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Best labels (n,), without rejection."""
        return self.predict_with_confidence(X, reject=False)[0]

    def classify_cluster(self, points: np.ndarray, normals: np.ndarray | None = None,
                         colours: np.ndarray | None = None) -> tuple[str, float] | None:
        """``(category, confidence)`` of one cluster, or None when it is rejected or has too few normals.

        ``points`` and ``normals`` (N, 3) must be in the observer floor frame (origin at the camera, y down):
        the shape descriptor needs to know which way is up.  ``colours`` (N, 3) RGB when the cloud has them.
        """
        self._check_fitted()
        try:
            vector = self.cluster_descriptor(points, normals, colours)
        except ValueError:  # fewer than 2 points with a normal
            return None
        if not np.isfinite(vector[:GEOMETRY_LENGTH]).all():
            return None
        labels, confidences = self.predict_with_confidence(vector[None, :])
        if labels[0] is None:
            return None
        return str(labels[0]), float(confidences[0])

    __call__ = classify_cluster

    @property
    def settings(self) -> FeatureSettings:
        return self.feature_settings or DEFAULT_FEATURE_SETTINGS

    @property
    def uses_colour(self) -> bool:
        """Whether the model has an SVC over colour (it was trained on views with colour)."""
        self._check_fitted()
        return bool(self.colour_)

    def cluster_descriptor(self, points: np.ndarray, normals: np.ndarray | None = None,
                           colours: np.ndarray | None = None) -> np.ndarray:
        """The descriptor of one floor-frame cluster as this model computes it: thinned to ``voxel``, normals
        estimated (radius ``settings.normal_radius``, towards the camera at the origin) unless given, colour
        columns NaN without ``colours``."""
        return cluster_descriptor(points, normals, self.settings, self.voxel, colours)

    # --- the model file ----------------------------------------------------------------------------------

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the model file (see the module docstring); float32 features keep it small. A model with a
        :attr:`fallback` stage writes it into the same file under ``fallback.``-prefixed entries, its
        training rows that are the first stage's stored once (``fallback.shared``)."""
        self._check_fitted()
        entries = self._entries()
        if self.fallback is not None:
            self._check_fallback(self.fallback)
            fallback = self.fallback._entries()
            shared, own = _shared_rows(fallback.pop("features"), entries["features"])
            fallback |= {"shared": shared, "features": own}
            entries |= {f"{FALLBACK_PREFIX}{key}": value for key, value in fallback.items()}
        path = Path(path)
        with open(path, "wb") as out:  # an open file keeps numpy from appending ".npz" to the name
            np.savez_compressed(out, **entries)

    def _entries(self) -> dict[str, np.ndarray]:
        """This stage's entries of a model file: features, labels, settings, categories and the SVCs."""
        settings = {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "C": self.C_,
            "gamma": self.gamma_,
            "geometry_C": self.geometry_C_,
            "geometry_gamma": self.geometry_gamma_,
            "colour": bool(self.colour_),
            "C_grid": [float(c) for c in self.C_grid],
            "gamma_grid": [float(g) for g in self.gamma_grid],
            "cv": int(self.cv),
            "threshold": float(self.threshold),
            "shape_weight": float(self.shape_weight),
            "colour_weight": float(self.colour_weight),
            "voxel": None if not self.voxel else float(self.voxel),
            "random_state": int(self.random_state),
            "size_settings": vars(self.size_settings),
            "feature_settings": self.settings.to_dict(),
            "descriptor": {"vfh_grsd": FEATURE_LENGTH, "shape": SHAPE_LENGTH, "colour": COLOUR_LENGTH,
                           "frame": "observer floor frame"},
            "classes": [str(c) for c in self.classes_],
            "cv_accuracy": getattr(self, "cv_accuracy_", None),
            "geometry_cv_accuracy": getattr(self, "geometry_cv_accuracy_", None),
            "cv_confusion": None if getattr(self, "cv_confusion_", None) is None
            else self.cv_confusion_.tolist(),
            # The libraries that fitted the SVCs: a loaded model re-saved keeps those of its file.
            "fitted_with": getattr(self, "fitted_with_", None) or _library_versions(),
        }
        if self.fallback is not None:
            settings["fallback"] = [str(c) for c in self.fallback.classes_]
        svcs = {"geometry_svc": self.geometry_svc()} | ({"colour_svc": self.svc_} if self.colour_ else {})
        arrays = {f"{name}.{key}": value for name, svc in svcs.items() for key, value in svc.arrays().items()}
        return {"features": self.training_features_.astype(np.float32),
                "labels": np.asarray(self.training_labels_, dtype=str),
                "settings": np.asarray(json.dumps(settings)),
                "categories": np.asarray(json.dumps(self.category_info, sort_keys=True)), **arrays}

    def _check_fallback(self, fallback: Any) -> None:
        """A fallback stage must be a fitted model without a fallback of its own that describes clusters as
        this one does (the same feature settings and voxel: one descriptor a cluster serves both)."""
        if not isinstance(fallback, CategoryClassifier):
            raise TypeError(f"a fallback stage is a CategoryClassifier, not {type(fallback).__name__}")
        fallback._check_fitted()
        if fallback is self or fallback.fallback is not None:
            raise ValueError("a fallback stage cannot have a fallback stage of its own")
        if fallback.settings != self.settings or (fallback.voxel or None) != (self.voxel or None):
            raise ValueError("the fallback stage describes clusters with other feature settings or voxel than "
                             "the first stage")

    def with_fallback(self, fallback: CategoryClassifier | None) -> CategoryClassifier:
        """This model with ``fallback`` as its second stage (None: without one), checked; returns self."""
        if fallback is not None:
            self._check_fallback(fallback)
        self.fallback = fallback
        return self

    @classmethod
    def load(cls, path: str | os.PathLike[str], threshold: float | None = None) -> CategoryClassifier:
        """Read a model file: its fitted SVCs as stored (nothing is fitted; tens of milliseconds), and its
        fallback stage when it has one (format version 4).  ``threshold`` overrides the stored rejection
        threshold of the first stage.  Files of versions 1 and 2 hold no fitted SVCs: theirs are refitted
        with the stored C and gamma (deterministic, a second or two each), and ``notes_`` says how to
        convert the file once (``qsn3d train --convert OLD -o NEW``).  Version 1 files (before colour) load
        as models without colour.  Files of versions 1-3 have no fallback stage."""
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as archive:
                entries = _stage_entries(archive, "")
                fallback_entries = (_stage_entries(archive, FALLBACK_PREFIX)
                                    if f"{FALLBACK_PREFIX}settings" in archive.files else None)
                shared = (np.asarray(archive[f"{FALLBACK_PREFIX}shared"]) if fallback_entries is not None
                          else None)
        except FileNotFoundError:
            raise ModelFormatError(f"{path}: no such model file") from None
        except (OSError, ValueError, KeyError, json.JSONDecodeError) as error:
            raise ModelFormatError(f"{path}: not a qsn3d category model ({type(error).__name__}: {error})") from None
        model = cls._from_entries(path, entries, threshold)
        if fallback_entries is not None:
            if model.format_version_ < 4:
                raise ModelFormatError(f"{path}: damaged model file (a fallback stage in a version "
                                       f"{model.format_version_} file)")
            try:
                fallback_entries["features"] = _unshared_rows(shared, fallback_entries["features"],
                                                              entries["features"])
            except ValueError as error:
                raise ModelFormatError(f"{path}: damaged model file (fallback stage: {error})") from None
            fallback = cls._from_entries(path, fallback_entries, None, stage="fallback stage: ")
            if fallback.format_version_ < 3:
                raise ModelFormatError(f"{path}: damaged model file (a fallback stage without fitted SVCs)")
            try:
                model.with_fallback(fallback)
            except ValueError as error:
                raise ModelFormatError(f"{path}: damaged model file ({error})") from None
        return model

    @classmethod
    def _from_entries(cls, path: Path, entries: dict[str, Any], threshold: float | None,
                      stage: str = "") -> CategoryClassifier:
        """One stage of a model file from its entries (:func:`_stage_entries`)."""
        settings, features_matrix, labels = entries["settings"], entries["features"], entries["labels"]
        svc_arrays, categories = entries["svcs"], entries["categories"]
        if not isinstance(settings, dict) or settings.get("format") != FORMAT:
            raise ModelFormatError(f"{path}: not a qsn3d category model")
        version = settings.get("format_version")
        if version not in READABLE_VERSIONS:
            raise ModelFormatError(f"{path}: model format version {version} is not supported (this qsn3d "
                                   f"reads versions {', '.join(map(str, READABLE_VERSIONS))})")
        try:
            if version == 1 and features_matrix.ndim == 2 and features_matrix.shape[1] == GEOMETRY_LENGTH:
                features_matrix = _colourless(features_matrix)
            model = cls(C_grid=tuple(settings["C_grid"]), gamma_grid=tuple(settings["gamma_grid"]),
                        cv=int(settings["cv"]),
                        threshold=float(settings["threshold"] if threshold is None else threshold),
                        shape_weight=float(settings["shape_weight"]),
                        colour_weight=float(settings.get("colour_weight", 2.0)),
                        voxel=None if settings.get("voxel") is None else float(settings["voxel"]),
                        feature_settings=FeatureSettings.from_dict(settings["feature_settings"]),
                        random_state=int(settings["random_state"]),
                        size_settings=SizeRangeSettings(**settings.get("size_settings", {})))
            model.C_, model.gamma_ = float(settings["C"]), float(settings["gamma"])
            model.geometry_C_ = float(settings.get("geometry_C", model.C_))
            model.geometry_gamma_ = float(settings.get("geometry_gamma", model.gamma_))
            model.colour_ = bool(settings.get("colour", False))
            checked_features, checked_labels = cls._checked_training_set(features_matrix, labels)
            if model.colour_ and not _trainable(checked_labels, _has_colour(checked_features)):
                raise ValueError("it says it has colour, but its views have too little of it")
            if version >= 3:
                needed = ("geometry_svc", "colour_svc") if model.colour_ else ("geometry_svc",)
                missing = [name for name in needed if len(svc_arrays[name]) != len(_SVC_ARRAYS)]
                if missing:
                    raise ValueError(f"no complete {' and '.join(missing)} arrays")
                svcs = {name: FittedSVC.from_arrays(svc_arrays[name], checked_features) for name in needed}
                if any(len(svc.n_support) != len(np.unique(checked_labels)) for svc in svcs.values()):
                    raise ValueError("an SVC has other classes than the training set")
            # Sizes stored are kept; a file without them (written before sizes were learnt) gets them from
            # its training views, as fit() would have (tens of milliseconds: not when every category has them).
            info = _checked_category_info(categories)
            if any(str(category) != CLUTTER and not isinstance(info.get(str(category), {}).get("size"), dict)
                   for category in np.unique(checked_labels)):
                info = _with_sizes(info, size_ranges(checked_features, checked_labels, model.size_settings),
                                   replace=False)
            model.category_info = info
        except (KeyError, TypeError, ValueError) as error:
            raise ModelFormatError(f"{path}: damaged model file ({stage}{error})") from None
        model.format_version_ = int(version)
        model.cv_accuracy_ = settings.get("cv_accuracy")
        model.geometry_cv_accuracy_ = settings.get("geometry_cv_accuracy")
        if isinstance(settings.get("fitted_with"), dict) and version >= 3:
            model.fitted_with_ = settings["fitted_with"]
        confusion = settings.get("cv_confusion")
        model.notes_ = []
        if version >= 3:
            model.training_features_, model.training_labels_ = checked_features, checked_labels
            model.classes_ = np.unique(checked_labels)
            model._geometry_svc = svcs["geometry_svc"]
            model.svc_ = svcs["colour_svc"] if model.colour_ else model._geometry_svc
        else:
            model._fit_final(checked_features, checked_labels)
            model.notes_.append(f"{path} is a version {version} model file, whose SVCs are refitted at each load "
                                f"(seconds); convert it once: qsn3d train --convert {path} -o NEW.npz")
        model.cv_confusion_ = None if confusion is None else np.asarray(confusion, dtype=int)
        return model

    @classmethod
    def convert(cls, old: str | os.PathLike[str], new: str | os.PathLike[str]) -> CategoryClassifier:
        """Rewrite a model file of an older format version in the present one: the SVCs the old file's
        settings give, fitted once and stored (predictions unchanged; a fallback stage kept)."""
        model = cls.load(old)
        model.save(new)
        return model

    def describe(self) -> dict[str, Any]:
        """A summary for people: classes, C, gamma, threshold, training size and cross-validated accuracy,
        and the same of the fallback stage (``fallback``, None without one)."""
        self._check_fitted()
        counts = dict(zip(*np.unique(self.training_labels_, return_counts=True), strict=True))
        return {"classes": [str(c) for c in self.classes_], "C": self.C_, "gamma": self.gamma_,
                "threshold": self.threshold, "views": {str(k): int(v) for k, v in counts.items()},
                "cv_accuracy": getattr(self, "cv_accuracy_", None),
                "fallback": None if self.fallback is None else self.fallback.describe()}


def _library_versions() -> dict[str, str]:
    """The versions of the libraries that fit a model's SVCs (recorded in its file)."""
    import scipy
    import sklearn

    return {"numpy": np.__version__, "scipy": scipy.__version__, "scikit-learn": sklearn.__version__}


def _stage_entries(archive: Any, prefix: str) -> dict[str, Any]:
    """The entries of one stage of a model file (``prefix`` "" or :data:`FALLBACK_PREFIX`), read."""
    svcs = {name: {key: archive[f"{prefix}{name}.{key}"] for key in _SVC_ARRAYS
                   if f"{prefix}{name}.{key}" in archive.files}
            for name in ("colour_svc", "geometry_svc")}
    return {"settings": json.loads(str(archive[f"{prefix}settings"][()])),
            "features": _stored_features(archive[f"{prefix}features"]),
            "labels": np.asarray(archive[f"{prefix}labels"], dtype=str), "svcs": svcs,
            "categories": (json.loads(str(archive[f"{prefix}categories"][()]))
                           if f"{prefix}categories" in archive.files else {})}


def _stored_features(stored: np.ndarray) -> np.ndarray:
    """A model file's training rows: float32 ones as they are (the training set is rounded to float32 anyway,
    :meth:`CategoryClassifier._checked_training_set`: no float64 copy to round back), others as float64."""
    return stored if stored.dtype == np.float32 else np.asarray(stored, dtype=np.float64)


def _shared_rows(rows: np.ndarray, first: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(shared (n,) int32, own (k, d) float32)`` of a fallback stage's training rows (float32): for each
    row, the first stage's row (of ``first``) with the same bits, or -1; the rows with -1, in order. A
    fallback trained with the first stage's views (``--with-bundled``) so stores them once."""
    rows, first = np.ascontiguousarray(rows, dtype=np.float32), np.ascontiguousarray(first, dtype=np.float32)
    index: dict[bytes, int] = {}
    if first.ndim == 2 and first.shape[1:] == rows.shape[1:]:
        for i, row in enumerate(first):
            index.setdefault(row.tobytes(), i)
    shared = np.array([index.get(row.tobytes(), -1) for row in rows], dtype=np.int32)
    return shared, rows[shared < 0]


def _unshared_rows(shared: np.ndarray, own: np.ndarray, first: np.ndarray) -> np.ndarray:
    """A fallback stage's training rows from :func:`_shared_rows`' arrays and the first stage's rows."""
    shared, own = np.asarray(shared), np.asarray(own, dtype=np.float64)
    if shared.ndim != 1 or not np.issubdtype(shared.dtype, np.integer) or (len(shared) and shared.max() >= len(first)):
        raise ValueError("its shared rows are not rows of the first stage")
    mine = shared < 0
    if own.ndim != 2 or len(own) != int(mine.sum()) or (len(own) and own.shape[1] != first.shape[1]):
        raise ValueError("its own rows do not match its shared rows")
    out = np.empty((len(shared), first.shape[1]))
    out[~mine] = first[shared[~mine]]
    out[mine] = own
    return out


def _colourless(geometry: np.ndarray) -> np.ndarray:
    """(n, GEOMETRY_LENGTH) descriptors as full descriptors whose colour columns are NaN (no colour)."""
    return np.hstack([geometry, np.full((len(geometry), COLOUR_LENGTH), np.nan)])


def _has_colour(features_matrix: np.ndarray) -> np.ndarray:
    """(n,) bool: which descriptors have their colour columns."""
    return np.isfinite(features_matrix[:, GEOMETRY_LENGTH:]).all(axis=1)


def _trainable(labels: np.ndarray, coloured: np.ndarray) -> bool:
    """Whether the coloured views alone can train an SVC: every category with at least 2 of them."""
    if not coloured.any():
        return False
    counts = dict(zip(*np.unique(labels[coloured], return_counts=True), strict=True))
    return all(counts.get(label, 0) >= 2 for label in np.unique(labels))


def _confusion(truth: np.ndarray, predicted: np.ndarray, classes: np.ndarray) -> np.ndarray:
    """(k, k) counts: row = true class, column = predicted class, in ``classes`` order."""
    index = {label: i for i, label in enumerate(classes)}
    matrix = np.zeros((len(classes), len(classes)), dtype=int)
    np.add.at(matrix, ([index[t] for t in truth], [index[p] for p in predicted]), 1)
    return matrix


def confusion_matrix(truth: Sequence[Any], predicted: Sequence[Any], classes: Sequence[Any]) -> np.ndarray:
    """Public helper for reports: counts with rows = truth, columns = prediction; unknown labels skipped."""
    index = {label: i for i, label in enumerate(classes)}
    matrix = np.zeros((len(classes), len(classes)), dtype=int)
    for t, p in zip(truth, predicted, strict=True):
        if t in index and p in index:
            matrix[index[t], index[p]] += 1
    return matrix


def format_confusion(matrix: np.ndarray, classes: Sequence[str], extra_columns: Sequence[str] = ()) -> str:
    """The confusion matrix as an aligned text table (rows: truth, columns: prediction)."""
    names = [str(c) for c in classes] + list(extra_columns)
    width = max(6, *(len(n) for n in names)) + 1
    lines = ["truth \\ predicted".ljust(width + 4) + "".join(n[:width - 1].rjust(width) for n in names)]
    for name, row in zip(classes, matrix, strict=False):
        lines.append(str(name).ljust(width + 4) + "".join(str(int(v)).rjust(width) for v in row))
    return "\n".join(lines)
