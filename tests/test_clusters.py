"""Euclidean cluster extraction (perception/clusters.py)."""

from __future__ import annotations

import time
import tracemalloc

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from qsn3d.perception import synth
from qsn3d.perception.clusters import cell_keys, euclidean_clusters, range_compressed, split_oversized
from qsn3d.perception.floor import DEPTH_NOISE_PER_M2
from qsn3d.perception.pipeline import drop_invalid, voxel_downsample


def _blob(rng: np.random.Generator, centre: tuple[float, float, float], n: int, side: float = 0.1) -> np.ndarray:
    """``n`` points filling a cube: about 1.4 cm apart for 400 points in 10 cm."""
    return rng.uniform(-side / 2, side / 2, (n, 3)) + centre


def _as_sets(clusters: list[np.ndarray]) -> set[frozenset[int]]:
    return {frozenset(members.tolist()) for members in clusters}


@pytest.mark.parametrize("method", ["grid", "kdtree"])
def test_separated_blobs_are_separate_clusters(method: str) -> None:
    rng = np.random.default_rng(0)
    points = np.vstack([_blob(rng, (0, 0, 2), 400), _blob(rng, (1, 0, 2), 300), _blob(rng, (0, 0, 3), 200)])
    clusters = euclidean_clusters(points, 0.03, min_size=10, method=method, range_knee=None)
    assert [len(members) for members in clusters] == [400, 300, 200]  # largest first
    assert _as_sets(clusters) == {
        frozenset(range(400)),
        frozenset(range(400, 700)),
        frozenset(range(700, 900)),
    }


@pytest.mark.parametrize("method", ["grid", "kdtree"])
def test_chain_links_shorter_than_the_tolerance_join(method: str) -> None:
    chain = np.column_stack([np.arange(0, 1, 0.015), np.zeros(67), np.full(67, 2.0)])  # 1.5 cm steps
    assert len(euclidean_clusters(chain, 0.02, min_size=1, method=method, range_knee=None)) == 1
    gapped = np.vstack([chain, chain + [1.2, 0, 0]])  # 20 cm apart
    assert len(euclidean_clusters(gapped, 0.02, min_size=1, method=method, range_knee=None)) == 2


def test_size_limits_drop_clusters() -> None:
    rng = np.random.default_rng(1)
    points = np.vstack([_blob(rng, (0, 0, 2), 500), _blob(rng, (2, 0, 2), 50), rng.uniform(5, 6, (3, 3))])
    clusters = euclidean_clusters(points, 0.03, min_size=40, max_size=400, range_knee=None)
    assert [len(members) for members in clusters] == [50]


def test_empty_input_and_bad_arguments() -> None:
    assert euclidean_clusters(np.zeros((0, 3))) == []
    with pytest.raises(ValueError, match="tolerance"):
        euclidean_clusters(np.zeros((5, 3)), tolerance=0)
    with pytest.raises(ValueError, match="method"):
        euclidean_clusters(np.zeros((5, 3)), method="dbscan")  # type: ignore[arg-type]


coordinates = arrays(np.float64, st.tuples(st.integers(2, 300), st.just(3)), elements=st.floats(-0.5, 0.5))


@settings(max_examples=40, deadline=None)
@given(points=coordinates, tolerance=st.floats(0.02, 0.2))
def test_grid_never_splits_what_the_exact_method_joins(points: np.ndarray, tolerance: float) -> None:
    exact = euclidean_clusters(points, tolerance, min_size=1, method="kdtree", range_knee=None)
    grid = euclidean_clusters(points, tolerance, min_size=1, method="grid", range_knee=None)
    grid_label = np.empty(len(points), dtype=int)
    for label, members in enumerate(grid):
        grid_label[members] = label
    for members in exact:
        assert len(set(grid_label[members].tolist())) == 1


@settings(max_examples=30, deadline=None)
@given(points=coordinates, tolerance=st.floats(0.02, 0.2), slab=st.integers(1, 50))
def test_slabs_give_the_same_clusters(points: np.ndarray, tolerance: float, slab: int) -> None:
    whole = euclidean_clusters(points, tolerance, min_size=1, method="kdtree", range_knee=None)
    slabbed = euclidean_clusters(points, tolerance, min_size=1, method="kdtree", range_knee=None, slab_points=slab)
    assert _as_sets(whole) == _as_sets(slabbed)


def test_exact_method_matches_brute_force() -> None:
    rng = np.random.default_rng(2)
    points = rng.uniform(0, 1, (250, 3))
    tolerance = 0.12
    distances = np.linalg.norm(points[:, None] - points[None], axis=2)
    labels = np.arange(len(points))
    for _ in range(len(points)):  # propagate the smallest label along links
        labels = np.where(distances < tolerance, labels[None, :], len(points)).min(axis=1)
    expected = {frozenset(np.flatnonzero(labels == label).tolist()) for label in np.unique(labels)}
    assert _as_sets(euclidean_clusters(points, tolerance, min_size=1, method="kdtree", range_knee=None)) == expected


def test_range_compression_keeps_directions_and_near_points() -> None:
    rng = np.random.default_rng(3)
    points = rng.uniform(-4, 4, (1000, 3))
    compressed = range_compressed(points, knee=1.3)
    ranges, new_ranges = np.linalg.norm(points, axis=1), np.linalg.norm(compressed, axis=1)
    near = ranges <= 1.3
    assert np.allclose(compressed[near], points[near])
    assert np.allclose(compressed / new_ranges[:, None], points / ranges[:, None])
    order = np.argsort(ranges)
    assert np.all(np.diff(new_ranges[order]) >= -1e-12)  # monotone: order along a ray is kept
    assert new_ranges[~near].max() < ranges[~near].max()


def test_range_compression_keeps_a_far_kinect_surface_whole() -> None:
    # A wall 4 m away: the Kinect's disparity steps there are ~5 cm apart along the rays.
    layout = {"camera": {"height": 1.0, "pitch_deg": 0}, "walls": [{"side": "back", "distance": 4.0}]}
    rendered = synth.render_scene(layout, 0)
    wall = voxel_downsample(rendered.points[rendered.labels == synth.LABEL_WALL], 0.01)
    plain = euclidean_clusters(wall, 0.02, min_size=50, range_knee=None, method="kdtree")
    compressed = euclidean_clusters(wall, 0.02, min_size=50, method="kdtree")
    assert len(plain) > 3  # shattered into terraces
    assert len(compressed) == 1 and len(compressed[0]) > 0.98 * len(wall)


def test_cell_keys_address_neighbours() -> None:
    points = np.array([[0.01, 0.01, 0.01], [0.11, 0.01, 0.01], [0.01, 0.11, 0.01], [0.01, 0.01, 0.11]])
    keys, strides = cell_keys(points, 0.1, margin=1)
    assert keys[1] - keys[0] == strides[0] and keys[2] - keys[0] == strides[1] and keys[3] - keys[0] == strides[2]


def test_a_full_frame_is_fast_and_small() -> None:
    layout = {
        "camera": {"height": 1.0, "pitch_deg": 15},
        "objects": [{"category": category, "x": x, "z": 2.5} for category, x in (("armChair", -1), ("stool", 0.5))],
    }
    points = drop_invalid(synth.render_layout(layout, 0)[0])  # ~300k points, floor included
    tracemalloc.start()
    start = time.perf_counter()
    clusters = euclidean_clusters(points, 0.03, min_size=100)
    elapsed = time.perf_counter() - start
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert clusters and elapsed < 2.0
    assert peak < 200e6  # bytes: bounded by the points, no distance matrix


# split_oversized: the cuts of a cluster no furniture can be.  Points are in the observer floor frame (y down,
# the floor at y = camera height), on 2 cm grids as a 1 cm voxel grid leaves a surface a few metres away.
CAMERA_HEIGHT = 1.2


def _box(x: tuple[float, float], z: tuple[float, float], top: float, step: float = 0.02) -> np.ndarray:
    """The top and the four sides of a box standing on the floor (heights 0 to ``top``)."""
    xs, zs, hs = (np.arange(low, high + step / 2, step) for low, high in (x, z, (0.0, top)))
    faces = [np.stack(np.meshgrid(xs, zs, [top]), -1).reshape(-1, 3)[:, [0, 2, 1]]]  # top: (x, h, z)
    for fixed_x in x:
        faces.append(np.stack(np.meshgrid([fixed_x], hs, zs), -1).reshape(-1, 3))
    for fixed_z in z:
        faces.append(np.stack(np.meshgrid(xs, hs, [fixed_z]), -1).reshape(-1, 3))
    points = np.vstack(faces)  # (x, height, z)
    return np.column_stack([points[:, 0], CAMERA_HEIGHT - points[:, 1], points[:, 2]])


def _wall(x: tuple[float, float], z: float, top: float, step: float = 0.02) -> np.ndarray:
    xs, hs = np.arange(x[0], x[1] + step / 2, step), np.arange(0.0, top + step / 2, step)
    grid = np.stack(np.meshgrid(xs, hs), -1).reshape(-1, 2)
    return np.column_stack([grid[:, 0], CAMERA_HEIGHT - grid[:, 1], np.full(len(grid), z)])


def _owner(parts: list[np.ndarray], pieces: list[np.ndarray]) -> list[list[float]]:
    """For each piece, the share of its points from each part (parts stacked in order)."""
    bounds = np.cumsum([0] + [len(part) for part in parts])
    return [[float(np.mean((piece >= low) & (piece < high))) for low, high in zip(bounds, bounds[1:], strict=False)]
            for piece in pieces]


def test_two_boxes_joined_by_a_thin_bridge_are_cut_apart() -> None:
    # Two low cabinets 2 m apart joined by a 4 cm rail on the floor: one 4.4 m cluster, longer than furniture.
    left, right = _box((-2.2, -1.2), (3.0, 3.6), 0.8), _box((0.8, 1.8), (3.0, 3.6), 0.8)
    rail = _box((-1.2, 0.8), (3.28, 3.32), 0.04)
    points = np.vstack([left, right, rail])
    whole = euclidean_clusters(points, 0.03, min_size=100, range_knee=None)
    assert len(whole) == 1  # what the clustering alone gives
    pieces = split_oversized(points, whole, CAMERA_HEIGHT, tolerance=0.03, min_size=100, range_knee=None)
    shares = _owner([left, right, rail], pieces)
    assert len(pieces) == 2, shares
    assert sorted(round(max(share[:2]), 2) for share in shares) == [1.0, 1.0]  # each piece is one cabinet
    for box in (left, right):
        assert max(len(piece) for piece in pieces) >= 0.9 * len(box)


def test_a_box_flush_against_a_wall_is_cut_from_the_wall() -> None:
    # A 4 m wall 2.5 m high (too tall for furniture) with a chest of drawers standing against it.
    wall, chest = _wall((-2.0, 2.0), 4.0, 2.5), _box((-0.4, 0.4), (3.55, 3.99), 1.0)
    points = np.vstack([wall, chest])
    whole = euclidean_clusters(points, 0.03, min_size=100, range_knee=None)
    assert len(whole) == 1
    pieces = split_oversized(points, whole, CAMERA_HEIGHT, tolerance=0.03, min_size=100, range_knee=None)
    assert len(pieces) == 1
    wall_share, chest_share = _owner([wall, chest], pieces)[0]
    assert wall_share == 0.0 and chest_share == 1.0
    protruding = np.flatnonzero(chest[:, 2] <= 3.85) + len(wall)  # what stands out more than 15 cm stays
    assert set(protruding.tolist()) <= set(pieces[0].tolist())


def test_a_far_noisy_wall_is_cut_whole_and_the_furniture_before_it_kept_whole() -> None:
    # 6 m away the Kinect's depth noise (k·r², about 6 cm) spreads the wall 20 cm deep across the floor plane:
    # all of it goes, and the noisy sideboard before it stays one piece (its front whole).
    rng = np.random.default_rng(4)
    wall, sideboard = _wall((-2.5, 2.5), 6.0, 2.4), _box((-0.7, 0.7), (5.4, 5.95), 0.9)

    def noisy(points: np.ndarray) -> np.ndarray:
        ranges = np.linalg.norm(points, axis=1, keepdims=True)
        return points + points / ranges * rng.normal(0, DEPTH_NOISE_PER_M2, (len(points), 1)) * ranges**2

    points = np.vstack([noisy(wall), noisy(sideboard)])
    whole = euclidean_clusters(points, 0.03, min_size=100)
    assert len(whole) == 1
    pieces = split_oversized(points, whole, CAMERA_HEIGHT, tolerance=0.03, min_size=100)
    shares = _owner([wall, sideboard], pieces)
    assert len(pieces) == 1, shares
    assert shares[0][0] < 0.02
    front = np.flatnonzero(sideboard[:, 2] <= 5.7) + len(wall)  # 30 cm and more in front of the wall
    assert np.isin(front, pieces[0]).mean() > 0.97


def test_clusters_furniture_can_be_are_left_alone() -> None:
    chair = _box((-0.25, 0.25), (2.0, 2.5), 0.9)
    table = _box((0.6, 2.1), (2.0, 2.9), 0.75)
    points = np.vstack([chair, table])
    clusters = euclidean_clusters(points, 0.03, min_size=100, range_knee=None)
    pieces = split_oversized(points, clusters, CAMERA_HEIGHT, tolerance=0.03, min_size=100, range_knee=None)
    assert _as_sets(pieces) == _as_sets(clusters)
