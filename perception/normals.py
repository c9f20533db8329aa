"""Surface normals by radius PCA, like PCL's ``NormalEstimation`` (the normals under VFH and GRSD).

For every point, the neighbours within ``radius`` (the point itself included) give a covariance matrix; the
eigenvector of its smallest eigenvalue is the normal, flipped to face the viewpoint, and the surface
variation λ0 / (λ0 + λ1 + λ2) is the curvature. Points with fewer than 3 neighbours get NaN, as in PCL.

The neighbourhood sums are accumulated over the k-d tree's neighbour pairs with ``np.bincount``, so there is
no Python loop over points; coordinates are taken relative to each query point, which keeps the one-pass
covariance accurate.
"""

from __future__ import annotations

import numpy as np
from qsn3d.perception.numeric import finite_rows
from scipy.spatial import cKDTree

__all__ = ["estimate_normals", "neighbour_pairs", "smallest_eigenpairs", "within_radius_float32"]

# Upper-triangle entries of a 3x3 symmetric matrix, in the order the sums are kept.
_ROWS = np.array([0, 0, 0, 1, 1, 2])
_COLUMNS = np.array([0, 1, 2, 1, 2, 2])


def within_radius_float32(offsets: tuple[np.ndarray, np.ndarray, np.ndarray], radius: float) -> np.ndarray:
    """Which offsets (dx, dy, dz) are inside ``radius`` the way PCL's FLANN search decides it: the squared
    distance summed in float32, x first, strictly below float32(radius²)."""
    dx, dy, dz = (np.asarray(axis, dtype=np.float32) for axis in offsets)
    squared = (dx * dx + dy * dy) + dz * dz
    return squared < np.float32(radius * radius)


def neighbour_pairs(points: np.ndarray, radius: float,
                    ) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """All pairs (i, j), i < j, of ``points`` (N, 3) closer than ``radius``: (first (M,), second (M,),
    offsets [dx, dy, dz] of the second point from the first, each (M,)).

    Distances are judged like PCL: float32 coordinates, squared distance summed in float32, strictly below
    float32(radius²), so that points right at the radius, common on a voxel-grid-filtered cloud, count as
    PCL counts them. The offsets are differences of the float32 coordinates (exact in float64).
    """
    single = np.asarray(points, dtype=np.float32).astype(np.float64)
    # An unbalanced, non-compact tree is about a sixth quicker to build and search here; the pairs are the
    # same, only their order differs (so the neighbourhood sums may differ in the last bit).
    pairs = cKDTree(single, balanced_tree=False, compact_nodes=False).query_pairs(radius * (1 + 1e-6),
                                                                                 output_type="ndarray")
    first, second = pairs[:, 0], pairs[:, 1]
    offsets = [single[:, axis].copy()[second] - single[:, axis].copy()[first] for axis in range(3)]
    inside = within_radius_float32(tuple(offsets), radius)
    if not inside.all():
        first, second = first[inside], second[inside]
        offsets = [offset[inside] for offset in offsets]
    return first, second, offsets


def smallest_eigenpairs(covariance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (K, 3), ascending, and the unit eigenvector of the smallest one (K, 3), of symmetric
    3x3 matrices (K, 3, 3), in closed form (trigonometric solution, eigenvector as the widest cross product
    of two rows of A - λ0 I). Near-degenerate matrices, where that is inaccurate, go to ``np.linalg.eigh``.
    """
    return _smallest_eigenpairs_upper(np.asarray(covariance, dtype=float)[:, _ROWS, _COLUMNS])


def _smallest_eigenpairs_upper(upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`smallest_eigenpairs` of the symmetric matrices whose upper triangles are the columns of
    ``upper`` (K, 6) in the order of ``_ROWS``/``_COLUMNS`` (a00 a01 a02 a11 a12 a22): the same operations on
    one column per entry instead of strided (K, 3, 3) views, hence the same values bit for bit, in about a
    third of the time."""
    count = len(upper)
    columns = [np.ascontiguousarray(upper[:, entry]) for entry in range(6)]
    # The largest |entry| of a symmetric matrix is in its upper triangle (a maximum is exact in any order).
    scale = np.abs(columns[0])
    for column in columns[1:]:
        np.maximum(scale, np.abs(column), out=scale)
    scale[scale == 0] = 1.0
    a00, a01, a02, a11, a12, a22 = (column / scale for column in columns)
    mean = (a00 + a11 + a22) / 3
    off_diagonal = a01 * a01 + a02 * a02 + a12 * a12
    d00, d11, d22 = a00 - mean, a11 - mean, a22 - mean
    spread = np.sqrt((d00 ** 2 + d11 ** 2 + d22 ** 2 + 2 * off_diagonal) / 6)
    safe = np.where(spread > 0, spread, 1.0)
    b00, b11, b22 = d00 / safe, d11 / safe, d22 / safe
    b01, b02, b12 = a01 / safe, a02 / safe, a12 / safe
    half_det = (b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02)
                + b02 * (b01 * b12 - b11 * b02)) / 2
    angle = np.arccos(np.clip(half_det, -1.0, 1.0)) / 3
    largest = mean + 2 * spread * np.cos(angle)
    smallest = mean + 2 * spread * np.cos(angle + 2 * np.pi / 3)
    middle = 3 * mean - largest - smallest
    eigenvalues = np.stack([smallest, middle, largest], axis=1)

    # The rows of A - λ0 I, and the cross products of rows 0×1, 0×2 and 1×2 as np.cross forms them.
    r00, r11, r22 = a00 - smallest, a11 - smallest, a22 - smallest
    off = smallest * 0.0  # a - λ0 I subtracts λ0·0 off the diagonal: the same zeros, signs included
    a01, a02, a12 = a01 - off, a02 - off, a12 - off
    crosses = np.empty((count, 3, 3))
    for pair, ((x0, x1, x2), (y0, y1, y2)) in enumerate((((r00, a01, a02), (a01, r11, a12)),
                                                         ((r00, a01, a02), (a02, a12, r22)),
                                                         ((a01, r11, a12), (a02, a12, r22)))):
        crosses[:, pair, 0] = x1 * y2 - x2 * y1
        crosses[:, pair, 1] = x2 * y0 - x0 * y2
        crosses[:, pair, 2] = x0 * y1 - x1 * y0
    lengths = np.einsum("kpi,kpi->kp", crosses, crosses)  # einsum's own order of summing, as before
    widest = lengths.argmax(axis=1)
    rows = np.arange(count)
    vector = crosses[rows, widest]
    length = np.sqrt(lengths[rows, widest])
    degenerate = (middle - smallest < 1e-5 * np.maximum(largest, 1e-300)) | (length == 0)
    vector /= np.where(length > 0, length, 1.0)[:, None]
    if degenerate.any():
        matrices = np.empty((int(degenerate.sum()), 3, 3))
        for entry, (row, column) in enumerate(zip(_ROWS, _COLUMNS, strict=True)):
            matrices[:, row, column] = matrices[:, column, row] = columns[entry][degenerate] / scale[degenerate]
        values, vectors = np.linalg.eigh(matrices)
        eigenvalues[degenerate] = values
        vector[degenerate] = vectors[:, :, 0]
    return eigenvalues * scale[:, None], vector


def estimate_normals(points: np.ndarray, radius: float = 0.03,
                     viewpoint: tuple[float, float, float] | np.ndarray = (0.0, 0.0, 0.0),
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Normals (N, 3) and curvature (N,) of ``points`` (N, 3); NaN rows for non-finite points and for
    points with fewer than 3 neighbours within ``radius``."""
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"points must be (N, 3), got {points.shape}")
    count = len(points)
    normals = np.full((count, 3), np.nan)
    curvature = np.full(count, np.nan)
    keep = finite_rows(points)
    finite = np.flatnonzero(keep)
    if len(finite) < 3:
        return normals, curvature
    cloud = points if len(finite) == count else points[finite]
    size = len(cloud)

    # offsets (M,) per axis: the second point seen from the first; the reverse offset is its negative.
    first, second, offsets = neighbour_pairs(cloud, radius)
    neighbours = 1 + np.bincount(first, minlength=size) + np.bincount(second, minlength=size)
    sums = np.empty((size, 3))
    for axis in range(3):
        sums[:, axis] = (np.bincount(first, offsets[axis], minlength=size)
                         - np.bincount(second, offsets[axis], minlength=size))
    products = np.empty((size, 6))
    for entry, (row, column) in enumerate(zip(_ROWS, _COLUMNS, strict=True)):
        weights = offsets[row] * offsets[column]
        products[:, entry] = (np.bincount(first, weights, minlength=size)
                              + np.bincount(second, weights, minlength=size))

    mean = sums / neighbours[:, None]
    upper = products / neighbours[:, None] - mean[:, _ROWS] * mean[:, _COLUMNS]  # the covariances' (K, 6)
    eigenvalues, normal = _smallest_eigenpairs_upper(upper)
    eigenvalues = np.clip(eigenvalues, 0.0, None)
    total = eigenvalues.sum(axis=1)
    variation = np.divide(eigenvalues[:, 0], total, out=np.zeros(size), where=total > 0)

    towards_viewpoint = np.asarray(viewpoint, dtype=np.float64) - cloud
    flip = np.einsum("ij,ij->i", towards_viewpoint, normal) < 0
    normal[flip] *= -1

    enough = neighbours >= 3
    normals[finite[enough]] = normal[enough]
    curvature[finite[enough]] = variation[enough]
    return normals, curvature
