"""Pure arithmetic on arrays of points and values, shared by the perception stages.

Each helper gives exactly numpy's answer (``np.isfinite(...).all(axis=1)``, ``np.percentile``, ``np.cross``),
bit for bit, without numpy's per-call overhead: the floor, wall and geometry stages call them thousands of
times per frame on small arrays, where that overhead is most of the cost.
"""

from __future__ import annotations

from contextlib import AbstractContextManager
from functools import lru_cache
from typing import Any

import numpy as np


@lru_cache(maxsize=1)
def _threadpools() -> Any:
    """threadpoolctl's view of the loaded BLAS libraries, taken once (20 ms; ``threadpool_limits`` takes it
    again at every call, 3.5-6 ms, twice a frame)."""
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


def one_blas_thread() -> AbstractContextManager[Any]:
    """BLAS limited to one thread within the ``with`` block (the products of perception are small: more
    threads only contend for the cores). The libraries are those loaded at the first call (numpy's and
    scipy's OpenBLAS, by then imported)."""
    return _threadpools().limit(limits=1, user_api="blas")


def finite_rows(points: np.ndarray) -> np.ndarray:
    """(N,) bool: rows of an (N,3) array whose three coordinates are finite (np.isfinite(points).all(axis=1))."""
    points = np.asarray(points)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"expected an (N, 3) array of points, got shape {points.shape}")
    if points.dtype not in (np.float32, np.float64):
        return np.isfinite(points).all(axis=1)
    # One BLAS matrix-vector product, ~10x quicker than isfinite(...).all(axis=1) and exact: a NaN or an
    # infinity in a row makes its sum NaN or infinite, and the weights 1/4 (exact powers of two) keep the sum
    # of three finite values below 3/4 of the largest float, so it never overflows, in any summation order
    # and with or without fused multiply-adds. (inf - inf is NaN, hence the ignored "invalid" warning.)
    with np.errstate(invalid="ignore"):
        return np.isfinite(points @ np.full(3, 0.25, dtype=points.dtype))


def ranges_of(points: np.ndarray) -> np.ndarray:
    """(N,) distance of each point from the camera (the origin)."""
    return np.sqrt(np.einsum("ij,ij->i", points, points))


def percentile(values: np.ndarray, q: float | tuple[float, ...] | list[float]) -> np.floating | np.ndarray:
    """``np.percentile(values, q)`` (linear method) of a 1-D float64 array, bit for bit, without numpy's
    per-call overhead (~0.1 ms, most of it for arrays of a few thousand values): the same partition
    and the same interpolation (numpy's ``_lerp``).  Other arrays go to np.percentile."""
    values = np.asarray(values)
    n = len(values) if values.ndim == 1 else 0
    if n == 0 or values.dtype != np.float64:
        return np.percentile(values, q)
    scalar = np.ndim(q) == 0
    virtual = [(n - 1) * (float(p) / 100) for p in ((q,) if scalar else q)]
    bounds = []
    for v in virtual:
        if not 0.0 <= v <= n - 1:  # q outside [0, 100] (or NaN): numpy's own error or answer
            return np.percentile(values, q)
        previous = n - 1 if v >= n - 1 else int(v)
        bounds.append((previous, min(previous + 1, n - 1), v - previous))
    kth = sorted({0, n - 1, *(index for b in bounds for index in b[:2])})
    ordered = np.partition(values, kth)
    if np.isnan(ordered[-1]):
        result = [np.float64(np.nan)] * len(bounds)
    else:
        result = []
        for previous, following, gamma in bounds:
            a, b = ordered[previous], ordered[following]
            difference = b - a
            result.append(b - difference * (1 - gamma) if gamma >= 0.5 else a + difference * gamma)
    return result[0] if scalar else np.array(result)


def percentile_columns(values: np.ndarray, q: tuple[float, ...] | list[float]) -> np.ndarray:
    """``np.percentile(values, q, axis=0)`` of an (M, K) float64 array, bit for bit (see ``percentile``)."""
    values = np.asarray(values)
    if values.ndim != 2 or len(values) == 0 or values.dtype != np.float64:
        return np.percentile(values, q, axis=0)
    return np.stack([percentile(values[:, k], q) for k in range(values.shape[1])], axis=1)


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` of two 3-vectors, bit for bit (the same products and differences), ~10x quicker."""
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])
