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
from qsn3d.perception.clusters import (
    DebrisSettings,
    WeakLinkSettings,
    cell_keys,
    euclidean_clusters,
    floor_debris,
    range_compressed,
    split_oversized,
    split_weak_links,
)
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


# floor_debris: the skin of points a real floor leaves just above the floor stage's band.


def _skin(x: tuple[float, float], z: tuple[float, float], height: float = 0.03, step: float = 0.02) -> np.ndarray:
    xs, zs = np.arange(x[0], x[1] + step / 2, step), np.arange(z[0], z[1] + step / 2, step)
    grid = np.stack(np.meshgrid(xs, zs), -1).reshape(-1, 2)
    return np.column_stack([grid[:, 0], np.full(len(grid), CAMERA_HEIGHT - height), grid[:, 1]])


def test_a_skin_along_the_floor_between_two_pieces_is_debris() -> None:
    # A chest and a sideboard 1.2 m apart along a wall, a 3 cm skin of carpet noise between them: one cluster
    # at 3 cm until the skin goes; the skin's points are debris, none of the furniture's.
    chest, sideboard = _box((-0.4, 0.4), (5.0, 5.45), 1.0), _box((-0.4, 0.4), (3.0, 3.8), 0.9)
    skin = _skin((-0.3, 0.3), (3.84, 4.96))
    points = np.vstack([chest, sideboard, skin])
    assert len(euclidean_clusters(points, 0.03, min_size=100, range_knee=None)) == 1
    debris = floor_debris(points, CAMERA_HEIGHT)
    in_skin = np.arange(len(points)) >= len(chest) + len(sideboard)
    assert not debris[~in_skin].any()  # furniture rises out of its cells: its low points are kept
    assert debris[in_skin].mean() > 0.9  # all of the skin but what lies in the furniture's own cells
    kept = np.flatnonzero(~debris)
    assert len(euclidean_clusters(points[kept], 0.03, min_size=100, range_knee=None)) == 2


def test_the_low_feet_of_a_table_next_to_its_column_are_no_debris() -> None:
    # A pedestal table: a 0.1 m column to 0.75 m and a cross of flat feet 3 cm high reaching 0.25 m from it.
    column = _box((-0.05, 0.05), (2.95, 3.05), 0.75)
    feet = np.vstack([_skin((-0.3, 0.3), (2.98, 3.02)), _skin((-0.02, 0.02), (2.7, 3.3))])
    points = np.vstack([column, feet])
    assert not floor_debris(points, CAMERA_HEIGHT).any()
    # The same feet 0.4 m long reach farther from the column than a foot does: a skin.
    long_feet = _skin((-0.02, 0.02), (2.55, 3.45))
    assert floor_debris(np.vstack([column, long_feet]), CAMERA_HEIGHT, DebrisSettings(reach=0.3)).any()


def test_floor_debris_without_low_points_or_without_anything_standing() -> None:
    assert not floor_debris(np.zeros((0, 3)), CAMERA_HEIGHT).any()
    box = _box((0.0, 0.5), (2.0, 2.5), 0.6)
    high = box[CAMERA_HEIGHT - box[:, 1] > 0.1]
    assert not floor_debris(high, CAMERA_HEIGHT).any()
    assert floor_debris(_skin((0.0, 1.0), (2.0, 3.0)), CAMERA_HEIGHT).all()  # a rug's edge alone: nothing rises


# split_weak_links: pieces of furniture that a chain of points within the tolerance joins.


def _bridge(start: tuple[float, float, float], stop: tuple[float, float, float], step: float) -> np.ndarray:
    """Points from ``start`` to ``stop`` (x, height, z) ``step`` apart: a chain of flying pixels."""
    a, b = np.array(start), np.array(stop)
    count = int(np.ceil(np.linalg.norm(b - a) / step)) + 1
    chain = a + np.linspace(0.0, 1.0, count)[:, None] * (b - a)
    return np.column_stack([chain[:, 0], CAMERA_HEIGHT - chain[:, 1], chain[:, 2]])


def test_two_chairs_joined_by_a_chain_of_flying_pixels_are_cut_apart() -> None:
    # Two chair-sized boxes 0.3 m apart, a chain of points 2.5 cm apart between their seats: one cluster at
    # 3 cm, two at 2 cm. Every point of the cluster goes to one of the two, the chain split between them.
    left, right = _box((-0.7, -0.2), (2.0, 2.5), 0.9, step=0.012), _box((0.1, 0.6), (2.0, 2.5), 0.9, step=0.012)
    chain = _bridge((-0.19, 0.45, 2.25), (0.09, 0.45, 2.25), 0.025)
    points = np.vstack([left, right, chain])
    whole = euclidean_clusters(points, 0.03, min_size=100, range_knee=None)
    assert len(whole) == 1
    pieces = split_weak_links(points, whole, CAMERA_HEIGHT, range_knee=None)
    assert len(pieces) == 2
    assert sum(len(piece) for piece in pieces) == len(points)
    shares = _owner([left, right, chain], pieces)
    assert all(max(share[:2]) > 0.99 for share in shares), shares
    for piece, box in zip(sorted(pieces, key=lambda p: points[p, 0].mean()), (left, right), strict=True):
        assert np.isin(np.arange(len(box)) + (0 if box is left else len(left)), piece).all()


def test_a_seat_over_its_base_joined_weakly_stays_one_chair() -> None:
    # A chair: a 0.6 m pedestal base 0.25 m high (furniture-sized on its own) and a seat with a back over it,
    # joined only by a chain of points 2.5 cm apart: they stand on each other, so the chair is not cut.
    base = _box((-0.3, 0.3), (2.0, 2.6), 0.25, step=0.012)
    seat = _box((-0.25, 0.25), (2.05, 2.55), 0.95, step=0.012)
    seat = seat[CAMERA_HEIGHT - seat[:, 1] > 0.5]  # the seat and the back, from 0.5 m up
    column = _bridge((0.25, 0.26, 2.3), (0.25, 0.5, 2.3), 0.025)  # up the side of the seat
    points = np.vstack([base, seat, column])
    whole = euclidean_clusters(points, 0.03, min_size=100, range_knee=None)
    assert len(whole) == 1
    assert _as_sets(split_weak_links(points, whole, CAMERA_HEIGHT, range_knee=None)) == _as_sets(whole)
    # What keeps it whole is that the two stand on each other (not that one is too small to be furniture).
    apart = WeakLinkSettings(max_shared=1.0)
    assert len(split_weak_links(points, whole, CAMERA_HEIGHT, apart, range_knee=None)) == 2


def test_a_table_with_a_leg_joined_weakly_stays_one_table() -> None:
    # A leg (5 cm square) that the tighter tolerance cuts from its table is no piece of furniture: it goes back.
    table = _box((0.0, 1.2), (3.0, 3.8), 0.75, step=0.012)
    table = table[CAMERA_HEIGHT - table[:, 1] > 0.7]  # the top and its edges
    leg = _box((1.3, 1.35), (3.4, 3.45), 0.7, step=0.012)
    link = _bridge((1.22, 0.72, 3.42), (1.3, 0.7, 3.42), 0.025)
    points = np.vstack([table, leg, link])
    whole = euclidean_clusters(points, 0.03, min_size=50, range_knee=None)
    assert len(whole) == 1
    assert _as_sets(split_weak_links(points, whole, CAMERA_HEIGHT, range_knee=None)) == _as_sets(whole)


def test_floor_skin_left_over_by_a_cut_is_dropped() -> None:
    # Two boxes joined by a chain, and a patch of floor skin (3 cm high) hanging off one of them that only the
    # 3 cm tolerance joins: the cut drops the skin instead of stretching a box's footprint with it.
    left, right = _box((-0.7, -0.2), (2.0, 2.5), 0.9, step=0.012), _box((0.1, 0.6), (2.0, 2.5), 0.9, step=0.012)
    chain = _bridge((-0.19, 0.45, 2.25), (0.09, 0.45, 2.25), 0.025)
    skin = _skin((-0.6, -0.3), (2.525, 3.2), step=0.025)
    points = np.vstack([left, right, chain, skin])
    whole = euclidean_clusters(points, 0.03, min_size=100, range_knee=None)
    assert len(whole) == 1
    pieces = split_weak_links(points, whole, CAMERA_HEIGHT, range_knee=None)
    assert len(pieces) == 2
    skin_rows = np.arange(len(skin)) + len(left) + len(right) + len(chain)
    assert not np.isin(skin_rows, np.concatenate(pieces)).any()


def test_weak_links_leave_small_and_single_clusters_alone() -> None:
    chair = _box((-0.25, 0.25), (2.0, 2.5), 0.9, step=0.012)
    clusters = euclidean_clusters(chair, 0.03, min_size=100, range_knee=None)
    assert _as_sets(split_weak_links(chair, clusters, CAMERA_HEIGHT, range_knee=None)) == _as_sets(clusters)
    assert split_weak_links(chair, [], CAMERA_HEIGHT) == []
    few = WeakLinkSettings(max_points=100)  # a cluster this big is left alone
    assert _as_sets(split_weak_links(chair, clusters, CAMERA_HEIGHT, few, range_knee=None)) == _as_sets(clusters)
