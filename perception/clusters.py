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

:func:`split_oversized` cuts a cluster no furniture can be (taller than 2.2 m, longer than 3.5 m, or with
points of a wall along 1.2 m): real far walls are often too noisy for the wall stage's planes, and the
furniture standing against them joins them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from qsn3d.perception.floor import DEPTH_NOISE_PER_M2
from qsn3d.perception.numeric import percentile, percentile_columns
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
    """(n,) int32: the connected component of each of ``n`` nodes joined by the edges ``sources[i]``-``targets[i]``,
    numbered as scipy's ``connected_components`` numbers them (by their smallest node: the component of node
    0 is 0, the next smallest node's 1, ...).

    A union-find in whole-array steps, without scipy.sparse.csgraph (whose import cost the command line a tenth
    of a second to a second): every edge between two trees hooks the root of the larger number under the
    other's (so that a node's parent never has a larger number: no cycles), then every node points straight at
    its root; the edges still between trees are taken again. Three or four rounds join the graphs of a frame,
    as quick as scipy's CSR building and search."""
    parent = np.arange(n, dtype=np.intp)
    low, high = np.minimum(sources, targets), np.maximum(sources, targets)
    while True:
        between = low != high
        if not between.all():
            low, high = np.compress(between, low), np.compress(between, high)
        if len(low) == 0:
            break
        parent[high] = low  # roots both; of repeated highs one low wins, any will do
        while True:
            grand = parent[parent]
            if np.array_equal(grand, parent):
                break
            parent = grand
        first, second = parent[low], parent[high]
        low, high = np.minimum(first, second), np.maximum(first, second)
    roots = parent == np.arange(n)
    number = np.cumsum(roots, dtype=np.int32) - 1  # a component's number: its root's rank among the roots
    return number[parent]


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
    return _grouped(labels, min_size, max_size)


def _grouped(labels: np.ndarray, min_size: int, max_size: int | None = None) -> list[np.ndarray]:
    """The indices of each label's points, for labels with ``min_size`` to ``max_size`` points, largest first
    (ties by first index)."""
    sizes = np.bincount(labels)
    keep = (sizes >= min_size) & (sizes <= (max_size if max_size is not None else len(labels)))
    order = np.argsort(labels, kind="stable")
    groups = np.split(order, np.cumsum(sizes)[:-1])
    clusters = [groups[label] for label in np.flatnonzero(keep)]
    clusters.sort(key=lambda members: (-len(members), int(members[0])))
    return clusters


def _pairs_within(points: np.ndarray, tolerance: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(first, second, squared): every pair of ``points`` at most ``tolerance`` apart, as cKDTree's
    query_pairs finds them, and their squared distances."""
    pairs = cKDTree(points).query_pairs(tolerance, output_type="ndarray")
    first, second = pairs[:, 0], pairs[:, 1]
    offsets = np.take(points, first, axis=0) - np.take(points, second, axis=0)  # np.take: quicker, the same rows
    return first, second, np.einsum("ij,ij->i", offsets, offsets)


@dataclass(frozen=True)
class SplitSettings:
    """When and how :func:`split_oversized` cuts a cluster no furniture can be (a wall with the furniture
    standing against it, pieces of furniture joined by a bridge) into pieces."""

    max_height: float = 2.2  # metres above the floor: a cluster reaching higher (98th percentile) is cut ...
    max_footprint: float = 3.5  # ... and so is one whose footprint is longer than this either way (2nd-98th)
    wall_length: float | None = 1.2  # metres: ... and so is one whose wall points (below) span this, if not None
    wall_height: float = 1.9  # metres above the floor: floor cells holding points this high are a wall's ...
    top_height: float = 1.3  # metres: so are those holding points this high that rise out of the view ...
    view_margin_deg: float = 2.0  # ... (within this of the top of what was seen in their direction)
    wall_points: int = 3  # ... when they hold at least this many such points;
    wall_margin: float = 0.05  # metres: and the points this close to them (what stands flush against a wall) ...
    wall_noise_sigmas: float = 2.5  # ... or this many deviations of the depth noise at their range, if more
    min_points: int = 300  # points, at least, in a piece (a piece of furniture a few metres away has thousands)
    max_base: float = 0.5  # metres above the floor: a piece whose base (5th percentile) is higher floats ...
    min_protrusion: float = 0.2  # metres: a piece that stands out less from the wall cells is part of the wall ...
    protrusion_percentile: float = 50.0  # ... at this percentile of its points' distances from them
    cell: float = 0.05  # metres: side of the floor-plane cells
    opening: int = 1  # cells: radius of the opening that cuts the bridges of a still too long footprint


def _too_big(points_floor: np.ndarray, camera_height: float, settings: SplitSettings) -> bool:
    heights = camera_height - points_floor[:, 1]
    low, high = percentile_columns(points_floor[:, [0, 2]], [2, 98])
    return bool(percentile(heights, 98) > settings.max_height or (high - low).max() > settings.max_footprint)


def _long(points_floor: np.ndarray, settings: SplitSettings) -> bool:
    """Whether ``points_floor`` (the high points of a cluster) span ``wall_length`` along the floor (2nd-98th)."""
    if len(points_floor) < settings.wall_points or settings.wall_length is None:
        return False
    low, high = percentile_columns(points_floor[:, [0, 2]], [2, 98])
    return bool(np.hypot(*(high - low)) >= settings.wall_length)


def _floor_cells(points_floor: np.ndarray, cell: float, margin: int) -> tuple[np.ndarray, np.ndarray]:
    """(cell (M,2) int grid coordinates of each point in x, z with ``margin`` empty cells around, grid shape)."""
    coords = np.floor(points_floor[:, [0, 2]] / cell).astype(np.int64)
    coords -= coords.min(axis=0) - margin
    return coords, coords.max(axis=0) + 1 + margin


def _distance_to(cells: np.ndarray) -> np.ndarray:
    """(H, W) float64: the Euclidean distance (in cells) from each cell of a 2-D grid to the nearest True cell
    of ``cells`` (which must have one), as ``scipy.ndimage.distance_transform_edt(~cells)`` gives it: the
    square root of the smallest di² + dj², exact. Down each column, the rows to the nearest True cell; then
    along each row the smallest sum of those squared and the squared column offsets, offset by offset, until
    no farther offset can be nearer."""
    height, width = cells.shape
    far = height + width  # farther than any cell of the grid (a column with no True cell)
    rows = np.arange(height)[:, None]
    above = np.maximum.accumulate(np.where(cells, rows, -far), axis=0)
    below = np.minimum.accumulate(np.where(cells, rows, height + far)[::-1], axis=0)[::-1]
    column_squared = np.minimum(rows - above, below - rows).astype(np.int64) ** 2
    squared = column_squared.copy()
    for offset in range(1, width):
        step = offset * offset
        if step >= squared.max():
            break
        np.minimum(squared[:, offset:], column_squared[:, :-offset] + step, out=squared[:, offset:])
        np.minimum(squared[:, :-offset], column_squared[:, offset:] + step, out=squared[:, :-offset])
    return np.sqrt(squared.astype(np.float64))


def _shifted_any(cells: np.ndarray, radius: int) -> np.ndarray:
    """``cells`` (2-D bool) dilated by the square of side 2·radius + 1, cells outside the grid False (as
    ``scipy.ndimage.binary_dilation`` with a square of ones)."""
    height, width = cells.shape
    padded = np.zeros((height + 2 * radius, width + 2 * radius), dtype=bool)
    padded[radius:radius + height, radius:radius + width] = cells
    out = np.zeros_like(cells)
    for di in range(2 * radius + 1):
        for dj in range(2 * radius + 1):
            out |= padded[di:di + height, dj:dj + width]
    return out


def _shifted_all(cells: np.ndarray, radius: int) -> np.ndarray:
    """``cells`` (2-D bool) eroded by the square of side 2·radius + 1, cells outside the grid False (as
    ``scipy.ndimage.binary_erosion`` with a square of ones and its default border)."""
    height, width = cells.shape
    padded = np.zeros((height + 2 * radius, width + 2 * radius), dtype=bool)
    padded[radius:radius + height, radius:radius + width] = cells
    out = cells.copy()
    for di in range(2 * radius + 1):
        for dj in range(2 * radius + 1):
            out &= padded[di:di + height, dj:dj + width]
    return out


def _label_8(cells: np.ndarray) -> tuple[np.ndarray, int]:
    """(labels (H, W) int32, count): the 8-connected patches of ``cells`` (2-D bool) numbered 1, 2, ... in the
    order their first cell comes row by row, 0 elsewhere, as ``scipy.ndimage.label(cells, np.ones((3, 3)))``."""
    height, width = cells.shape
    padded = np.zeros((height + 2, width + 2), dtype=bool)
    padded[1:-1, 1:-1] = cells
    flat = padded.ravel()
    where = np.flatnonzero(flat)  # row by row
    node = np.full(len(flat), -1, dtype=np.int64)
    node[where] = np.arange(len(where))
    sources, targets = [], []
    for offset in (1, width + 1, width + 2, width + 3):  # right, and the three below: each pair once
        linked = flat[where + offset]
        sources.append(np.flatnonzero(linked))
        targets.append(node[where[linked] + offset])
    patch = _components(len(where), np.concatenate(sources), np.concatenate(targets))  # by first cell already
    labels = np.zeros(len(flat), dtype=np.int32)
    labels[where] = patch + 1
    return labels.reshape(height + 2, width + 2)[1:-1, 1:-1].copy(), int(patch.max()) + 1 if len(where) else 0


def split_oversized(
    points_floor: np.ndarray,
    clusters: list[np.ndarray],
    camera_height: float,
    settings: SplitSettings | None = None,
    *,
    tolerance: float = 0.03,
    min_size: int = 50,
    range_knee: float | None = 1.3,
) -> list[np.ndarray]:
    """``clusters`` (indices into observer-floor-frame ``points_floor``) with each one that no furniture can
    be — reaching above ``max_height`` or with a footprint longer than ``max_footprint`` — replaced by its
    pieces, largest first.  Other clusters are kept as they are.  Such a cluster is cut in two steps:

    1. walls: the floor-plane cells (side ``cell``) holding ``wall_points`` points above ``wall_height`` are
       a wall's (a wall rises above the furniture), and so are those holding ``wall_points`` points above
       ``top_height`` that rise out of the view (within ``view_margin_deg`` of the top of what was seen in
       their direction: a camera looking down sees a far wall only up to its knees).  The points in cells
       within ``wall_margin`` of them, or within ``wall_noise_sigmas`` deviations of the Kinect's depth
       noise at their range (k·r², which spreads a far wall's points across the floor plane), are dropped,
       and the rest is clustered again (:func:`euclidean_clusters`, ``tolerance``, ``min_size``,
       ``range_knee``).  A piece that stands out less than ``min_protrusion`` from the wall cells (at the
       ``protrusion_percentile`` of its points: a moulding, a lamp's foot under its shade) is the wall's and
       is dropped too.  A piece whose base (5th percentile of height) is above ``max_base`` floats: it joins
       the standing piece it is mostly above (a chair's seat over its base, cut from it with the wall) or,
       above none, is dropped (a shelf, a sill, wall between the cells cut out);
    2. bridges: a piece whose footprint is still longer than ``max_footprint`` is cut where its floor-plane
       occupancy is thin: the occupied cells are opened (eroded, then dilated, by a square of radius
       ``opening``), each 8-connected component of what remains is a piece, and the points of the cells
       the opening removed are dropped.

    Pieces of fewer than ``min_size`` or ``min_points`` points are dropped.  A cluster no furniture can be
    of which no piece is left (a lone column, a wall piece) is kept whole, for the plausibility rules to set
    aside with their reason."""
    settings = settings or SplitSettings()
    kept: list[np.ndarray] = []
    if not clusters:
        return kept
    # Each point's elevation above the camera's horizontal plane, and how far below the top of what was seen
    # in its direction (1° bins of azimuth: a rolled camera's top row is higher on one side).
    horizontal = np.hypot(points_floor[:, 0], points_floor[:, 2])
    elevation = np.degrees(np.arctan2(-points_floor[:, 1], horizontal))
    azimuth = np.floor(np.degrees(np.arctan2(points_floor[:, 0], points_floor[:, 2]))).astype(np.int64) + 180
    top = np.full(361, -90.0)
    np.maximum.at(top, azimuth, elevation)
    below_top = top[azimuth] - elevation
    for members in clusters:
        cluster_points = np.take(points_floor, members, axis=0)
        heights = camera_height - cluster_points[:, 1]
        rising = (heights > settings.top_height) & (below_top[members] <= settings.view_margin_deg)
        high = (heights > settings.wall_height) | rising
        if (not _too_big(cluster_points, camera_height, settings)
                and not _long(np.compress(high, cluster_points, axis=0), settings)):
            kept.append(members)
            continue
        coords, shape = _floor_cells(cluster_points, settings.cell, 1)
        counts = np.zeros(shape, dtype=np.int64)
        np.add.at(counts, (coords[high, 0], coords[high, 1]), 1)
        wall = counts >= settings.wall_points
        if wall.any():
            # Distance of each cell's centre to the nearest wall cell's centre, in metres.
            distance = _distance_to(wall) * settings.cell
            ranges = np.hypot(cluster_points[:, 0], cluster_points[:, 2])
            margin = np.maximum(settings.wall_margin, settings.wall_noise_sigmas * DEPTH_NOISE_PER_M2 * ranges**2)
            from_wall = distance[coords[:, 0], coords[:, 1]]
            rest = np.flatnonzero(from_wall > margin)
        else:
            from_wall = np.full(len(members), 1e9)  # no wall: every point stands out
            rest = np.arange(len(members))
        pieces = euclidean_clusters(np.take(cluster_points, rest, axis=0), tolerance,
                                    max(min_size, settings.min_points), range_knee=range_knee)
        standing, floating = [], []
        for piece in pieces:
            piece = rest[piece]
            if percentile(from_wall[piece], settings.protrusion_percentile) < settings.min_protrusion:
                continue  # a moulding, a door frame, a picture: the wall's, not furniture against it
            base = camera_height - percentile(cluster_points[piece, 1], 95)
            (floating if base > settings.max_base else standing).append(piece)
        standing = _with_floating(coords, shape, standing, floating)
        if not standing and _too_big(cluster_points, camera_height, settings):
            # Nothing of it stands out: kept whole, so that what no furniture can be is set aside with its
            # reason (the knowledge base's plausibility rules) instead of vanishing.
            kept.append(members)
            continue
        for piece in standing:
            if not _too_big(np.take(cluster_points, piece, axis=0), camera_height, settings) or settings.opening <= 0:
                kept.append(members[piece])
                continue
            kept.extend(members[piece[part]] for part in _opened_parts(np.take(cluster_points, piece, axis=0), settings,
                                                                          max(min_size, settings.min_points)))
    kept.sort(key=lambda members: (-len(members), int(members[0])))
    return kept


def _with_floating(coords: np.ndarray, shape: np.ndarray, standing: list[np.ndarray],
                   floating: list[np.ndarray]) -> list[np.ndarray]:
    """``standing`` pieces (indices into the rows of ``coords``, their floor cells) each with the ``floating``
    pieces above its footprint (cells within one of its own; each joins the one it overlaps most: a chair's
    seat and back over its base); floating pieces over none are dropped."""
    if not floating or not standing:
        return standing
    owner = np.full(tuple(shape), -1, dtype=np.int64)
    for index, piece in enumerate(standing):
        cells = np.zeros(tuple(shape), dtype=bool)
        cells[coords[piece, 0], coords[piece, 1]] = True
        owner[_shifted_any(cells, 1)] = index
    joined = [[piece] for piece in standing]
    for piece in floating:
        under = owner[coords[piece, 0], coords[piece, 1]]
        under = under[under >= 0]
        if len(under) >= 0.5 * len(piece):  # over a standing piece, mostly
            joined[int(np.bincount(under).argmax())].append(piece)
    return [np.concatenate(parts) for parts in joined]


def _opened_parts(points_floor: np.ndarray, settings: SplitSettings, min_size: int) -> list[np.ndarray]:
    coords, shape = _floor_cells(points_floor, settings.cell, settings.opening + 1)
    occupied = np.zeros(shape, dtype=bool)
    occupied[coords[:, 0], coords[:, 1]] = True
    opened = _shifted_any(_shifted_all(occupied, settings.opening), settings.opening)
    labels, _ = _label_8(opened)
    point_labels = labels[coords[:, 0], coords[:, 1]]
    order = np.argsort(point_labels, kind="stable")
    sizes = np.bincount(point_labels)
    groups = np.split(order, np.cumsum(sizes)[:-1])
    return [groups[label] for label in range(1, len(sizes)) if sizes[label] >= min_size]


@dataclass(frozen=True)
class DebrisSettings:
    """What :func:`floor_debris` takes for points of the floor that the floor stage left (carpet, noise)."""

    height: float = 0.06  # metres above the floor: points this low ...
    rise: float = 0.04  # ... in floor cells where nothing rises this much higher, a patch of them ...
    reach: float = 0.3  # ... reaching farther than this (metres) from every cell where something does, are debris
    cell: float = 0.05  # metres: side of the floor-plane cells


def floor_debris(points_floor: np.ndarray, camera_height: float, settings: DebrisSettings | None = None,
                 ) -> np.ndarray:
    """(N,) bool: the points of observer-floor-frame ``points_floor`` that are floor debris.  A floor-plane
    cell (side ``cell``) is low when all its points are within ``height`` of the floor and none is ``height +
    rise`` above it; a patch of low cells (8-connected) that reaches farther than ``reach`` from every cell
    that is not low is debris, all its points.

    A real floor (a carpet's pile, the floor plane's fit a fraction of a degree off, depth noise at a few
    metres) leaves a skin of points just above the floor stage's band.  Furniture rises out of its cells or
    has its low parts next to cells that rise (the feet of a pedestal table around its column, a castor under
    its arm); a skin spreads along the floor.  It joins pieces of furniture standing apart into one cluster (a
    chest and the far end of a sideboard along the same wall) and stretches a cluster's footprint (an
    armchair seen from behind 0.86 m deep); nothing that low is furniture."""
    settings = settings or DebrisSettings()
    if len(points_floor) == 0:
        return np.zeros(0, dtype=bool)
    heights = camera_height - points_floor[:, 1]
    if not (heights < settings.height).any():
        return np.zeros(len(points_floor), dtype=bool)
    coords, shape = _floor_cells(points_floor, settings.cell, 1)
    occupied = np.zeros(tuple(shape), dtype=bool)
    occupied[coords[:, 0], coords[:, 1]] = True
    highest = np.full(tuple(shape), -np.inf)
    np.maximum.at(highest, (coords[:, 0], coords[:, 1]), heights)
    low = occupied & (highest < settings.height)
    standing = occupied & ~low & (highest >= settings.height + settings.rise)
    if not standing.any():
        return low[coords[:, 0], coords[:, 1]]
    distance = _distance_to(standing) * settings.cell
    patches, count = _label_8(low)
    if count == 0:
        return np.zeros(len(points_floor), dtype=bool)
    reach = np.full(count + 1, -np.inf)  # the farthest cell of each patch
    np.maximum.at(reach, patches.ravel(), distance.ravel())
    debris = np.zeros(count + 1, dtype=bool)
    debris[1:] = reach[1:] > settings.reach
    return debris[patches[coords[:, 0], coords[:, 1]]]


@dataclass(frozen=True)
class WeakLinkSettings:
    """When :func:`split_weak_links` cuts a cluster that pieces of furniture standing apart make together."""

    tolerances: tuple[float, ...] = (0.02, 0.015)  # metres: the tighter neighbour distances tried, in turn
    min_points: int = 300  # points, at least, in a piece of furniture ...
    min_extent: float = 0.15  # metres: ... its footprint this long both ways (not a leg, not a rail) ...
    min_height: float = 0.2  # metres: ... and rising this much (not a patch of floor or a shelf's edge)
    max_shared: float = 0.3  # a piece with more of its footprint's cells than this on another's stands on it
    cell: float = 0.05  # metres: side of the floor-plane cells of the footprints
    max_points: int = 60_000  # a cluster with more points is left to split_oversized (a wall)
    skin_top: float = 0.1  # metres: a piece left over whose top is lower is floor skin, dropped


def _footprint_cells(points_floor: np.ndarray, cell: float) -> set[tuple[int, int]]:
    """The floor cells (i, j) holding points. The distinct cells by one integer key per cell (np.unique over
    (N, 2) rows sorts them as records, several times slower)."""
    coords = np.floor(points_floor[:, [0, 2]] / cell).astype(np.int64)
    if len(coords) == 0:
        return set()
    low_i, low_j = int(coords[:, 0].min()), int(coords[:, 1].min())
    width = int(coords[:, 1].max()) - low_j + 1
    keys = np.unique((coords[:, 0] - low_i) * width + (coords[:, 1] - low_j))
    return set(zip((keys // width + low_i).tolist(), (keys % width + low_j).tolist(), strict=True))


def _dilated(cells: set[tuple[int, int]]) -> set[tuple[int, int]]:
    return {(i + di, j + dj) for i, j in cells for di in (-1, 0, 1) for dj in (-1, 0, 1)}


def split_weak_links(
    points_floor: np.ndarray,
    clusters: list[np.ndarray],
    camera_height: float,
    settings: WeakLinkSettings | None = None,
    *,
    range_knee: float | None = 1.3,
) -> list[np.ndarray]:
    """``clusters`` (indices into observer-floor-frame ``points_floor``) with each one that is several pieces
    of furniture held together by weak links replaced by those pieces, largest first.

    Clustering joins what a chain of points within the tolerance joins, and real frames have such chains
    between furniture standing close: flying pixels at a depth edge, an arm over a side table, a cushion
    touching a coffee table.  A cluster is clustered again with each of ``tolerances`` in turn (exactly:
    the k-d tree method, with ``range_knee``); when it falls apart into two or more pieces of furniture
    size — ``min_points`` points, a footprint ``min_extent`` long both ways, ``min_height`` from their lowest
    to their highest point — that do not stand on each other (a piece with more than ``max_shared`` of its
    floor cells on or next to another's is the same object: a chair's seat over its base), it is cut: every
    point of it goes to the piece nearest to it (legs, arms and the links themselves included), pieces
    standing on each other as one.  Other clusters are kept as they are."""
    settings = settings or WeakLinkSettings()
    kept: list[np.ndarray] = []
    for members in clusters:
        cluster_points = np.take(points_floor, members, axis=0)
        if len(members) < 2 * settings.min_points or len(members) > settings.max_points:
            kept.append(members)
            continue
        groups = None
        # One k-d tree search at the widest tolerance; each tighter one keeps the pairs within it (the same
        # components as euclidean_clusters(method="kdtree") at that tolerance, one search instead of three).
        space = range_compressed(cluster_points, range_knee) if range_knee else cluster_points
        widest = max(settings.tolerances)
        first_of, second_of, squared = _pairs_within(space, widest)
        for tolerance in settings.tolerances:
            if tolerance == widest:
                labels = _components(len(members), first_of, second_of)
            else:
                within = squared <= tolerance * tolerance  # np.compress: the pairs kept, quicker than a[mask]
                labels = _components(len(members), np.compress(within, first_of), np.compress(within, second_of))
            pieces = _grouped(labels, settings.min_points)
            big = [piece for piece in pieces if _furniture_sized(np.take(cluster_points, piece, axis=0), camera_height,
                                                                 settings)]
            if len(big) < 2:
                continue
            cells = [_footprint_cells(np.take(cluster_points, piece, axis=0), settings.cell) for piece in big]
            near = [_dilated(c) for c in cells]
            parent = list(range(len(big)))

            def root(index: int, parent: list[int] = parent) -> int:
                while parent[index] != index:
                    index = parent[index]
                return index

            for first in range(len(big)):
                for second in range(first + 1, len(big)):
                    smaller, other = (first, second) if len(cells[first]) <= len(cells[second]) else (second, first)
                    if len(cells[smaller] & near[other]) > settings.max_shared * len(cells[smaller]):
                        parent[max(root(first), root(second))] = min(root(first), root(second))
            roots = sorted({root(index) for index in range(len(big))})
            if len(roots) >= 2:
                groups = [np.concatenate([big[index] for index in range(len(big)) if root(index) == r])
                          for r in roots]
                break
        if groups is None:
            kept.append(members)
            continue
        owner = np.concatenate([np.full(len(group), g) for g, group in enumerate(groups)])
        tree = cKDTree(np.take(cluster_points, np.concatenate(groups), axis=0))
        nearest = owner[tree.query(cluster_points)[1]]
        # What is left at the tighter tolerance goes to the nearest piece, but for a patch of floor skin
        # (nothing of it above skin_top): that is no part of either.
        heights = camera_height - cluster_points[:, 1]
        # (labels: the components at the tolerance that cut it, from the loop above)
        top = np.full(labels.max() + 1, -np.inf)
        np.maximum.at(top, labels, heights)
        in_groups = np.zeros(len(members), dtype=bool)
        in_groups[np.concatenate(groups)] = True
        nearest[~in_groups & (top[labels] < settings.skin_top)] = -1
        kept.extend(members[nearest == g] for g in range(len(groups)))
    kept.sort(key=lambda members: (-len(members), int(members[0])))
    return kept


def _furniture_sized(points_floor: np.ndarray, camera_height: float, settings: WeakLinkSettings) -> bool:
    heights = camera_height - points_floor[:, 1]
    low, high = percentile(heights, [2, 98])
    if high - low < settings.min_height:
        return False
    footprint = points_floor[:, [0, 2]] - points_floor[:, [0, 2]].mean(axis=0)
    _, axes = np.linalg.eigh(footprint.T @ footprint)
    low, high = percentile_columns(footprint @ axes, [2, 98])
    return bool((high - low).min() >= settings.min_extent)
