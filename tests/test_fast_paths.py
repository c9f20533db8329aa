"""The quick paths of the classification and geometry stages against the plain computations they replace.

Each quick path must give the plain one's values bit for bit (the descriptors, and so the classifier's
probabilities, the facts and the narratives, must not move): the eigenpairs from six covariance columns,
the thinned cluster, the shape and colour descriptors, GRSD's voxel grid and neighbour table, the footprint's
hull candidates, and the normals' neighbour pairs. The plain versions are written out here as they were.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from qsn3d.perception import clusters as clusters_module
from qsn3d.perception import features as features_module
from qsn3d.perception import geometry as geometry_module
from qsn3d.perception.classifier import (
    _BAND,
    _BANDS,
    COLOUR_LENGTH,
    SHAPE_LENGTH,
    colour_descriptor,
    shape_descriptor,
    thinned,
)
from qsn3d.perception.features import _pairs_within, _voxel_grid, grsd
from qsn3d.perception.geometry import _hull_candidates, footprint_rectangle
from qsn3d.perception.normals import (
    estimate_normals,
    neighbour_pairs,
    smallest_eigenpairs,
    within_radius_float32,
)
from qsn3d.perception.numeric import percentile_columns
from qsn3d.perception.pipeline import HiddenBase
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import ConvexHull, cKDTree

seeds = st.integers(0, 2**32 - 1)


def same(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal to the last bit, NaN where NaN, the same signs of zero."""
    a, b = np.asarray(a), np.asarray(b)
    return (a.shape == b.shape and bool(np.array_equal(a, b, equal_nan=True))
            and bool(np.array_equal(np.signbit(a), np.signbit(b))))


def cluster(seed: int, count: int = 600, nan_rows: int = 0) -> np.ndarray:
    """A chair-sized cloud in the floor frame (y down): a seat, a back and noise, on a 1 cm grid's means."""
    rng = np.random.default_rng(seed)
    seat = np.column_stack([rng.uniform(-0.25, 0.25, count // 2), rng.normal(-0.45, 0.004, count // 2),
                            rng.uniform(-0.25, 0.25, count // 2)])
    back = np.column_stack([rng.uniform(-0.25, 0.25, count - count // 2), rng.uniform(-0.95, -0.45, count - count // 2),
                            rng.normal(0.25, 0.004, count - count // 2)])
    angle = rng.uniform(0, 2 * np.pi)  # any yaw about the vertical (y)
    turn = np.array([[np.cos(angle), 0, -np.sin(angle)], [0, 1, 0], [np.sin(angle), 0, np.cos(angle)]])
    points = np.vstack([seat, back]) @ turn.T
    points += [rng.uniform(-2, 2), 1.2, rng.uniform(1, 4)]
    points[rng.choice(len(points), nan_rows, replace=False)] = np.nan
    return points


# --- normals ---------------------------------------------------------------------------------------------

def symmetric_matrices(seed: int, kind: int, count: int = 400) -> np.ndarray:
    rng = np.random.default_rng(seed)
    if kind == 0:
        m = rng.normal(size=(count, 3, 3))
        return m + m.transpose(0, 2, 1)
    if kind in (1, 2):  # rank 1 and 2: repeated eigenvalues, the eigh fallback
        v = rng.normal(size=(count, 3, kind))
        return v @ v.transpose(0, 2, 1)
    if kind == 3:  # small integers: exact ties and zeros of either sign
        m = rng.integers(-2, 3, size=(count, 3, 3)).astype(float)
        m = m + m.transpose(0, 2, 1)
        m[m == 0] = rng.choice([0.0, -0.0], size=int((m == 0).sum()))
        return (m + m.transpose(0, 2, 1)) / 2
    return np.zeros((count, 3, 3)) if kind == 4 else np.broadcast_to(np.eye(3) * 1e-30, (count, 3, 3)).copy()


def plain_smallest_eigenpairs(covariance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """smallest_eigenpairs as normals.py had it before the six columns: the closed form on strided
    (K, 3, 3) views, near-degenerate matrices to ``np.linalg.eigh``."""
    count = len(covariance)
    scale = np.abs(covariance).reshape(count, 9).max(axis=1)
    scale[scale == 0] = 1.0
    a = covariance / scale[:, None, None]
    a00, a11, a22 = a[:, 0, 0], a[:, 1, 1], a[:, 2, 2]
    a01, a02, a12 = a[:, 0, 1], a[:, 0, 2], a[:, 1, 2]
    mean = (a00 + a11 + a22) / 3
    off_diagonal = a01 * a01 + a02 * a02 + a12 * a12
    spread = np.sqrt(((a00 - mean) ** 2 + (a11 - mean) ** 2 + (a22 - mean) ** 2 + 2 * off_diagonal) / 6)
    safe = np.where(spread > 0, spread, 1.0)
    b00, b11, b22 = (a00 - mean) / safe, (a11 - mean) / safe, (a22 - mean) / safe
    b01, b02, b12 = a01 / safe, a02 / safe, a12 / safe
    half_det = (b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02)
                + b02 * (b01 * b12 - b11 * b02)) / 2
    angle = np.arccos(np.clip(half_det, -1.0, 1.0)) / 3
    largest = mean + 2 * spread * np.cos(angle)
    smallest = mean + 2 * spread * np.cos(angle + 2 * np.pi / 3)
    middle = 3 * mean - largest - smallest
    eigenvalues = np.stack([smallest, middle, largest], axis=1)

    rows = a - smallest[:, None, None] * np.eye(3)
    crosses = np.stack([np.cross(rows[:, 0], rows[:, 1]), np.cross(rows[:, 0], rows[:, 2]),
                        np.cross(rows[:, 1], rows[:, 2])], axis=1)  # (K, 3 pairs, 3)
    lengths = np.einsum("kpi,kpi->kp", crosses, crosses)
    widest = lengths.argmax(axis=1)
    vector = crosses[np.arange(count), widest]
    length = np.sqrt(lengths[np.arange(count), widest])
    degenerate = (middle - smallest < 1e-5 * np.maximum(largest, 1e-300)) | (length == 0)
    vector /= np.where(length > 0, length, 1.0)[:, None]
    if degenerate.any():
        values, vectors = np.linalg.eigh(a[degenerate])
        eigenvalues[degenerate] = values
        vector[degenerate] = vectors[:, :, 0]
    return eigenvalues * scale[:, None], vector


@settings(max_examples=60, deadline=None)
@given(seeds, st.integers(0, 5))
def test_eigenpairs_from_six_columns_are_the_3x3_ones(seed: int, kind: int) -> None:
    covariance = symmetric_matrices(seed, kind)
    values, vectors = plain_smallest_eigenpairs(covariance)
    fast_values, fast_vectors = smallest_eigenpairs(covariance)
    assert same(fast_values, values) and same(fast_vectors, vectors)


@settings(max_examples=25, deadline=None)
@given(seeds, st.sampled_from([0.02, 0.03, 0.04]))
def test_neighbour_pairs_are_all_pairs_within_the_radius(seed: int, radius: float) -> None:
    """The k-d tree's pairs are exactly those a brute-force float32 test keeps, each once, i < j."""
    points = cluster(seed, 300)[:, [0, 1, 2]]
    first, second, offsets = neighbour_pairs(points, radius)
    single = points.astype(np.float32).astype(np.float64)
    i, j = np.triu_indices(len(points), 1)
    inside = within_radius_float32(tuple(single[j, axis] - single[i, axis] for axis in range(3)), radius)
    assert (first < second).all()
    assert set(zip(first.tolist(), second.tolist(), strict=True)) == set(zip(i[inside].tolist(), j[inside].tolist(),
                                                                             strict=True))
    assert len(first) == int(inside.sum())
    for axis in range(3):
        assert same(offsets[axis], single[second, axis] - single[first, axis])


def test_normals_face_the_viewpoint_and_skip_non_finite_rows() -> None:
    points = cluster(7, 800, nan_rows=20)
    normals, curvature = estimate_normals(points, 0.04)
    finite = np.isfinite(points).all(axis=1)
    assert np.isnan(normals[~finite]).all() and np.isnan(curvature[~finite]).all()
    good = np.isfinite(normals).all(axis=1)
    assert good.sum() > 0.9 * finite.sum()
    assert (np.einsum("ij,ij->i", -points[good], normals[good]) >= 0).all()
    whole, _ = estimate_normals(points[finite], 0.04)
    assert same(whole, normals[finite])  # the finite rows alone give the same normals


# --- the classifier's descriptors ------------------------------------------------------------------------

def plain_thinned(points: np.ndarray, normals: np.ndarray | None, voxel: float) -> tuple[np.ndarray, np.ndarray | None]:
    points = np.asarray(points, dtype=np.float64)
    keep = np.isfinite(points).all(axis=1)
    if normals is not None:
        keep &= np.isfinite(normals).all(axis=1)
        normals = normals[keep]
    points = points[keep]
    cells = np.floor(points / voxel).astype(np.int64)
    lowest = cells.min(axis=0)
    spans = cells.max(axis=0) - lowest + 1
    cells = cells - lowest
    key = (cells[:, 0] * spans[1] + cells[:, 1]) * spans[2] + cells[:, 2]
    _, first, inverse, counts = np.unique(key, return_index=True, return_inverse=True, return_counts=True)
    inverse = inverse.ravel()
    means = np.stack([np.bincount(inverse, points[:, axis], len(counts)) for axis in range(3)], axis=1)
    return means / counts[:, None], None if normals is None else normals[first]


def plain_shape_descriptor(points: np.ndarray) -> np.ndarray:
    points = np.asarray(points, dtype=np.float64)
    points = points[np.isfinite(points).all(axis=1)]
    out = np.zeros(SHAPE_LENGTH)
    if len(points) < 3:
        return out
    heights = -points[:, 1]
    top, bottom = np.percentile(heights, [99.5, 0.5])
    footprint = points[:, [0, 2]] - points[:, [0, 2]].mean(axis=0)
    _, axes = np.linalg.eigh(footprint.T @ footprint)
    along = footprint @ axes[:, ::-1]
    low, high = np.percentile(along, [2, 98], axis=0)
    out[0] = top - bottom
    out[1:3] = high - low
    band = np.clip(((top - heights) / _BAND).astype(np.int64), 0, _BANDS)
    counts = np.bincount(band, minlength=_BANDS + 1)[:_BANDS]
    out[3:3 + _BANDS] = counts / len(points)
    order = np.lexsort((along[:, 0], band))
    starts = np.searchsorted(band[order], np.arange(_BANDS))
    for index in np.flatnonzero(counts >= 5):
        values = along[order[starts[index]: starts[index] + counts[index]], 0]
        out[3 + _BANDS + index] = values[int(0.95 * (len(values) - 1))] - values[int(0.05 * (len(values) - 1))]
    return out


def plain_colour_descriptor(colours: np.ndarray) -> np.ndarray:
    rgb = np.asarray(colours, dtype=np.float64) / 255.0
    value = rgb.max(axis=1)
    chroma = value - rgb.min(axis=1)
    saturation = np.divide(chroma, value, out=np.zeros_like(value), where=value > 0)
    red, green, blue = rgb.T
    safe = np.where(chroma > 0, chroma, 1.0)
    hue = np.where(value == red, (green - blue) / safe % 6.0,
                   np.where(value == green, (blue - red) / safe + 2.0, (red - green) / safe + 4.0))
    n = len(rgb)
    hues = np.bincount(np.minimum((hue * 12 / 6.0).astype(np.int64), 11), saturation, 12) / n
    saturations = np.bincount(np.minimum((saturation * 5).astype(np.int64), 4), minlength=5) / n
    values = np.bincount(np.minimum((value * 5).astype(np.int64), 4), minlength=5) / n
    return np.concatenate([hues, saturations, values])


@settings(max_examples=40, deadline=None)
@given(seeds, st.integers(3, 900), st.integers(0, 5), st.sampled_from([0.01, 0.02, 0.035]))
def test_thinned_and_shape_descriptor_are_the_plain_ones(seed: int, count: int, nan_rows: int, voxel: float) -> None:
    points = cluster(seed, count, nan_rows=min(nan_rows, count - 2))
    rng = np.random.default_rng(seed)
    normals = rng.normal(size=points.shape)
    normals[rng.random(len(points)) < 0.05] = np.nan
    for given_normals in (None, normals):
        thin, thin_normals = thinned(points, given_normals, voxel)
        plain, plain_normals = plain_thinned(points, given_normals, voxel)
        assert same(thin, plain)
        assert (thin_normals is None) == (given_normals is None)
        if thin_normals is not None:
            assert same(thin_normals, plain_normals)
    for cloud in (points, points[::7], np.round(points, 2)):  # a coarse grid: many ties within bands
        assert same(shape_descriptor(cloud), plain_shape_descriptor(cloud))


@settings(max_examples=40, deadline=None)
@given(seeds, st.integers(1, 2000))
def test_colour_descriptor_is_the_plain_one(seed: int, count: int) -> None:
    rng = np.random.default_rng(seed)
    colours = rng.integers(0, 256, size=(count, 3), dtype=np.uint8)
    colours[: count // 3] = colours[: count // 3, :1]  # greys: no hue
    colours[count // 3: count // 2, 1] = colours[count // 3: count // 2, 0]  # ties between channels
    described = colour_descriptor(colours)
    assert described.shape == (COLOUR_LENGTH,)
    assert same(described, plain_colour_descriptor(colours))


# --- GRSD --------------------------------------------------------------------------------------------------

@settings(max_examples=30, deadline=None)
@given(seeds, st.sampled_from([0.03, 0.05]))
def test_grsd_voxel_grid_is_the_plain_one(seed: int, leaf: float) -> None:
    points = cluster(seed, 700).astype(np.float32)
    centroids, occupied, lower, upper, multipliers = _voxel_grid(points, leaf)
    cells = np.floor(points * (np.float32(1.0) / np.float32(leaf))).astype(np.int64)
    assert same(lower, cells.min(axis=0)) and same(upper, cells.max(axis=0))
    assert same(occupied, np.unique((cells - lower) @ multipliers))
    assert centroids.dtype == np.float32 and len(centroids) == len(occupied)


@settings(max_examples=40, deadline=None)
@given(seeds, st.sampled_from([0.02, 0.05, 0.1]), st.booleans())
def test_grid_pairs_hold_every_pair_the_kd_tree_finds(seed: int, radius: float, on_grid: bool) -> None:
    """RSD's neighbourhoods: the grid's candidates hold every (centroid, point) pair cKDTree finds within the
    radius, each once (on a coarse grid too, where many pairs sit exactly at the radius)."""
    rng = np.random.default_rng(seed)
    points = cluster(seed, 800).astype(np.float32)
    if on_grid:
        points = (np.round(points / np.float32(radius / 2)) * np.float32(radius / 2)).astype(np.float32)
    queries = _voxel_grid(points, radius)[0]
    queries = np.vstack([queries, points[rng.choice(len(points), 20)]])  # queries on points, too
    query, point = _pairs_within(queries, points, radius * (1 + 1e-6))
    candidates = set(zip(query.tolist(), point.tolist(), strict=True))
    assert len(candidates) == len(query)  # no pair twice
    found = cKDTree(queries.astype(np.float64)).sparse_distance_matrix(
        cKDTree(points.astype(np.float64)), radius * (1 + 1e-6), output_type="ndarray")
    assert set(zip(found["i"].tolist(), found["j"].tolist(), strict=True)) <= candidates
    assert len(query) < 30 * max(1, len(found))  # candidates, not all pairs


@settings(max_examples=20, deadline=None)
@given(seeds)
def test_grsd_neighbour_table_and_binary_search_agree(seed: int) -> None:
    points = cluster(seed, 900)
    normals, _ = estimate_normals(points, 0.04)
    table = grsd(points, normals, 0.05, "nearest")
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(features_module, "_TABLE_CELLS_PER_VOXEL", -10**9)  # no table: the binary search
        searched = grsd(points, normals, 0.05, "nearest")
    assert same(table, searched)
    assert table.sum() > 0


# --- geometry ----------------------------------------------------------------------------------------------

def plain_footprint_rectangle(xz: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    hull = xz[ConvexHull(xz).vertices]
    edges = np.roll(hull, -1, axis=0) - hull
    angles = np.unique(np.mod(np.arctan2(edges[:, 1], edges[:, 0]), np.pi / 2))
    directions = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    u = hull @ directions.T
    v = hull @ np.stack([-directions[:, 1], directions[:, 0]], axis=1).T
    areas = (u.max(axis=0) - u.min(axis=0)) * (v.max(axis=0) - v.min(axis=0))
    first = directions[int(np.argmin(areas))]
    axes = np.stack([first, [-first[1], first[0]]])
    if abs(axes[1, 0]) > abs(axes[0, 0]):
        axes = axes[::-1]
    low, high = percentile_columns(xz @ axes.T, [1, 99])
    return axes, high - low, ((low + high) / 2) @ axes


def footprints(seed: int, kind: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    count = int(rng.integers(3, 4000))
    if kind == 0:
        return rng.normal(size=(count, 2))
    if kind == 1:  # a grid: duplicates and points along the hull's edges
        return np.round(rng.uniform(-1, 1, size=(count, 2)) * 20) / 20
    if kind == 2:  # a rotated rectangle of grid points
        angle = rng.uniform(0, np.pi)
        rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
        return (np.round(rng.uniform(-1, 1, size=(count, 2)) * 10) / 10 * [1.5, 0.4]) @ rotation.T
    if kind == 3:  # a thin strip far from the origin
        return rng.normal(size=(count, 2)) * [1, 1e-3] + [3, 4]
    return cluster(seed, count)[:, [0, 2]]


@settings(max_examples=120, deadline=None)
@given(seeds, st.integers(0, 4))
def test_footprint_hull_candidates_keep_every_hull_vertex(seed: int, kind: int) -> None:
    xz = np.ascontiguousarray(footprints(seed, kind))
    candidates = _hull_candidates(xz)
    assert len(candidates) <= len(xz)
    try:
        vertices = {tuple(row) for row in xz[ConvexHull(xz).vertices].tolist()}
    except Exception:  # noqa: BLE001 - collinear or too few points: Qhull refuses, footprint_rectangle copes
        return
    assert {tuple(row) for row in candidates[ConvexHull(candidates).vertices].tolist()} == vertices
    for fast, plain in zip(footprint_rectangle(xz), plain_footprint_rectangle(xz), strict=True):
        assert same(fast, plain)


def test_hull_candidates_drop_the_inside_of_a_dense_footprint() -> None:
    xz = np.random.default_rng(3).uniform(-0.4, 0.4, size=(5000, 2))
    assert len(_hull_candidates(xz)) < 0.2 * len(xz)


# --- segmentation ------------------------------------------------------------------------------------------

def same_partition(first: np.ndarray, second: np.ndarray) -> bool:
    """Two labellings put the same nodes together (whatever the numbers)."""
    pairs = np.unique(np.stack([first, second]), axis=1)
    return pairs.shape[1] == len(np.unique(first)) == len(np.unique(second))


def plain_components(n: int, sources: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """The components as scipy's csgraph finds them (what clusters._components replaces)."""
    graph = coo_matrix((np.ones(len(sources), dtype=np.int8), (sources, targets)), shape=(n, n))
    return connected_components(graph, directed=False)[1]


@settings(max_examples=40, deadline=None)
@given(seeds, st.sampled_from([1, 7, 300, 5000, 2**16, 2**16 + 3, 70_000]), st.floats(0.0, 3.0))
def test_components_by_union_find_are_csgraph_ones(seed: int, n: int, density: float) -> None:
    """The whole-array union-find numbers the components as scipy's connected_components does, dtype
    included (duplicate edges, self-loops, either order of the two ends, isolated nodes, long links), and so
    euclidean_clusters' groups."""
    rng = np.random.default_rng(seed)
    count = int(density * n)
    sources = rng.integers(0, n, count)
    targets = np.where(rng.random(count) < 0.8, np.minimum(sources + rng.integers(0, 4, count), n - 1),
                       rng.integers(0, n, count))  # mostly chains, some long links
    if count:
        sources[: count // 10] = sources[count // 10: 2 * (count // 10)]  # duplicates
    fast = clusters_module._components(n, sources, targets)
    plain = plain_components(n, sources, targets)
    assert same(fast, plain) and fast.dtype == plain.dtype
    for grouped, plain_grouped in zip(clusters_module._grouped(fast, 2), clusters_module._grouped(plain, 2),
                                      strict=True):
        assert same(grouped, plain_grouped)


def test_components_of_a_long_chain_numbered_backwards() -> None:
    """A path whose nodes are numbered against its order (the worst case for hooking to the smaller root)
    and a star: one component each."""
    n = 5000
    order = np.random.default_rng(1).permutation(n)
    chain = clusters_module._components(n, order[:-1], order[1:])
    star = clusters_module._components(n, np.full(n - 1, n - 1), np.arange(n - 1))
    assert not chain.any() and not star.any()
    assert same(clusters_module._components(0, np.zeros(0, np.int64), np.zeros(0, np.int64)),
                plain_components(0, np.zeros(0, np.int64), np.zeros(0, np.int64)))


def plain_footprint_cells(points_floor: np.ndarray, cell: float) -> set[tuple[int, int]]:
    """clusters._footprint_cells as it was: the distinct rows of the (N, 2) cell coordinates."""
    coords = np.floor(points_floor[:, [0, 2]] / cell).astype(np.int64)
    return set(map(tuple, np.unique(coords, axis=0).tolist()))


@settings(max_examples=60, deadline=None)
@given(seeds, st.integers(0, 3000), st.sampled_from([0.05, 0.02, 0.3]))
def test_footprint_cells_by_one_key_are_the_distinct_rows(seed: int, count: int, cell: float) -> None:
    """The weak links' footprint cells from one integer key per cell: the same set of (i, j) Python ints as
    np.unique(axis=0) gives, negative cells, one cell and no point included."""
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(count, 3)) * rng.uniform(0.001, 4.0) + rng.uniform(-6, 6, 3)
    fast = clusters_module._footprint_cells(points, cell)
    assert fast == plain_footprint_cells(points, cell)
    assert all(type(index) is int for pair in fast for index in pair)


def grid_cells(seed: int, kind: int) -> np.ndarray:
    """A 2-D bool grid as the floor-plane cells of the segmentation: sparse, dense, a wall's line, a single
    cell, a full grid, or blobs."""
    rng = np.random.default_rng(seed)
    height, width = (int(v) for v in rng.integers(1, 60, 2))
    if kind == 0:
        return rng.random((height, width)) < rng.uniform(0.005, 0.1)
    if kind == 1:
        return rng.random((height, width)) < rng.uniform(0.3, 0.95)
    cells = np.zeros((height, width), dtype=bool)
    if kind == 2:
        cells[rng.integers(0, height), :] = True  # a wall along a row, and one along a column
        cells[:, rng.integers(0, width)] = rng.random(height) < 0.7
    elif kind == 3:
        cells[rng.integers(0, height), rng.integers(0, width)] = True
    elif kind == 4:
        cells[...] = True
    else:
        for _ in range(int(rng.integers(1, 6))):
            i, j, r = rng.integers(0, height), rng.integers(0, width), rng.integers(1, 8)
            cells[max(i - r, 0):i + r, max(j - r, 0):j + r] = True
    return cells


@settings(max_examples=150, deadline=None)
@given(seeds, st.integers(0, 5), st.integers(1, 2))
def test_floor_cell_operations_are_scipy_ndimage_ones(seed: int, kind: int, radius: int) -> None:
    """split_oversized's and floor_debris' grid operations without scipy.ndimage (whose import cost the command
    line up to a second): the distance to the nearest wall cell (distance_transform_edt, exact), the square
    dilation, erosion and opening, and the 8-connected patches numbered in scipy's order (label), bit for bit
    and dtype for dtype; the farthest cell of each patch (ndimage.maximum)."""
    cells = grid_cells(seed, kind)
    square = np.ones((2 * radius + 1,) * 2, dtype=bool)
    if cells.any():
        fast, plain = clusters_module._distance_to(cells), ndimage.distance_transform_edt(~cells)
        assert same(fast, plain) and fast.dtype == plain.dtype
    assert same(clusters_module._shifted_any(cells, radius), ndimage.binary_dilation(cells, square))
    assert same(clusters_module._shifted_all(cells, radius), ndimage.binary_erosion(cells, square))
    assert same(clusters_module._shifted_any(clusters_module._shifted_all(cells, radius), radius),
                ndimage.binary_opening(cells, square))
    labels, count = clusters_module._label_8(cells)
    plain_labels, plain_count = ndimage.label(cells, np.ones((3, 3), dtype=bool))
    assert count == plain_count and same(labels, plain_labels) and labels.dtype == plain_labels.dtype
    if count and (~cells).any():
        distance = clusters_module._distance_to(~cells)
        reach = np.full(count + 1, -np.inf)
        np.maximum.at(reach, labels.ravel(), distance.ravel())
        assert same(reach[1:], np.asarray(ndimage.maximum(distance, plain_labels, index=np.arange(1, count + 1))))


@settings(max_examples=30, deadline=None)
@given(seeds)
def test_floor_debris_and_cuts_are_those_of_scipy_ndimage(seed: int) -> None:
    """floor_debris and split_oversized with the grid operations of scipy.ndimage put back (as they were):
    the same debris, the same pieces."""
    rng = np.random.default_rng(seed)
    camera_height = 1.2
    floor = np.column_stack([rng.uniform(-2, 2, 3000), camera_height - rng.uniform(0, 0.05, 3000),
                             rng.uniform(1, 5, 3000)])
    wall = np.column_stack([rng.uniform(-2, 2, 4000), camera_height - rng.uniform(0, 2.6, 4000),
                            np.full(4000, 4.0) + rng.normal(0, 0.01, 4000)])
    chair = cluster(seed, 1500)
    chair[:, 1] += camera_height - 1.2 - 0.05
    chair[:, 2] = np.minimum(chair[:, 2], 3.9)
    points = np.vstack([floor, wall, chair])

    class Ndimage:  # scipy.ndimage as the plain code called it, in the helpers' place
        @staticmethod
        def distance(cells: np.ndarray) -> np.ndarray:
            return ndimage.distance_transform_edt(~cells)

        @staticmethod
        def dilated(cells: np.ndarray, radius: int) -> np.ndarray:
            return ndimage.binary_dilation(cells, np.ones((2 * radius + 1,) * 2, dtype=bool))

        @staticmethod
        def eroded(cells: np.ndarray, radius: int) -> np.ndarray:
            return ndimage.binary_erosion(cells, np.ones((2 * radius + 1,) * 2, dtype=bool))

        @staticmethod
        def label(cells: np.ndarray) -> tuple[np.ndarray, int]:
            return ndimage.label(cells, np.ones((3, 3), dtype=bool))

    def run() -> tuple[np.ndarray, list[np.ndarray]]:
        debris = clusters_module.floor_debris(points, camera_height)
        found = clusters_module.euclidean_clusters(points[~debris], 0.03, 50)
        return debris, clusters_module.split_oversized(points[~debris], found, camera_height)

    fast = run()
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(clusters_module, "_distance_to", Ndimage.distance)
        patch.setattr(clusters_module, "_shifted_any", Ndimage.dilated)
        patch.setattr(clusters_module, "_shifted_all", Ndimage.eroded)
        patch.setattr(clusters_module, "_label_8", Ndimage.label)
        plain = run()
    assert same(fast[0], plain[0])
    assert len(fast[1]) == len(plain[1]) and all(same(a, b) for a, b in zip(fast[1], plain[1], strict=True))


def plain_hidden_base(hidden: HiddenBase, members: np.ndarray) -> bool:
    """HiddenBase.__call__ as it was: an array over every column from the cluster's first to its last."""
    if len(members) == 0:
        return False
    column, row, ranges, bottom = hidden._rays
    rows = row[members]
    if rows.max() >= bottom - hidden.edge_bins:
        return True
    columns = np.floor(column[members]).astype(np.int64)
    first = int(columns.min())
    lowest = np.full(int(columns.max()) - first + 1, -np.inf)
    np.maximum.at(lowest, columns - first, rows)
    window = np.flatnonzero((column >= first) & (column < first + len(lowest))
                            & (row >= rows.min()) & (row < rows.max() + hidden.below_bins))
    window = window[ranges[window] < np.median(ranges[members]) - hidden.nearer]
    if len(window) == 0:
        return False
    under = np.floor(column[window]).astype(np.int64) - first
    depth = row[window] - lowest[under]
    occluded = np.zeros(len(lowest), dtype=bool)
    occluded[under[(depth > 0) & (depth <= hidden.below_bins)]] = True
    used = np.isfinite(lowest)
    return bool(occluded[used].mean() > 0.5)


@settings(max_examples=60, deadline=None)
@given(seeds, st.integers(0, 2))
def test_hidden_base_over_its_own_columns_is_the_plain_one(seed: int, kind: int) -> None:
    """A cluster behind a nearer object, one in the open, and a z-up cloud's (slopes over huge ranges)."""
    rng = np.random.default_rng(seed)
    back = cluster(seed, 900)
    back[:, 1] -= 0.6  # camera frame: y down, the cluster above the floor
    # Nearer along the same rays, a bin or two lower: under the cluster's lowest point in the columns it covers.
    front = back[rng.random(len(back)) < rng.uniform(0.1, 1.0)] * 0.6
    front[:, 1] += rng.uniform(0.5, 2.5) * 0.0087 * front[:, 2]
    floor = np.column_stack([rng.uniform(-2, 2, 2000), np.full(2000, 1.2), rng.uniform(0.5, 5, 2000)])
    cloud = np.vstack([back, front, floor])
    if kind == 2:
        cloud[:, 2] = rng.uniform(0.005, 0.05, len(cloud))  # z near 0: columns over many thousand bins
    elif kind == 1:
        cloud = np.round(cloud / 0.02) * 0.02  # on a grid: points exactly on bin edges
    hidden = HiddenBase(cloud)
    outcomes = set()
    for members in (np.arange(len(back)), np.arange(len(back), len(back) + len(front)),
                    np.sort(rng.choice(len(cloud), 50, replace=False)), np.arange(0)):
        outcome = hidden(members)
        assert outcome == plain_hidden_base(hidden, members)
        outcomes.add(outcome)
    OUTCOMES.update(outcomes)


OUTCOMES: set[bool] = set()


def test_hidden_base_cases_reach_both_answers() -> None:
    test_hidden_base_over_its_own_columns_is_the_plain_one()
    assert OUTCOMES == {True, False}


@settings(max_examples=40, deadline=None)
@given(seeds, st.integers(0, 4))
def test_kept_footprint_rectangles_are_computed_ones(seed: int, kind: int) -> None:
    """The kept answer for a footprint is the one computed afresh, in C and Fortran order (the segmentation's
    ``points[:, [0, 2]]``), and a caller changing its copy changes nothing kept."""
    xz = np.ascontiguousarray(footprints(seed, kind))
    for layout in (xz, np.asfortranarray(xz), cluster(seed, len(xz))[:, [0, 2]]):
        fresh = geometry_module._footprint_rectangle(layout.copy(order="K"))
        for _ in range(2):  # computed, then kept
            answer = footprint_rectangle(layout)
            assert all(same(a, b) for a, b in zip(answer, fresh, strict=True))
            for array in answer:
                array[...] = np.nan


@settings(max_examples=40, deadline=None)
@given(seeds, st.integers(0, 3000), st.sampled_from([np.float64, np.uint8]))
def test_row_gathers_by_take_and_compress_are_fancy_indexing(seed: int, count: int, dtype: type) -> None:
    """The segmentation gathers (N, 3) rows with np.take(axis=0) and np.compress (about four and three times
    quicker): the same rows, dtype and memory layout as ``a[indices]`` and ``a[mask]``, empty ones included."""
    rng = np.random.default_rng(seed)
    rows = (rng.normal(size=(count, 3)) * 100).astype(dtype)
    indices = rng.integers(0, max(count, 1), rng.integers(0, 2 * count + 1)) if count else np.zeros(0, np.int64)
    mask = rng.random(count) < rng.random()
    for fast, plain in ((np.take(rows, indices, axis=0), rows[indices]),
                        (np.take(rows, indices, axis=0)[:, [0, 2]], rows[indices][:, [0, 2]]),
                        (np.compress(mask, rows, axis=0), rows[mask])):
        assert same(fast, plain) and fast.dtype == plain.dtype
        assert fast.flags.c_contiguous == plain.flags.c_contiguous
        assert fast.flags.f_contiguous == plain.flags.f_contiguous


# --- the model file ----------------------------------------------------------------------------------------

def test_loaded_svcs_compute_their_support_vectors_when_first_asked() -> None:
    """A model file's SVCs rebuild their support vectors on first use, not at load: the same arrays bit for bit
    as those computed at once (the plain code: _svc_input of the support rows), the same probabilities; a
    coloured prediction leaves the geometry-only SVCs unbuilt. The training rows read as float32 are the
    float64 rows the plain code made of them."""
    from qsn3d.perception.classifier import CategoryClassifier, FittedSVC, _svc_input
    from qsn3d.perception.training import default_model_path

    path = default_model_path()
    model = CategoryClassifier.load(path)
    with np.load(path, allow_pickle=False) as archive:
        plain_rows = np.asarray(archive["features"], dtype=np.float64)
    assert same(model.training_features_, np.asarray(plain_rows, dtype=np.float32).astype(np.float64))
    stages = [model, model.fallback]
    svcs = [svc for stage in stages for svc in (stage.svc_, stage.geometry_svc())]
    assert all(svc._support_vectors is None for svc in svcs)
    coloured = model.training_features_[np.isfinite(model.training_features_[:, -1])][:7]
    probabilities = [stage.predict_proba(coloured) for stage in stages]
    assert all(stage.svc_._support_vectors is not None for stage in stages)
    assert all(stage.geometry_svc()._support_vectors is None for stage in stages)
    for stage, answer in zip(stages, probabilities, strict=True):
        for svc in (stage.svc_, stage.geometry_svc()):
            width = len(svc.mean)
            plain = _svc_input(stage.training_features_[svc.support, :width], svc.mean, svc.scale, svc.weights)
            eager = FittedSVC(svc.arrays(), plain)
            assert same(svc.support_vectors, plain) and same(svc._squares, eager._squares)
            rows = stage.training_features_[:9, :width]
            assert same(svc.predict_proba(rows), eager.predict_proba(rows))
        assert same(answer, stage.predict_proba(coloured))


# --- the command line's start ------------------------------------------------------------------------------

def test_describe_with_prolog_and_the_model_loading_in_a_thread_answers_as_describe() -> None:
    """`qsn3d describe` starts Prolog and loads the model in a thread while it imports the perception: its JSON
    is what describe() answers in a process that did neither (the plain order), and a capture it cannot read
    still ends with one line and status 2 (the thread joined, nothing left loading at exit)."""
    import json
    import subprocess
    import sys
    from pathlib import Path

    from qsn3d.server.capture import describe

    root = Path(__file__).resolve().parent.parent
    scene = root / "scenes" / "living-room.pcd"
    run = subprocess.run([sys.executable, "-m", "qsn3d.server.cli", "describe", str(scene), "--format", "json"],
                         capture_output=True, text=True, cwd=root, timeout=300)
    assert run.returncode == 0, run.stderr
    plain = describe(scene, None, details=True)
    assert json.loads(run.stdout) == {key: plain[key] for key in ("objects", "facts", "narratives", "rejected")}
    assert plain["objects"] and all(plain["narratives"].values())
    bad = subprocess.run([sys.executable, "-m", "qsn3d.server.cli", "describe", str(root / "README.md")],
                         capture_output=True, text=True, cwd=root, timeout=300)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and bad.stderr.startswith("qsn3d: error: ")


def test_a_prepared_model_predicts_as_an_unprepared_one() -> None:
    """prepare() computes the support vectors a capture with colour (or without) will ask, of both stages; the
    probabilities are those of a model left to compute them at its first prediction."""
    from qsn3d.perception.classifier import GEOMETRY_LENGTH, CategoryClassifier
    from qsn3d.perception.training import default_model_path

    rows = None
    for colour in (True, False):
        prepared = CategoryClassifier.load(default_model_path()).prepare(colour)
        lazy = CategoryClassifier.load(default_model_path())
        for stage in (prepared, prepared.fallback):
            asked, other = (stage.svc_, stage.geometry_svc()) if colour else (stage.geometry_svc(), stage.svc_)
            assert asked._support_vectors is not None and other._support_vectors is None
        rows = prepared.training_features_[::97] if colour else prepared.training_features_[::97, :GEOMETRY_LENGTH]
        for first, second in ((prepared, lazy), (prepared.fallback, lazy.fallback)):
            assert same(first.predict_proba(rows), second.predict_proba(rows))
    assert rows is not None
