"""Exact, quicker stand-ins for numpy's arithmetic (perception/numeric.py)."""

from __future__ import annotations

import itertools
import warnings

import numpy as np
import pytest
from qsn3d.perception.numeric import cross3, finite_rows, percentile, percentile_columns, ranges_of


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_finite_rows_is_exactly_isfinite_all(dtype: type) -> None:
    info = np.finfo(dtype)
    specials = np.array([0.0, -0.0, 1.0, -2.5, info.max, -info.max, info.max / 2, -info.max / 3, info.tiny,
                         info.smallest_subnormal, -info.smallest_subnormal, np.inf, -np.inf, np.nan], dtype=dtype)
    every_row = np.array(list(itertools.product(specials, repeat=3)), dtype=dtype)  # 14³ combinations
    rng = np.random.default_rng(3)
    for count in (len(every_row), 100_003):  # small and large (BLAS kernels, their tails)
        points = (rng.normal(size=(count, 3)) * 1e3).astype(dtype)
        points[rng.choice(count, len(every_row), replace=False)] = every_row
        for view in (points, points[1:], points[::3], np.asfortranarray(points), points[::-1]):
            with warnings.catch_warnings():
                warnings.simplefilter("error")  # inf - inf inside must not warn
                mask = finite_rows(view)
            np.testing.assert_array_equal(mask, np.isfinite(view).all(axis=1))
    # Huge finite values whose plain sum overflows are finite rows.
    assert finite_rows(np.full((2, 3), info.max, dtype=dtype)).all()
    assert finite_rows(np.zeros((0, 3), dtype=dtype)).shape == (0,)


def test_finite_rows_of_other_dtypes_and_shapes() -> None:
    np.testing.assert_array_equal(finite_rows(np.arange(12).reshape(4, 3)), np.ones(4, dtype=bool))
    halves = np.array([[1, np.inf, 0], [65504, 65504, 65504]], dtype=np.float16)
    np.testing.assert_array_equal(finite_rows(halves), [False, True])
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        finite_rows(np.zeros((4, 2)))


def test_percentile_is_numpys_bit_for_bit() -> None:
    rng = np.random.default_rng(5)
    for n in (1, 2, 3, 10, 999, 4096):
        values = rng.normal(size=n) * 10.0 ** rng.integers(-3, 4)
        for q in (0, 1, 2.5, 5, 50, 95, 98, 99, 99.5, 100, [2, 98], (1, 99), [5, 50, 95]):
            np.testing.assert_array_equal(percentile(values, q), np.percentile(values, q))
    with_nan = np.array([1.0, np.nan, 3.0])
    np.testing.assert_array_equal(percentile(with_nan, [5, 95]), np.percentile(with_nan, [5, 95]))
    np.testing.assert_array_equal(percentile(np.arange(5), 50), np.percentile(np.arange(5), 50))  # int: numpy's


def test_percentile_columns_is_numpys_bit_for_bit() -> None:
    values = np.random.default_rng(6).normal(size=(777, 3))
    np.testing.assert_array_equal(percentile_columns(values, [1, 99]), np.percentile(values, [1, 99], axis=0))


def test_cross3_and_ranges_are_numpys() -> None:
    rng = np.random.default_rng(7)
    for a, b in rng.normal(size=(50, 2, 3)):
        np.testing.assert_array_equal(cross3(a, b), np.cross(a, b))
    points = rng.normal(size=(100, 3))
    np.testing.assert_allclose(ranges_of(points), np.linalg.norm(points, axis=1), rtol=1e-15)
