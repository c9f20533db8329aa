"""Euclidean cluster extraction (paper, Section 4.1, step 2), like PCL's EuclideanClusterExtraction.

Two points belong to the same cluster when a chain of points joins them with every link shorter than
the tolerance; clusters outside ``[min_size, max_size]`` points are dropped.  No all-pairs distance
matrix is built, so a full frame stays within a few tens of megabytes:

* ``method="kdtree"``: exact — ``cKDTree.query_pairs`` edges and sparse connected components,
  processed in slabs along x when the cloud is large so that memory is bounded by the slab size;
* ``method="grid"`` (default, about five times faster): points are binned into cubes of side
  ``tolerance`` and face/edge/corner-adjacent occupied cubes are joined.  It never splits what the
  exact method joins; it may join points up to 2·√3·tolerance apart across a cube corner.

Kinect depth is quantised in disparity, so a surface 4 m away is a staircase of terraces 4–5 cm apart
along the viewing rays; a plain 2 cm tolerance would shatter it.  ``range_knee`` (default 1.3 m)
compresses range beyond the knee logarithmically before clustering: the tolerance along a ray grows
in proportion to range (×3 at 4 m) while across rays it grows only slowly (×1.5 at 4.5 m).  The
camera must be at the origin (true of the camera and of the observer floor frame); ``None`` turns
this off for clouds that are not single-viewpoint depth images.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree


def cell_keys(points: np.ndarray, size: float, margin: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """(keys (N,) int64, strides (3,)): a unique integer per cube of side ``size`` holding each point,
    such that the cube (i+di, j+dj, k+dk) has key ``key + di*strides[0] + dj*strides[1] + dk``, with
    ``margin`` empty cubes around the occupied box so that neighbour keys never wrap.  Computed column
    by column: numpy's axis-0 reductions over an (N,3) array are several times slower."""
    scale = 1.0 / size
    columns = [np.floor(points[:, axis] * scale).astype(np.int64) for axis in range(3)]
    lows = [int(column.min()) - margin for column in columns]
    extents = [int(column.max()) - low + 1 + margin for column, low in zip(columns, lows, strict=True)]
    keys = (columns[0] - lows[0]) * extents[1]
    keys += columns[1] - lows[1]
    keys *= extents[2]
    keys += columns[2] - lows[2]
    return keys, np.array([extents[1] * extents[2], extents[2], 1], dtype=np.int64)


def range_compressed(points: np.ndarray, knee: float) -> np.ndarray:
    """Points moved along their rays from the origin so that range r > knee becomes
    knee·(1 + ln(r/knee)); nearer points are unchanged."""
    ranges = np.sqrt(np.einsum("ij,ij->i", points, points))
    scale = np.ones_like(ranges)
    far = ranges > knee
    scale[far] = knee * (1.0 + np.log(ranges[far] / knee)) / ranges[far]
    return points * scale[:, None]


def _components(n: int, sources: np.ndarray, targets: np.ndarray) -> np.ndarray:
    graph = coo_matrix((np.ones(len(sources), dtype=np.int8), (sources, targets)), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def _grid_labels(points: np.ndarray, tolerance: float) -> np.ndarray:
    # Cubes a hair larger than the tolerance: two points exactly ``tolerance`` apart are neighbours.
    keys, strides = cell_keys(points, tolerance * (1 + 1e-9), margin=1)
    occupied, cell_of_point = np.unique(keys, return_inverse=True)
    offsets = [dx * strides[0] + dy * strides[1] + dz for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)]
    sources, targets = [], []
    for offset in (o for o in offsets if o > 0):  # each unordered neighbour pair once
        wanted = occupied + offset
        position = np.minimum(np.searchsorted(occupied, wanted), len(occupied) - 1)
        found = occupied[position] == wanted
        sources.append(np.flatnonzero(found))
        targets.append(position[found])
    cell_labels = _components(len(occupied), np.concatenate(sources), np.concatenate(targets))
    return cell_labels[cell_of_point.ravel()]


def _kdtree_labels(points: np.ndarray, tolerance: float, slab_points: int) -> np.ndarray:
    n = len(points)
    order = np.argsort(points[:, 0], kind="stable")
    xs = points[order, 0]
    forest_sources = np.zeros(0, dtype=np.int64)  # edges of a spanning forest found so far
    forest_targets = np.zeros(0, dtype=np.int64)
    for start in range(0, n, slab_points):
        stop = min(start + slab_points, n)
        reach = int(np.searchsorted(xs, xs[stop - 1] + tolerance, side="right"))
        members = order[start:reach]
        pairs = cKDTree(points[members]).query_pairs(tolerance, output_type="ndarray")
        sources = np.concatenate([forest_sources, members[pairs[:, 0]]])
        targets = np.concatenate([forest_targets, members[pairs[:, 1]]])
        if reach >= n:
            return _components(n, sources, targets)
        labels = _components(n, sources, targets)
        # Keep memory bounded: replace the edges by a star per component (point → first point).
        first = np.full(labels.max() + 1, -1, dtype=np.int64)
        first[labels[::-1]] = np.arange(n)[::-1]
        linked = np.flatnonzero(first[labels] != np.arange(n))
        forest_sources, forest_targets = linked, first[labels[linked]]
    return _components(n, forest_sources, forest_targets)


def euclidean_clusters(
    points: np.ndarray,
    tolerance: float = 0.02,
    min_size: int = 50,
    max_size: int | None = None,
    *,
    method: Literal["grid", "kdtree"] = "grid",
    range_knee: float | None = 1.3,
    slab_points: int = 100_000,
) -> list[np.ndarray]:
    """Indices into ``points`` (N,3) of each cluster, largest first (ties by first index)."""
    points = np.asarray(points, dtype=float)
    if len(points) == 0:
        return []
    if tolerance <= 0:
        raise ValueError(f"cluster tolerance must be positive, got {tolerance}")
    space = range_compressed(points, range_knee) if range_knee else points
    if method == "grid":
        labels = _grid_labels(space, tolerance)
    elif method == "kdtree":
        labels = _kdtree_labels(space, tolerance, slab_points)
    else:
        raise ValueError(f"unknown clustering method {method!r}; expected 'grid' or 'kdtree'")
    sizes = np.bincount(labels)
    keep = (sizes >= min_size) & (sizes <= (max_size if max_size is not None else len(points)))
    order = np.argsort(labels, kind="stable")
    groups = np.split(order, np.cumsum(sizes)[:-1])
    clusters = [groups[label] for label in np.flatnonzero(keep)]
    clusters.sort(key=lambda members: (-len(members), int(members[0])))
    return clusters
