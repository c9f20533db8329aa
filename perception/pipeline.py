"""Live mode (paper, Section 4.1, Fig. 5): a point cloud in, perceived objects out.

Stages, each its own function and each timed (milliseconds, in ``Segmentation.timings``):

1. ``finite``   — drop NaN/inf rows (an organised Kinect frame has one per missing return);
2. ``voxel``    — voxel-grid downsampling (mean of each occupied cube, like PCL's VoxelGrid);
3. ``floor``    — RANSAC floor plane and the camera → observer floor frame transform;
4. ``walls``    — large vertical planes removed;
5. ``clusters`` — Euclidean cluster extraction (and re-joining of fragments stacked above each other, then
   the cutting of clusters no furniture can be: walls the wall stage missed, see ``split_oversized``);
6. ``geometry`` — centre, size and orientation of each cluster;
7. ``classify`` — only in :func:`perceive`: normals and the category of each cluster.

Frames: input points are in the camera frame (x right, y down, z forward).  Clusters and perceived
objects are in the observer floor frame: origin at the camera, y along the floor normal pointing down
(the floor is ``y = camera_height``), z the optical axis projected onto the floor, x = y × z (right).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Literal

import numpy as np
from qsn3d.perception.camera import KINECT_V1
from qsn3d.perception.clusters import (
    DebrisSettings,
    SplitSettings,
    WeakLinkSettings,
    cell_keys,
    euclidean_clusters,
    floor_debris,
    split_oversized,
    split_weak_links,
)
from qsn3d.perception.floor import (
    EmptyCloudError,
    Floor,
    FloorSettings,
    NoFloorError,
    Walls,
    WallSettings,
    find_floor,
    find_walls,
    to_frame,
)
from qsn3d.perception.geometry import GeometrySettings, ObjectGeometry, footprint_rectangle, object_geometry
from qsn3d.perception.normals import estimate_normals
from qsn3d.perception.numeric import finite_rows, one_blas_thread, percentile, ranges_of
from scipy.spatial import cKDTree

__all__ = [
    "Classifier",
    "Cluster",
    "EmptyCloudError",
    "HiddenBase",
    "MergeSettings",
    "NoFloorError",
    "SegmentSettings",
    "Segmentation",
    "drop_invalid",
    "merge_stacked_fragments",
    "perceive",
    "segment",
    "voxel_downsample",
    "voxel_grid",
]

# Elevation of a Kinect v1 image's top row above the optical axis, to the tenth of a degree the wall rule was
# tuned with (24.52° exactly; find_walls allows a degree's margin); pass
# SegmentSettings(walls=WallSettings(top_of_view_deg=...)) for another camera, or None when it is unknown.
KINECT_TOP_OF_VIEW_DEG = round(KINECT_V1.top_of_view_deg, 1)

# (cluster_points, cluster_normals), camera frame, → (category, confidence) or None (not recognised).
Classifier = Callable[[np.ndarray, np.ndarray], "tuple[str, float] | None"]


@dataclass(frozen=True)
class Cluster:
    points: np.ndarray  # (M,3) observer floor frame
    points_camera: np.ndarray  # (M,3) camera frame (what the classifier and VFH's viewpoint expect)
    geometry: ObjectGeometry
    colours: np.ndarray | None = None  # (M,3) uint8 RGB when the cloud has colour


@dataclass
class Segmentation:
    clusters: list[Cluster]
    floor: Floor
    walls: Walls
    points_camera: np.ndarray  # (K,3) the downsampled cloud the stages worked on
    labels: np.ndarray  # (K,) cluster index, -1 floor, -2 wall, -3 unclustered
    timings: dict[str, float] = field(default_factory=dict)  # stage → milliseconds

    @property
    def camera_to_floor(self) -> np.ndarray:
        return self.floor.camera_to_floor

    @property
    def camera_height(self) -> float:
        return self.floor.camera_height


@contextmanager
def _timed(timings: dict[str, float], stage: str) -> Iterator[None]:
    start = time.perf_counter()
    yield
    timings[stage] = timings.get(stage, 0.0) + 1000.0 * (time.perf_counter() - start)


def drop_invalid(points: np.ndarray) -> np.ndarray:
    """The finite rows of an (N,3) cloud; raises EmptyCloudError if there are none."""
    return _finite(points, None)[0]


def _finite(points: np.ndarray, colours: np.ndarray | None) -> tuple[np.ndarray, np.ndarray | None]:
    """The finite rows of an (N,3) cloud and the same rows of its colours."""
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"expected an (N, 3) array of points, got shape {points.shape}")
    if colours is not None and (colours.ndim != 2 or colours.shape != points.shape):
        raise ValueError(f"expected (N, 3) colours for {len(points)} points, got shape {colours.shape}")
    finite = finite_rows(points)
    # np.compress copies whole rows; boolean indexing of an (N,3) array is about five times slower.
    everything = bool(finite.all())
    valid = points if everything else np.compress(finite, points, axis=0)
    if colours is not None and not everything:
        colours = np.compress(finite, colours, axis=0)
    if len(valid) == 0:
        raise EmptyCloudError(
            "the point cloud is empty" if len(points) == 0 else f"all {len(points)} points are NaN or infinite"
        )
    return valid, colours


def voxel_downsample(
    points: np.ndarray, voxel: float, return_inverse: bool = False
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Mean of the (finite) points in each occupied cube of side ``voxel`` metres, ordered by cube.

    With ``return_inverse``, also the index of each input point's cube (N,).  Sorting int64 cube keys
    once and summing with ``bincount`` keeps a 300k-point frame near 15 ms.
    """
    means, inverse, _ = voxel_grid(points, voxel)
    return (means, inverse) if return_inverse else means


def voxel_grid(points: np.ndarray, voxel: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(means (M,3), inverse (N,), one (M,))``: the cube means, each point's cube, and the index of one
    input point in each cube (whose colour stands for the cube's: cheaper than averaging colours)."""
    n = len(points)
    if n == 0:
        return np.zeros((0, 3)), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    if voxel <= 0:
        raise ValueError(f"voxel size must be positive, got {voxel}")
    keys, _ = cell_keys(points, voxel)
    order = np.argsort(keys)
    sorted_keys = keys[order]
    new_cell = np.empty(n, dtype=bool)
    new_cell[0] = True
    np.not_equal(sorted_keys[1:], sorted_keys[:-1], out=new_cell[1:])
    inverse = np.empty(n, dtype=np.int64)
    inverse[order] = np.cumsum(new_cell) - 1
    m = int(new_cell.sum())
    counts = np.bincount(inverse, minlength=m)
    means = np.empty((m, 3))
    for axis in range(3):
        means[:, axis] = np.bincount(inverse, weights=np.ascontiguousarray(points[:, axis]), minlength=m) / counts
    return means, inverse, order[new_cell]


@dataclass(frozen=True)
class MergeSettings:
    """When :func:`merge_stacked_fragments` joins two clusters into one object (see its rules)."""

    inside_fraction: float = 0.6  # of one's footprint inside the other's rectangle, at least
    margin: float = 0.03  # metres: the rectangle is widened by this for stacked clusters ...
    fragment_margin: float = 0.08  # ... and by this for a small fragment
    fragment_ratio: float = 0.2  # a fragment has at most this share of the other's points
    max_overlap: float = 0.3  # stacked: the height ranges overlap by at most this share of the shorter
    thin_extent: float = 0.12  # metres: a thin cluster's footprint one way, at most (a leg)
    thin_ratio: float = 0.5  # a thin cluster has at most this share of the other's points ...
    thin_reach: float = 0.35  # ... and lies within this many metres of it on the floor
    floating_height: float = 0.12  # metres above the floor: a cluster with few points this low floats ...
    floating_points: int = 5  # ... fewer than this many
    floating_reach: float = 0.6  # metres: a floating cluster joins the nearest cluster within this


def merge_stacked_fragments(
    points_floor: np.ndarray,
    clusters: list[np.ndarray],
    camera_height: float,
    settings: MergeSettings | None = None,
    *,
    base_hidden: Callable[[np.ndarray], bool] | None = None,
) -> list[np.ndarray]:
    """Re-join the pieces of one object that occlusion cut apart.  Furniture stands on the floor and
    pieces of furniture do not stand inside each other's footprint, so two clusters are joined when (the
    names are fields of ``settings``, :class:`MergeSettings`)

    * most (``inside_fraction``) of one's footprint (points projected on the floor) lies inside the
      minimum-area rectangle of the other's, widened by ``margin``, and they are stacked (their height
      ranges, 5th to 95th percentile, overlap by at most ``max_overlap`` of the shorter): the base of an
      office chair whose joint with the seat is hidden under the seat; or
    * the same with a cluster at most ``fragment_ratio`` of the other's size, at any height, within
      ``fragment_margin``: a chair leg whose top the seat occludes, the inside of a bin seen through its
      opening; or
    * one is thin (its footprint within ``thin_extent`` one way: a leg, or two legs and a rung), at most
      ``thin_ratio`` of the other's size, no taller, and within ``thin_reach`` of it on the floor: the
      far legs of a stool or a chair whose tops the seat hides; or
    * one floats (fewer than ``floating_points`` of the points of the group the rules above put it in
      are within ``floating_height`` of the floor) and the other is the cluster nearest to it on the
      floor, in another group, within ``floating_reach``, and not in front of it: a table top whose leg
      joins it out of sight.  (A cluster floating behind a nearer one is an object whose legs that one
      hides.)  A cluster for which ``base_hidden(members)`` is true (see :class:`HiddenBase`) does not
      float: the bottom of the image or a nearer object hides its base.

    A stool pushed under a table is joined to the table: a known limit of the rule.
    """
    settings = settings or MergeSettings()
    thin_reach = settings.thin_reach
    if len(clusters) < 2:
        return clusters
    footprints = [np.take(points_floor, members, axis=0)[:, [0, 2]] for members in clusters]
    rectangles = [footprint_rectangle(xz) for xz in footprints]
    spans = [camera_height - percentile(points_floor[members, 1], [95, 5]) for members in clusters]  # heights
    parent = list(range(len(clusters)))

    def root(index: int) -> int:
        while parent[index] != index:
            index = parent[index]
        return index

    def join(first: int, second: int) -> None:
        parent[max(root(first), root(second))] = min(root(first), root(second))

    for first in range(len(clusters)):
        for second in range(first + 1, len(clusters)):
            if root(first) == root(second):
                continue
            (low_first, high_first), (low_second, high_second) = spans[first], spans[second]
            overlap = min(high_first, high_second) - max(low_first, low_second)
            stacked = overlap <= settings.max_overlap * min(high_first - low_first, high_second - low_second)
            for inner, outer in ((first, second), (second, first)):
                small = len(clusters[inner]) <= settings.fragment_ratio * len(clusters[outer])
                if not (small or stacked):
                    continue
                axes, extents, centre = rectangles[outer]
                widen = settings.fragment_margin if small else settings.margin
                offsets = np.abs((footprints[inner] - centre) @ axes.T)
                if (offsets <= extents / 2 + widen).all(axis=1).mean() >= settings.inside_fraction:
                    join(first, second)
                    break
    sparse = [xz[:: max(1, len(xz) // 300)] for xz in footprints]  # a few hundred points are enough
    ranges = [float(np.median(np.linalg.norm(np.take(points_floor, members[:: max(1, len(members) // 300)], axis=0),
                                             axis=1))) for members in clusters]
    trees = [cKDTree(xz) for xz in sparse]
    for index, members in enumerate(clusters):  # thin pieces: legs whose joint is hidden
        if min(rectangles[index][1]) > settings.thin_extent:
            continue
        for other in range(len(clusters)):
            if (
                other != index
                and len(members) <= settings.thin_ratio * len(clusters[other])
                and spans[index][1] <= spans[other][1] + settings.margin
                and trees[other].query(sparse[index], distance_upper_bound=thin_reach)[0].min() <= thin_reach
            ):
                join(index, other)
                break
    near_floor = [int(np.count_nonzero(points_floor[members, 1] > camera_height - settings.floating_height))
                  for members in clusters]
    grounded: dict[int, int] = {}  # group root -> points near the floor, over the rules above
    for index in range(len(clusters)):
        grounded[root(index)] = grounded.get(root(index), 0) + near_floor[index]
    groups_before = [root(index) for index in range(len(clusters))]
    for index in range(len(clusters)):
        if grounded[groups_before[index]] >= settings.floating_points:
            continue  # it (or the group it belongs to) stands on the floor
        if base_hidden is not None and base_hidden(clusters[index]):
            continue  # the bottom of the image or a nearer object hides its base
        gaps = np.array(
            [
                trees[index].query(sparse[other], distance_upper_bound=settings.floating_reach)[0].min()
                if groups_before[other] != groups_before[index] and ranges[other] >= ranges[index] - 0.1
                else np.inf
                for other in range(len(clusters))
            ]
        )
        nearest = int(np.argmin(gaps))
        if gaps[nearest] <= settings.floating_reach:
            join(index, nearest)
    groups: dict[int, list[np.ndarray]] = {}
    for index, members in enumerate(clusters):
        groups.setdefault(root(index), []).append(members)
    merged = [np.sort(np.concatenate(parts)) for parts in groups.values()]
    merged.sort(key=lambda members: (-len(members), int(members[0])))
    return merged


class HiddenBase:
    """Whether a cluster's base is out of sight, for clusters of one camera-frame cloud (the whole
    downsampled frame, floor included).  Rays are binned by their slopes x/z and y/z (``bin_slope``, about
    half a degree); in each image column of the cluster, the ``below_bins`` bins under its lowest bin are
    looked at.  The base is hidden when, in most of its columns, a point there is ``nearer`` metres nearer
    than the cluster (another object in front of it), or when the cluster reaches within ``edge_bins`` of
    the lowest ray of the frame (the image's bottom edge, estimated from the points themselves so that
    any camera works).  Only clusters that seem to float are asked about, so the rays are binned on the
    first question, and most frames (where nothing floats) never pay for it."""

    def __init__(self, points_camera: np.ndarray, *, bin_slope: float = 0.0087, below_bins: int = 3,
                 nearer: float = 0.15, edge_bins: float = 1.0) -> None:
        self.points_camera = points_camera
        self.bin_slope, self.below_bins, self.nearer, self.edge_bins = bin_slope, below_bins, nearer, edge_bins

    @cached_property
    def _rays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """(column, row, range) of every point, and the row of the lowest ray."""
        points = self.points_camera
        z = np.maximum(points[:, 2], 1e-6)
        column = points[:, 0] / z / self.bin_slope
        row = points[:, 1] / z / self.bin_slope
        ranges = ranges_of(points)
        return column, row, ranges, float(row.max()) if len(row) else 0.0

    def __call__(self, members: np.ndarray) -> bool:
        """``members``: indices into the cloud given to the constructor."""
        if len(members) == 0:
            return False
        column, row, ranges, bottom = self._rays
        rows = row[members]
        if rows.max() >= bottom - self.edge_bins:
            return True  # the bottom of the image cuts it off
        columns = np.floor(column[members]).astype(np.int64)
        first, last = int(columns.min()), int(columns.max())
        # The cluster's own columns only (a z-up cloud's slopes span millions of bins: no array that long).
        used, index = np.unique(columns, return_inverse=True)
        lowest = np.full(len(used), -np.inf)
        np.maximum.at(lowest, index.ravel(), rows)
        # The points of the cloud just under the cluster: its columns, from its top to below its lowest row.
        window = np.flatnonzero((column >= first) & (column < last + 1)
                                & (row >= rows.min()) & (row < rows.max() + self.below_bins))
        window = window[ranges[window] < np.median(ranges[members]) - self.nearer]
        if len(window) == 0:
            return False
        under_columns = np.floor(column[window]).astype(np.int64)
        under = np.minimum(np.searchsorted(used, under_columns), len(used) - 1)
        mine = used[under] == under_columns  # a column without a point of the cluster has nothing to be under
        under, window = under[mine], window[mine]
        depth = row[window] - lowest[under]  # bins under the cluster's lowest point in that column
        occluded = np.zeros(len(used), dtype=bool)
        occluded[under[(depth > 0) & (depth <= self.below_bins)]] = True
        return bool(occluded.mean() > 0.5)


@dataclass(frozen=True)
class SegmentSettings:
    """How :func:`segment` works through a cloud, stage by stage (see the module docstring)."""

    voxel: float | None = 0.01  # metres: the voxel grid's cube side (None or 0: no downsampling)
    floor: FloorSettings = FloorSettings()  # the floor plane (find_floor)
    remove_walls: bool = True  # whether large vertical planes are removed (find_walls) ...
    walls: WallSettings = WallSettings(top_of_view_deg=KINECT_TOP_OF_VIEW_DEG)  # ... and how they are found
    cluster_tolerance: float = 0.03  # metres: Euclidean clustering's neighbour distance
    min_cluster_size: int = 100  # points, at least, in a cluster
    max_cluster_size: int | None = None  # points, at most, in a cluster (None: no limit)
    cluster_method: Literal["grid", "kdtree"] = "grid"  # euclidean_clusters' neighbour search
    split_oversized: bool = True  # whether clusters no furniture can be are cut into pieces ...
    split: SplitSettings = SplitSettings()  # ... and how (split_oversized)
    drop_debris: bool = True  # whether the floor's skin left above its band is dropped before clustering ...
    debris: DebrisSettings = DebrisSettings()  # ... and what it is (floor_debris)
    split_weak: bool = True  # whether clusters that pieces of furniture make together are cut ...
    weak_links: WeakLinkSettings = WeakLinkSettings()  # ... and when (split_weak_links)
    merge_fragments: bool = True  # whether the pieces of one object are re-joined ...
    merge: MergeSettings = MergeSettings()  # ... and when (merge_stacked_fragments)
    geometry: GeometrySettings = GeometrySettings()  # seats and backs (object_geometry)
    background_facing: Literal["paper", "plane"] = "paper"  # where an object with only a back faces


def segment(
    cloud_points: np.ndarray,
    settings: SegmentSettings | None = None,
    *,
    seed: int = 0,
    colours: np.ndarray | None = None,
) -> Segmentation:
    """Clusters with their geometry, in the observer floor frame, from a camera-frame cloud (N,3), and
    with ``colours`` ((N,3) uint8 RGB, rows as the cloud's) each cluster's colours.  ``seed`` seeds the
    floor's and the walls' RANSAC, and (plus the cluster's index) each cluster's geometry.

    Raises EmptyCloudError (no finite point) or NoFloorError (no floor), both ValueErrors.
    """
    # Every matrix product here is tiny ((N,3) by (3,3)); BLAS threads only contend for the cores.
    with one_blas_thread():
        return _segment(cloud_points, settings or SegmentSettings(), seed, colours)


def _segment(
    cloud_points: np.ndarray, settings: SegmentSettings, seed: int, colours: np.ndarray | None
) -> Segmentation:
    timings: dict[str, float] = {}
    with _timed(timings, "finite"):
        points, colours = _finite(cloud_points, None if colours is None else np.asarray(colours))
    with _timed(timings, "voxel"):
        if settings.voxel:
            points, _, one = voxel_grid(points, settings.voxel)
            colours = None if colours is None else np.take(colours, one, axis=0)
    with _timed(timings, "floor"):
        floor = find_floor(points, settings.floor, seed=seed)
        above = np.flatnonzero(~floor.mask)
        points_floor = to_frame(floor.camera_to_floor, np.take(points, above, axis=0))
    with _timed(timings, "walls"):
        if settings.remove_walls:
            walls = find_walls(
                points_floor, floor.camera_height, settings.walls, camera_to_floor=floor.camera_to_floor, seed=seed
            )
        else:
            walls = Walls([], np.zeros(len(points_floor), dtype=bool))
        objects = np.flatnonzero(~walls.mask)
        if settings.drop_debris:
            objects = objects[~floor_debris(np.take(points_floor, objects, axis=0), floor.camera_height,
                                            settings.debris)]
    with _timed(timings, "clusters"):
        objects_floor = np.take(points_floor, objects, axis=0)  # gathered once for every step below
        found = euclidean_clusters(
            objects_floor,
            settings.cluster_tolerance,
            settings.min_cluster_size,
            settings.max_cluster_size,
            method=settings.cluster_method,
        )
        if settings.merge_fragments:
            hidden = HiddenBase(points)
            found = merge_stacked_fragments(objects_floor, found, floor.camera_height, settings.merge,
                                            base_hidden=lambda members: hidden(above[objects[members]]))
        if settings.split_oversized:
            found = split_oversized(objects_floor, found, floor.camera_height, settings.split,
                                    tolerance=settings.cluster_tolerance, min_size=settings.min_cluster_size)
            if settings.merge_fragments:
                # What the cut separated that stands on each other (a chair's seat cut from its base, with the
                # wall the chair was joined to) is one object again.
                found = merge_stacked_fragments(objects_floor, found, floor.camera_height, settings.merge,
                                                base_hidden=lambda members: hidden(above[objects[members]]))
        if settings.split_weak:
            found = split_weak_links(objects_floor, found, floor.camera_height, settings.weak_links)
    with _timed(timings, "geometry"):
        clusters = []
        labels = np.full(len(points), -3, dtype=np.int64)
        labels[floor.mask] = -1
        labels[above[walls.mask]] = -2
        for index, members in enumerate(found):
            rows = objects[members]
            labels[above[rows]] = index
            cluster_points = np.take(points_floor, rows, axis=0)
            geometry = object_geometry(cluster_points, floor.camera_height, settings.geometry, seed=seed + index,
                                       background_facing=settings.background_facing)
            clusters.append(Cluster(cluster_points, np.take(points, above[rows], axis=0), geometry,
                                    None if colours is None else np.take(colours, above[rows], axis=0)))
    timings["total"] = sum(timings.values())
    return Segmentation(clusters, floor, walls, points, labels, timings)


def _rounded(values: np.ndarray, digits: int = 4) -> list[float]:
    return [round(float(value), digits) + 0.0 for value in values]  # + 0.0 turns -0.0 into 0.0


def perceived_object(cluster: Cluster, index: int, category: str, confidence: float) -> dict[str, Any]:
    """One cluster in the scene format."""
    geometry = cluster.geometry
    return {
        "id": f"object_{index}",
        "category": category,
        "confidence": round(float(confidence), 4),
        "centre": _rounded(geometry.centre),
        "size": _rounded(geometry.size),
        "facing": None if geometry.facing is None else _rounded(geometry.facing, 6),
    }


@dataclass
class Perception:
    objects: list[dict[str, Any]]  # scene format, observer floor frame
    segmentation: Segmentation
    timings: dict[str, float]  # stage → milliseconds, classification included


def perceive(
    points: np.ndarray,
    classifier: Classifier | None = None,
    settings: SegmentSettings | None = None,
    *,
    seed: int = 0,
    colours: np.ndarray | None = None,
    normal_radius: float = 0.03,
    keep_unrecognised: bool = False,
) -> Perception:
    """Perceived objects of a camera-frame cloud (N,3), segmented with ``settings``, ``seed`` and ``colours``
    as by :func:`segment`.

    Without a classifier every cluster is ``"unknown"`` with confidence 0.  With one, it is called as
    ``classifier(points, normals)`` on each cluster's camera-frame points and normals (estimated with
    ``normal_radius``, oriented towards the camera); a None answer means the cluster was not recognised
    and, as in the paper, it is not processed further (kept as ``"unknown"`` if ``keep_unrecognised``).
    Objects are numbered ``object_0, object_1, ...`` in cluster order (largest first).
    """
    segmentation = segment(points, settings, seed=seed, colours=colours)
    timings = dict(segmentation.timings)
    objects = []
    with _timed(timings, "classify"):
        for cluster in segmentation.clusters:
            answer: tuple[str, float] | None = ("unknown", 0.0)
            if classifier is not None:
                normals, _ = estimate_normals(cluster.points_camera, normal_radius)
                answer = classifier(cluster.points_camera, normals)
                if answer is None and keep_unrecognised:
                    answer = ("unknown", 0.0)
            if answer is not None:
                objects.append(perceived_object(cluster, len(objects), answer[0], answer[1]))
    timings["total"] = sum(value for stage, value in timings.items() if stage != "total")
    return Perception(objects, segmentation, timings)
