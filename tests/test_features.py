"""perception.normals and perception.features against PCL 1.13 and against geometry.

Reference values (tests/fixtures/pcl/): the four clusters of shared/reference/pcl (NAME.pcd, NAME-pcl-normals.pcd,
NAME-pcl.json: PCL 1.13's normals, VFH and GRSD at 0.05 m) and a real Kinect crop (office-crop-*, made with
pcl_reference.cpp, GRSD at three radii).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from qsn3d.perception import features as features_module
from qsn3d.perception.cloud_io import read_cloud
from qsn3d.perception.features import (
    FEATURE_LENGTH,
    GRSD_LENGTH,
    GRSD_REFERENCES,
    SURFACE_CLASSES,
    VFH_LENGTH,
    FeatureSettings,
    features,
    grsd,
    pair_features,
    rsd_radii,
    surface_classes,
    vfh,
)
from qsn3d.perception.normals import estimate_normals, smallest_eigenpairs

FIXTURES = Path(__file__).parent / "fixtures" / "pcl"
OBJECTS = ("chair", "stool", "bin", "table")

# Measured (tests/fixtures/pcl, PCL 1.13.0 on Debian 12): VFH agrees to the JSON's printing precision, GRSD
# counts are identical.
VFH_TOLERANCE = 1e-4  # the acceptance bound is 0.01 per bin
GRSD_L1_ACHIEVED = 0.0  # the aim is < 0.05


def reference(name: str) -> tuple[np.ndarray, np.ndarray, dict]:
    normals_file = FIXTURES / f"{name}-pcl-normals.pcd"  # PCL's normals, or for the crop qsn3d's
    cloud = read_cloud(normals_file if normals_file.exists() else FIXTURES / f"{name}-normals.pcd")
    return cloud.points, cloud.normals, json.loads((FIXTURES / f"{name}-pcl.json").read_text())


def normalised_l1(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a / a.sum() - b / b.sum()).sum())


def random_unit(rng: np.random.Generator, count: int) -> np.ndarray:
    vectors = rng.normal(size=(count, 3))
    return vectors / np.linalg.norm(vectors, axis=1, keepdims=True)


def curved_patch(rng: np.random.Generator, count: int, curvature: float) -> tuple[np.ndarray, np.ndarray]:
    """Points on z = 2 + c (x² - y²) / 2 in front of the camera, with the exact normals facing it."""
    xy = rng.uniform(-0.3, 0.3, size=(count, 2))
    z = 2.0 + curvature * (xy[:, 0] ** 2 - xy[:, 1] ** 2) / 2
    normals = np.column_stack([curvature * xy[:, 0], -curvature * xy[:, 1], -np.ones(count)])
    return np.column_stack([xy, z]), normals / np.linalg.norm(normals, axis=1, keepdims=True)


# ---------------------------------------------------------------------------------------------------------
# Normals


@pytest.mark.parametrize("name", OBJECTS)
def test_normals_match_pcl(name: str) -> None:
    raw = read_cloud(FIXTURES / f"{name}.pcd").points
    pcl = read_cloud(FIXTURES / f"{name}-pcl-normals.pcd")
    normals, curvature = estimate_normals(raw, radius=0.03)
    finite = np.isfinite(normals).all(axis=1)
    # PCL drops exactly the points with fewer than 3 neighbours; the same points are left here.
    np.testing.assert_allclose(raw[finite], pcl.points, atol=2e-7)
    cosines = np.einsum("ij,ij->i", normals[finite], pcl.normals)
    assert np.degrees(np.arccos(np.clip(cosines, -1, 1))).max() < 0.1  # same orientation too, not just axis
    np.testing.assert_allclose(curvature[finite], pcl.curvature, atol=1e-4)


def test_plane_normals_face_the_viewpoint() -> None:
    grid = np.stack(np.meshgrid(np.arange(20), np.arange(20)), axis=-1).reshape(-1, 2) * 0.01
    points = np.column_stack([grid, np.full(len(grid), 1.5)])
    normals, curvature = estimate_normals(points, radius=0.03)
    np.testing.assert_allclose(normals, np.tile([0, 0, -1], (len(points), 1)), atol=1e-12)
    np.testing.assert_allclose(curvature, 0, atol=1e-12)
    flipped, _ = estimate_normals(points, radius=0.03, viewpoint=(0, 0, 5))
    np.testing.assert_allclose(flipped, -normals, atol=1e-12)


def test_sphere_normals_are_radial() -> None:
    rng = np.random.default_rng(5)
    directions = random_unit(rng, 4000)
    centre = np.array([0.1, -0.2, 2.0])
    normals, curvature = estimate_normals(centre + 0.2 * directions, radius=0.04, viewpoint=centre)
    # flipped towards the centre (the viewpoint): the inward radial direction
    assert np.einsum("ij,ij->i", normals, -directions).min() > 0.99
    assert 0 < np.median(curvature) < 0.05


def test_isolated_and_missing_points_get_nan() -> None:
    points = np.array([[0, 0, 1], [0.01, 0, 1], [0, 0.01, 1], [0.01, 0.01, 1.001], [5, 5, 5],
                       [np.nan, np.nan, np.nan]])
    normals, curvature = estimate_normals(points, radius=0.03)
    assert np.isfinite(normals[:4]).all() and np.isfinite(curvature[:4]).all()
    assert np.isnan(normals[4:]).all() and np.isnan(curvature[4:]).all()


def test_radius_is_strict_like_pcl() -> None:
    # Three points exactly 0.03 apart in float32 terms: PCL's search (d² < r², float32) sees no neighbours.
    points = np.array([[0, 0, 1], [0.03, 0, 1], [0, 0.03, 1]], dtype=np.float32).astype(np.float64)
    normals, _ = estimate_normals(points, radius=0.03)
    assert np.isnan(normals).all()
    # a little wider, the corner point has both others (its neighbours do not have each other: NaN)
    wider, _ = estimate_normals(points, radius=0.031)
    assert np.isfinite(wider[0]).all() and np.isnan(wider[1:]).all()


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), scale=st.floats(1e-6, 1e3))
def test_closed_form_eigenpairs_match_eigh(seed: int, scale: float) -> None:
    rng = np.random.default_rng(seed)
    base = rng.normal(size=(200, 3, 3))
    covariance = scale * base @ base.transpose(0, 2, 1)
    covariance[:20] = scale * np.eye(3)  # degenerate: handed to eigh
    covariance[20:40, :, 2] = covariance[20:40, 2, :] = 0  # one zero eigenvalue
    values, vector = smallest_eigenpairs(covariance)
    expected_values, expected_vectors = np.linalg.eigh(covariance)
    np.testing.assert_allclose(values, expected_values, atol=1e-9 * scale)
    residual = np.einsum("kij,kj->ki", covariance, vector) - values[:, :1] * vector
    assert np.abs(residual).max() <= 1e-8 * scale
    np.testing.assert_allclose(np.linalg.norm(vector, axis=1), 1, atol=1e-12)


def test_normals_of_20k_points_are_fast() -> None:
    chair = read_cloud(FIXTURES / "chair.pcd").points
    points = np.concatenate([chair, chair + [1.5, 0, 0], chair + [3, 0, 0]])[:20_000]
    estimate_normals(points)
    start = time.process_time()  # CPU time: other jobs on the machine do not count
    estimate_normals(points)
    # ~60 ms on this 2-core machine; a Python loop over the points would take seconds.
    assert time.process_time() - start < 0.3


# ---------------------------------------------------------------------------------------------------------
# Pair features


def test_pair_features_of_simple_pairs() -> None:
    p1, n1, p2 = np.array([[0.0, 0, 0]]), np.array([[0.0, 0, 1]]), np.array([[1.0, 0, 0]])
    f1, f2, f3, f4, valid = pair_features(p1, n1, p2, np.array([[0.0, 0, 1]]))
    np.testing.assert_allclose([f1[0], f2[0], f3[0], f4[0]], [0, 0, 0, 1], atol=1e-7)
    # n2 tilted by 30 degrees towards p1-p2: n2 is now the normal more aligned with the line, so PCL puts
    # the frame on p2 (f3 = n2·(p1 - p2) = -sin 30°); f1 is still the 30° between the normals.
    tilted = np.array([[np.sin(np.pi / 6), 0, np.cos(np.pi / 6)]])
    f1, f2, f3, f4, valid = pair_features(p1, n1, p2, tilted)
    np.testing.assert_allclose([f1[0], f2[0], f3[0]], [np.pi / 6, 0, -0.5], atol=1e-6)
    # coincident points, and a normal along the line between the points, are rejected as in PCL
    _, _, _, _, valid = pair_features(np.zeros((2, 3)), [[0, 0, 1], [1, 0, 0]], [[0, 0, 0], [1, 0, 0]],
                                      [[0, 0, 1], [1, 0, 0]])
    assert not valid.any()


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_pair_features_do_not_depend_on_the_order_of_the_pair(seed: int) -> None:
    rng = np.random.default_rng(seed)
    p1, p2 = rng.uniform(-1, 1, (500, 3)), rng.uniform(-1, 1, (500, 3))
    n1, n2 = random_unit(rng, 500), random_unit(rng, 500)
    forward = pair_features(p1, n1, p2, n2)
    backward = pair_features(p2, n2, p1, n1)
    d = p2 - p1
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    # away from ties of the angle test, where the swap of roles is decided by rounding
    clear = np.abs(np.abs(np.einsum("ij,ij->i", n1, d)) - np.abs(np.einsum("ij,ij->i", n2, d))) > 1e-4
    for a, b in zip(forward[:4], backward[:4], strict=True):
        np.testing.assert_allclose(a[clear], b[clear], atol=2e-5)
    # f3 is the cosine between the line and the normal of the point taken as the frame's origin
    assert (np.abs(forward[2]) <= 1 + 1e-6).all()


# ---------------------------------------------------------------------------------------------------------
# VFH


@pytest.mark.parametrize("name", (*OBJECTS, "office-crop"))
def test_vfh_matches_pcl(name: str) -> None:
    points, normals, expected = reference(name)
    histogram = vfh(points, normals)
    assert histogram.shape == (VFH_LENGTH,)
    assert np.abs(histogram - np.array(expected["vfh"])).max() < VFH_TOLERANCE


def test_vfh_default_has_no_distance_component_and_middle_f2_f3() -> None:
    points, normals, _ = reference("chair")
    histogram = vfh(points, normals)
    assert not histogram[135:180].any()
    # 1.13 bins the cosines f2, f3 with the angle formula: only bins floor(45 (±1 + pi) / 2pi) = 15..29 fill
    for block in (histogram[45:90], histogram[90:135]):
        assert not block[:15].any() and not block[30:].any()


def test_legacy_binning_spreads_f2_f3_over_all_bins() -> None:
    points, normals, _ = reference("chair")
    modern, legacy = vfh(points, normals), vfh(points, normals, legacy_binning=True)
    np.testing.assert_array_equal(modern[:45], legacy[:45])  # f1 is binned the same way
    np.testing.assert_array_equal(modern[135:], legacy[135:])
    count = len(points)
    centroid = points.astype(np.float32).mean(axis=0)
    mean_normal = normals.astype(np.float32).mean(axis=0)
    _, f2, f3, _, valid = pair_features(centroid[None], mean_normal[None], points, normals)
    for block, values in ((legacy[45:90], f2[valid]), (legacy[90:135], f3[valid])):
        bins = np.clip(np.floor(45 * (values.astype(np.float64) + 1) / 2), 0, 44).astype(int)
        np.testing.assert_allclose(block, np.bincount(bins, minlength=45) * 100 / (count - 1), atol=1e-3)
        assert block[:15].any() or block[30:].any()


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), count=st.integers(20, 3000), curvature=st.floats(-3, 3))
def test_vfh_bin_sums(seed: int, count: int, curvature: float) -> None:
    points, normals = curved_patch(np.random.default_rng(seed), count, curvature)
    histogram = vfh(points, normals)
    f1, f2, f3 = (histogram[i * 45:(i + 1) * 45].sum() for i in range(3))
    expected = 100 * count / (count - 1)  # every point adds 100 / (N - 1), the centroid pairs included
    np.testing.assert_allclose([f1, f2, f3], expected, rtol=1e-4)
    np.testing.assert_allclose(histogram[180:].sum(), 100, rtol=1e-4)
    assert not histogram[135:180].any() and (histogram >= 0).all()


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), shift=st.tuples(*[st.floats(-1.0, 1.0)] * 3),
       curvature=st.floats(-3, 3), viewpoint=st.tuples(*[st.floats(-0.5, 0.5)] * 3))
def test_vfh_is_unchanged_by_moving_cloud_and_viewpoint_together(
        seed: int, shift: tuple[float, float, float], curvature: float,
        viewpoint: tuple[float, float, float]) -> None:
    points, normals = curved_patch(np.random.default_rng(seed), 1500, curvature)
    before = vfh(points, normals, viewpoint=viewpoint)
    after = vfh(points + shift, normals, viewpoint=np.add(viewpoint, shift))
    # float32 rounding may move a point that sits on a bin edge: allow a few of the 1500 points per block
    assert np.abs(before - after).sum() <= 4 * 5 * 2 * 100 / 1499


def test_vfh_viewpoint_component_sees_the_viewpoint() -> None:
    points, normals = curved_patch(np.random.default_rng(0), 2000, 0.0)  # a plane facing the origin
    facing = vfh(points, normals)[180:]
    # cos(normal, direction to the viewpoint) ~ 2 / sqrt(2² + 1) (PCL's 4-vector normalisation): one bin
    expected_bin = int(np.floor(128 * (2 / np.sqrt(5) + 1) / 2))
    assert facing[expected_bin - 1: expected_bin + 2].sum() > 99
    behind = vfh(points, normals, viewpoint=(0, 0, 4))[180:]
    assert behind[:64].sum() > 99  # the normals now point away from the viewpoint


def test_vfh_leaves_out_points_without_normals() -> None:
    points, normals, expected = reference("stool")
    with_nan = normals.copy()
    extra = np.vstack([points, points[:3] + 0.01])
    with_nan = np.vstack([normals, np.full((3, 3), np.nan)])
    np.testing.assert_array_equal(vfh(extra, with_nan), vfh(points, normals))
    with pytest.raises(ValueError, match="at least 2"):
        vfh(points[:1], normals[:1])


# ---------------------------------------------------------------------------------------------------------
# GRSD


@pytest.mark.parametrize("name", OBJECTS)
def test_grsd_matches_pcl(name: str) -> None:
    points, normals, expected = reference(name)
    histogram = grsd(points, normals, radius=0.05)
    expected_grsd = np.array(expected["grsd"], dtype=float)
    assert histogram.shape == (GRSD_LENGTH,)
    assert normalised_l1(histogram, expected_grsd) <= GRSD_L1_ACHIEVED
    np.testing.assert_array_equal(histogram, expected_grsd)


@pytest.mark.parametrize("radius", ("0.05", "0.03", "0.08"))
def test_grsd_matches_pcl_on_a_real_crop(radius: str) -> None:
    points, normals, expected = reference("office-crop")
    np.testing.assert_array_equal(grsd(points, normals, radius=float(radius)), expected["grsd"][radius])


def occupied_voxels(points: np.ndarray, size: float) -> int:
    cells = np.floor(points.astype(np.float32) * (np.float32(1) / np.float32(size))).astype(int)
    return len(np.unique(cells, axis=0))


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), count=st.integers(1, 3000), curvature=st.floats(-4, 4),
       radius=st.sampled_from([0.03, 0.05, 0.1]))
def test_grsd_counts_26_neighbours_per_voxel(seed: int, count: int, curvature: float, radius: float) -> None:
    points, normals = curved_patch(np.random.default_rng(seed), count, curvature)
    histogram = grsd(points, normals, radius=radius)
    diagonal = histogram[[0, 6, 11, 15, 18, 20]]  # (class, same class) entries count each pair twice
    assert histogram.sum() - diagonal.sum() / 2 == 26 * occupied_voxels(points, radius)
    assert histogram[20] == 0  # empty-empty is never counted
    assert (histogram == np.round(histogram)).all() and (histogram >= 0).all()


def test_plane_voxels_are_planes() -> None:
    grid = np.arange(-0.3, 0.3, 0.005)
    x, y = np.meshgrid(grid, grid)
    points = np.column_stack([x.ravel(), y.ravel(), np.ones(x.size)])
    normals = np.tile([0.0, 0.0, -1.0], (len(points), 1))
    _, r_min, r_max = rsd_radii(points, normals)
    assert (surface_classes(r_min, r_max) == SURFACE_CLASSES.index("plane")).all()
    histogram = grsd(points, normals)
    assert set(np.flatnonzero(histogram)) == {6, 10}  # plane-plane and plane-empty


def test_cylinder_voxels_are_cylinders() -> None:
    radius = 0.08
    angle, height = np.meshgrid(np.arange(0, 2 * np.pi, 0.005 / radius), np.arange(0, 0.6, 0.005))
    normals = np.column_stack([np.cos(angle.ravel()), np.sin(angle.ravel()), np.zeros(angle.size)])
    points = radius * normals + np.column_stack([np.zeros((angle.size, 2)), height.ravel() + 1])
    _, r_min, r_max = rsd_radii(points, normals)
    assert (surface_classes(r_min, r_max) == SURFACE_CLASSES.index("cylinder")).all()
    assert 0.03 < np.median(r_min) < radius  # PCL's estimate from one arbitrary reference normal is low


def test_surface_classes_thresholds() -> None:
    r_min = np.array([0.12, 0.05, 0.01, 0.05, 0.05, 0.0])
    r_max = np.array([0.2, 0.18, 0.1, 0.09, 0.15, 0.0])
    names = [SURFACE_CLASSES[c] for c in surface_classes(r_min, r_max)]
    assert names == ["plane", "cylinder", "noise", "sphere", "edge", "noise"]


def test_grsd_of_a_single_point_is_noise_next_to_empty() -> None:
    histogram = grsd(np.array([[0.0, 0, 1]]), np.array([[0.0, 0, -1]]))
    expected = np.zeros(21)
    expected[5] = 26  # (noise, empty)
    np.testing.assert_array_equal(histogram, expected)


# GRSD with reference="nearest": the reference normal is the nearest neighbour's, nothing else changes.

# Measured normalised L1 between "pcl" and "nearest": chair 0.089, stool 0.066, bin 0.027, table 0.064; the
# real crop (0.05 m) 0.181. RSD is that sensitive to the reference: PCL's own GRSD of a cluster moves by
# ~0.06-0.13 when its points are merely reordered (another first neighbour), "nearest" by < 0.02.
NEAREST_L1_BOUND = {"chair": 0.1, "stool": 0.08, "bin": 0.04, "table": 0.08, "office-crop": 0.2}


@pytest.mark.parametrize("name", (*OBJECTS, "office-crop"))
def test_nearest_reference_is_close_to_pcl(name: str) -> None:
    points, normals, _ = reference(name)
    exact = grsd(points, normals, radius=0.05)
    nearest = grsd(points, normals, radius=0.05, reference="nearest")
    assert nearest.shape == (GRSD_LENGTH,)
    assert 0 < normalised_l1(exact, nearest) <= NEAREST_L1_BOUND[name]
    # The same voxels and neighbours: only their classes can change.
    diagonal = [0, 6, 11, 15, 18, 20]
    assert (exact.sum() - exact[diagonal].sum() / 2) == (nearest.sum() - nearest[diagonal].sum() / 2)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), count=st.integers(1, 2000), curvature=st.floats(-4, 4))
def test_nearest_reference_equals_pcl_when_all_normals_agree(seed: int, count: int, curvature: float) -> None:
    points, _ = curved_patch(np.random.default_rng(seed), count, curvature)
    normals = np.tile([0.3, -0.4, -np.sqrt(0.75)], (count, 1))  # any reference gives the same angles
    np.testing.assert_array_equal(grsd(points, normals, reference="nearest"), grsd(points, normals))


def _brute_force_nearest(queries: np.ndarray, group: np.ndarray, points: np.ndarray, cloud: np.ndarray,
                         groups: int) -> np.ndarray:
    """Per group, the point nearest to the query (float32 squared distance summed x, y, z), lowest index first."""
    offsets = queries - cloud[points]
    squared = (offsets[:, 0] * offsets[:, 0] + offsets[:, 1] * offsets[:, 1]) + offsets[:, 2] * offsets[:, 2]
    nearest = np.full(groups, -1)
    for index in np.unique(group):
        members = np.flatnonzero(group == index)
        closest = members[squared[members] == squared[members].min()]
        nearest[index] = points[closest].min()
    return nearest


@pytest.mark.parametrize("name", ("stool", "office-crop"))
def test_nearest_reference_only_replaces_the_reference(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    points, normals, _ = reference(name)
    # Duplicated points (a tie at every distance) must go to the lowest index.
    points = np.vstack([points, points[::7]])
    normals = np.vstack([normals, normals[::7][:, [1, 2, 0]]])  # another normal: the tie matters
    nearest = rsd_radii(points, normals, reference="nearest")

    def first_found(self: object, queries: np.ndarray, group: np.ndarray, pairs: np.ndarray, groups: int,
                    ) -> np.ndarray:
        return _brute_force_nearest(queries, group, pairs, self.points, groups)  # type: ignore[attr-defined]

    monkeypatch.setattr(features_module._FlannTraversal, "first_found", first_found)
    for got, want in zip(nearest, rsd_radii(points, normals, reference="pcl"), strict=True):
        np.testing.assert_array_equal(got, want)


def test_features_pass_the_grsd_reference_on() -> None:
    points, normals, _ = reference("bin")
    vector = features(points, normals, FeatureSettings(grsd_reference="nearest"))
    np.testing.assert_array_equal(vector[308:], grsd(points, normals, reference="nearest"))


# ---------------------------------------------------------------------------------------------------------
# The feature vector


def test_features_concatenate_vfh_and_grsd() -> None:
    points, normals, expected = reference("table")
    vector = features(points, normals)
    assert vector.shape == (FEATURE_LENGTH,) == (329,)
    np.testing.assert_array_equal(vector[:308], vfh(points, normals))
    np.testing.assert_array_equal(vector[308:], expected["grsd"])
    legacy = features(points, normals, FeatureSettings(grsd_radius=0.08, legacy_binning=True))
    np.testing.assert_array_equal(legacy[:308], vfh(points, normals, legacy_binning=True))
    np.testing.assert_array_equal(legacy[308:], grsd(points, normals, radius=0.08))


def test_feature_settings_round_trip_through_json() -> None:
    chosen = FeatureSettings(normal_radius=0.025, grsd_radius=0.06, viewpoint=(0.0, -1.2, 0.5),
                             legacy_binning=True, grsd_reference="nearest")
    assert FeatureSettings.from_dict(json.loads(json.dumps(chosen.to_dict()))) == chosen
    assert chosen.to_dict()["grsd_reference"] == "nearest"
    assert FeatureSettings.from_dict({}) == FeatureSettings()
    assert FeatureSettings().grsd_reference == "pcl"
    # Models saved before grsd_reference existed store the other four settings only: they meant PCL's.
    old = {"normal_radius": 0.04, "grsd_radius": 0.05, "viewpoint": [0.0, 0.0, 0.0], "legacy_binning": False}
    assert FeatureSettings.from_dict(old).grsd_reference == "pcl"


@pytest.mark.parametrize("bad", ["PCL", "first", "", None, 1])
def test_an_unknown_grsd_reference_is_refused(bad: object) -> None:
    assert GRSD_REFERENCES == ("pcl", "nearest")
    with pytest.raises(ValueError, match="GRSD reference must be one of 'pcl', 'nearest'"):
        FeatureSettings(grsd_reference=bad)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="GRSD reference"):
        FeatureSettings.from_dict({"grsd_reference": bad})
    points, normals = curved_patch(np.random.default_rng(0), 50, 1.0)
    with pytest.raises(ValueError, match="GRSD reference"):
        grsd(points, normals, reference=bad)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="GRSD reference"):
        rsd_radii(points, normals, reference=bad)  # type: ignore[arg-type]


def test_chair_features_are_fast() -> None:
    raw = read_cloud(FIXTURES / "chair.pcd").points

    def run() -> np.ndarray:
        normals, _ = estimate_normals(raw)
        keep = np.isfinite(normals).all(axis=1)
        return features(raw[keep], normals[keep])

    run()
    start = time.process_time()
    vector = run()
    # normals + VFH + GRSD of 9,219 points: ~100 ms of CPU on this 2-core machine.
    assert time.process_time() - start < 0.6
    assert np.isfinite(vector).all()
