"""Global 3D features of an object cluster: VFH and GRSD, as PCL 1.13 computes them (paper, section 4.1).

The QSn3D paper describes each cluster by

- (a) the Viewpoint Feature Histogram (VFH, Rusu et al. 2010): 308 bins, from the angles between the
  cluster's centroid (with the mean normal) and every point, plus the angle of each normal to the viewing
  direction; and
- (b) the Global Radius-based Surface Descriptor (GRSD, Marton et al. 2010): 21 counts of transitions between
  the surface classes (plane, cylinder, sphere/corner, edge, noise, empty) of neighbouring voxels,

and feeds their concatenation (:func:`features`, 329 values) to an SVM.

Both follow PCL 1.13's ``VFHEstimation`` (``vfh.hpp``, ``pcl::computePairFeatures`` in ``pfh.cpp``) and
``GRSDEstimation`` / ``RSDEstimation`` (``grsd.hpp``, ``rsd.hpp``) with their default options. PCL works in
float32; the steps where rounding decides a bin (the pair features, centroids, radius tests, the histogram
sums) are done in float32 here too, in the same order, so that the histograms agree with PCL's bin for bin.
RSD takes as reference the first neighbour that PCL's unsorted FLANN search returns, so that search order is
rebuilt too (:class:`_FlannTraversal`); ``grsd_reference="nearest"`` instead takes the neighbour nearest to
the voxel centroid, in less than half the time, where bit-exactness with PCL does not matter. One thing cannot
be reproduced: PCL sums a voxel's points in the order of an unstable sort, and when a voxel centroid then sits
exactly on a tie (a kd-tree split, the search radius) the last bit decides; on real crops about one GRSD in
five then differs by a few counts (normalised L1 ~0.002, at most ~0.02 seen). Everything is whole-array numpy:
no Python loop over points.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from qsn3d.perception.numeric import finite_rows

__all__ = [
    "FEATURE_LENGTH",
    "GRSD_LENGTH",
    "GRSD_REFERENCES",
    "SURFACE_CLASSES",
    "VFH_LENGTH",
    "FeatureSettings",
    "features",
    "grsd",
    "pair_features",
    "rsd_radii",
    "surface_classes",
    "vfh",
]

VFH_LENGTH = 308
GRSD_LENGTH = 21
FEATURE_LENGTH = VFH_LENGTH + GRSD_LENGTH

# VFH layout (PCL's VFHSignature308): f1, f2, f3 and the distance f4, 45 bins each, then 128 viewpoint bins.
_ANGLE_BINS = 45
_VIEWPOINT_BINS = 128

# GRSD surface classes, as numbered by pcl::GRSDEstimation::getSimpleType; "empty" marks an unoccupied voxel.
SURFACE_CLASSES = ("noise", "plane", "cylinder", "sphere", "edge", "empty")
_EMPTY = 5

_F32 = np.float32
# PCL's d_pi_ = 1 / (2 pi) in float32.
_INVERSE_TWO_PI = float(_F32(1.0) / (_F32(2.0) * _F32(np.pi)))


# How RSD chooses a voxel's reference normal: "pcl", the first neighbour that PCL's unsorted FLANN search
# returns (bit-exact with PCL, but rebuilding FLANN's tree costs about half of GRSD's time), or "nearest",
# the radius neighbour nearest to the voxel centroid (float32 squared distance as the radius test sums it;
# ties to the lowest point index).
GRSD_REFERENCES = ("pcl", "nearest")


def _check_reference(reference: object) -> None:
    if not isinstance(reference, str) or reference not in GRSD_REFERENCES:
        raise ValueError(f"GRSD reference must be one of {', '.join(map(repr, GRSD_REFERENCES))}, "
                         f"got {reference!r}")


@dataclass(frozen=True)
class FeatureSettings:
    """The parameters features were computed with, stored alongside a trained model.

    ``normal_radius`` is the radius the normals were estimated with (:func:`perception.normals.
    estimate_normals`), ``grsd_radius`` the GRSD voxel size and RSD search radius, ``viewpoint`` the sensor
    origin in the cloud's frame, ``legacy_binning`` selects the (x + 1) / 2 binning of f2 and f3 used by
    PCL before 1.10.1 (the paper's era) instead of 1.13's (x + pi) / 2pi, and ``grsd_reference`` how RSD
    picks each voxel's reference normal (:data:`GRSD_REFERENCES`): ``"pcl"``, the first neighbour PCL's
    search returns (exact, as PCL), or ``"nearest"``, the neighbour nearest to the voxel centroid (quicker;
    the histograms then differ from PCL's a little). Settings stored without it (older models) mean ``"pcl"``.
    """

    normal_radius: float = 0.03
    grsd_radius: float = 0.05
    viewpoint: tuple[float, float, float] = (0.0, 0.0, 0.0)
    legacy_binning: bool = False
    grsd_reference: str = "pcl"

    def __post_init__(self) -> None:
        _check_reference(self.grsd_reference)

    def to_dict(self) -> dict[str, object]:
        return asdict(self) | {"viewpoint": list(self.viewpoint)}

    @classmethod
    def from_dict(cls, values: dict[str, object]) -> FeatureSettings:
        known = {key: values[key] for key in ("normal_radius", "grsd_radius", "legacy_binning", "grsd_reference")
                 if key in values}
        if "viewpoint" in values:
            known["viewpoint"] = tuple(float(v) for v in values["viewpoint"])  # type: ignore[union-attr]
        return cls(**known)  # type: ignore[arg-type]


def features(points: np.ndarray, normals: np.ndarray, settings: FeatureSettings | None = None) -> np.ndarray:
    """The paper's feature vector of one cluster: VFH (308) followed by GRSD (21), shape (329,)."""
    settings = settings or FeatureSettings()
    points, normals = _finite_cloud(points, normals)  # once for both: float32, the rows with a normal
    return np.concatenate([
        vfh(points, normals, viewpoint=settings.viewpoint, legacy_binning=settings.legacy_binning),
        grsd(points, normals, radius=settings.grsd_radius, reference=settings.grsd_reference),
    ])


def _finite_cloud(points: np.ndarray, normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """float32 copies of the points that have a finite position and normal (PCL's VFH would turn NaN); arrays
    that already are float32 and all finite come back as they are (nothing here writes to them)."""
    points = np.asarray(points)
    normals = np.asarray(normals)
    if points.ndim != 2 or points.shape[1] != 3 or normals.shape != points.shape:
        raise ValueError(f"points and normals must both be (N, 3), got {points.shape} and {normals.shape}")
    keep = finite_rows(points) & finite_rows(normals)
    if keep.all():
        return points.astype(_F32, copy=False), normals.astype(_F32, copy=False)
    return points[keep].astype(_F32), normals[keep].astype(_F32)


def _dot4(a: list[np.ndarray], b: list[np.ndarray]) -> np.ndarray:
    """Eigen's SSE dot product of 4-vectors, (a0 b0 + a2 b2) + (a1 b1 + a3 b3), in float32.

    The vectors are given as lists of 3 or 4 components (a missing 4th is 0).
    """
    products = [x * y for x, y in zip(a, b, strict=False)]
    first = products[0] + products[2]
    second = products[1] + products[3] if len(products) > 3 else products[1]
    return first + second


def _cross(a: list[np.ndarray], b: list[np.ndarray]) -> list[np.ndarray]:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def pair_features(p1: np.ndarray, n1: np.ndarray, p2: np.ndarray, n2: np.ndarray,
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``pcl::computePairFeatures`` for many pairs at once, in float32.

    ``p1``, ``n1``, ``p2``, ``n2`` broadcast to (K, 3). Returns f1 (the angle atan2(w·n2, u·n2)), f2 (v·n2),
    f3 (u·d/|d|), f4 (|d|) and a mask of the pairs PCL accepts (it rejects coincident points and a normal
    parallel to the line between the points). As in PCL, the Darboux frame u-v-w is put on the point whose
    normal makes the smaller angle with the line p1-p2 (swapping the roles and negating f3 when that is
    p2), so that the result does not depend on the order of the pair.
    """
    p1, n1, p2, n2 = (np.broadcast_to(np.asarray(a, dtype=_F32), np.broadcast_shapes(
        np.shape(p1), np.shape(n1), np.shape(p2), np.shape(n2))) for a in (p1, n1, p2, n2))
    delta = [p2[:, i] - p1[:, i] for i in range(3)]
    source = [n1[:, i] for i in range(3)]
    target = [n2[:, i] for i in range(3)]
    f4 = np.sqrt(_dot4(delta, delta))
    valid = f4 != 0
    safe_f4 = np.where(valid, f4, _F32(1))
    angle1 = _dot4(source, delta) / safe_f4
    angle2 = _dot4(target, delta) / safe_f4
    swap = np.arccos(np.abs(angle1)) > np.arccos(np.abs(angle2))
    f3 = np.where(swap, -angle2, angle1)
    u = [np.where(swap, t, s) for s, t in zip(source, target, strict=True)]
    other = [np.where(swap, s, t) for s, t in zip(source, target, strict=True)]
    delta = [np.where(swap, -d, d) for d in delta]
    v = _cross(delta, u)
    v_norm = np.sqrt(_dot4(v, v))
    valid &= v_norm != 0
    safe_v_norm = np.where(v_norm != 0, v_norm, _F32(1))
    v = [component / safe_v_norm for component in v]
    w = _cross(u, v)
    f2 = _dot4(v, other)
    f1 = np.arctan2(_dot4(w, other), _dot4(u, other))
    return f1, f2, f3, f4, valid


def _sequential_mean(values: np.ndarray) -> np.ndarray:
    """Column means summed one row after the other in float32, like PCL's centroid loops."""
    return np.cumsum(values, axis=0, dtype=_F32)[-1] / _F32(len(values))


def vfh(points: np.ndarray, normals: np.ndarray, viewpoint: tuple[float, float, float] | np.ndarray =
        (0.0, 0.0, 0.0), legacy_binning: bool = False) -> np.ndarray:
    """PCL 1.13's VFH (``VFHEstimation`` with default options) of a cluster, shape (308,).

    Points without a finite normal are left out (PCL would return NaN everywhere). Bins 0-44 hold f1,
    45-89 f2, 90-134 f3 (each point adds 100 / (N - 1)), 135-179 the distance f4 (all zero: PCL's default
    has no size component) and 180-307 the viewpoint angle (each point adds 100 / N).
    """
    points, normals = _finite_cloud(points, normals)
    count = len(points)
    if count < 2:
        raise ValueError(f"VFH needs at least 2 points with normals, got {count}")
    centroid = _sequential_mean(points)
    mean_normal = _sequential_mean(normals)  # not renormalised, as in PCL
    f1, f2, f3, _, valid = pair_features(centroid[None, :], mean_normal[None, :], points, normals)

    histogram = np.zeros(VFH_LENGTH)
    increment = _F32(100.0) / _F32(count - 1)
    angle_bins = [np.floor(_ANGLE_BINS * ((f1[valid].astype(np.float64) + np.pi) * _INVERSE_TWO_PI))]
    for value in (f2[valid].astype(np.float64), f3[valid].astype(np.float64)):
        if legacy_binning:
            angle_bins.append(np.floor(_ANGLE_BINS * ((value + 1.0) * 0.5)))
        else:
            angle_bins.append(np.floor(_ANGLE_BINS * ((value + np.pi) * _INVERSE_TWO_PI)))
    for block, bins in enumerate(angle_bins):
        bins = np.clip(bins, 0, _ANGLE_BINS - 1).astype(np.intp)
        histogram[block * _ANGLE_BINS: (block + 1) * _ANGLE_BINS] = _float32_tally(
            np.bincount(bins, minlength=_ANGLE_BINS), increment)

    # Viewing direction: PCL subtracts the centroid (w = 1) from the viewpoint (w = 0), so the 4-vector
    # (dx, dy, dz, -1) is what gets normalised.
    direction = [_F32(v) - c for v, c in zip(np.asarray(viewpoint, dtype=_F32), centroid, strict=True)]
    direction.append(_F32(-1.0))
    length = np.sqrt(_dot4(direction, direction))
    direction = [component / length for component in direction]
    cosines = _dot4([normals[:, i] for i in range(3)], [np.full(count, d, dtype=_F32) for d in direction[:3]])
    alpha = (cosines.astype(np.float64) + 1.0) * 0.5
    bins = np.clip(np.floor(alpha * _VIEWPOINT_BINS), 0, _VIEWPOINT_BINS - 1).astype(np.intp)
    histogram[4 * _ANGLE_BINS:] = _float32_tally(np.bincount(bins, minlength=_VIEWPOINT_BINS),
                                                 _F32(100.0 / count))
    return histogram


def _float32_tally(counts: np.ndarray, increment: np.float32) -> np.ndarray:
    """What PCL's float32 histogram holds after adding ``increment`` ``counts`` times, bin by bin."""
    running = np.concatenate([[_F32(0)], np.cumsum(np.full(int(counts.max()), increment, dtype=_F32),
                                                   dtype=_F32)])
    return running[counts].astype(np.float64)


# --- GRSD ------------------------------------------------------------------------------------------------

# RSDEstimation's defaults, which GRSDEstimation leaves in place: distance bins and the largest radius.
_RSD_SUBDIVISIONS = 5
_RSD_PLANE_RADIUS = 0.2


def _voxel_grid(points: np.ndarray, leaf: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                                           np.ndarray]:
    """pcl::VoxelGrid with cubic ``leaf`` on float32 ``points``.

    Returns the voxels' centroids (V, 3) float32, their sorted linear cell indices (V,), the grid's lower
    and upper cell bounds (3,) and the multipliers that turn a cell (i, j, k) into a linear index (3,).
    """
    inverse = _F32(1.0) / _F32(leaf)
    # Absolute cell coordinates, column by column (numpy's axis-0 reductions and integer products of an
    # (N, 3) array are several times slower; integer arithmetic is exact in any order).
    columns = [np.floor(points[:, axis] * inverse).astype(np.int64) for axis in range(3)]
    lower = np.array([column.min() for column in columns])
    upper = np.array([column.max() for column in columns])
    divisions = upper - lower + 1
    multipliers = np.array([1, divisions[0], divisions[0] * divisions[1]], dtype=np.int64)
    linear = ((columns[0] - lower[0]) + (columns[1] - lower[1]) * multipliers[1]
              + (columns[2] - lower[2]) * multipliers[2])
    occupied, voxel_of_point = np.unique(linear, return_inverse=True)
    # PCL sums each voxel's points in float32, one after the other. Its order within a voxel comes from an
    # unstable sort; the cloud's own order is the closest reproducible choice.
    # np.add.at adds unbuffered, one point after the other in the cloud's order, in float32.
    sizes = np.bincount(voxel_of_point, minlength=len(occupied))
    # Axis by axis, np.add.at on 1-D arrays is several times quicker than on (V, 3) rows; same sums.
    sums = np.zeros((3, len(occupied)), dtype=_F32)
    for axis in range(3):
        np.add.at(sums[axis], voxel_of_point, points[:, axis])
    centroids = np.ascontiguousarray((sums / sizes.astype(_F32)).T)
    return centroids, occupied, lower, upper, multipliers


class _FlannTraversal:
    """The order in which PCL's default search finds a radius neighbourhood.

    ``RSDEstimation`` takes the first neighbour its search returns as the reference normal, and PCL features
    search with an *unsorted* ``pcl::search::KdTree``: the neighbours come in the order FLANN's
    ``KDTreeSingleIndex`` (15 points per leaf, as PCL builds it; ``middleSplit`` as in Debian's FLANN 1.9.2)
    visits them, depth first, nearer child first. This class builds the same tree, level by level with
    whole-array operations, and gives every (query, point) pair a key that sorts in that visiting order.
    """

    _LEAF_SIZE = 15

    def __init__(self, points: np.ndarray) -> None:
        points = np.ascontiguousarray(points)
        self.points = points  # (N, 3) float32
        count = len(points)
        flat = points.ravel()  # point i, axis a at 3 i + a
        order = np.arange(count)  # FLANN's vind_: tree position -> point
        # Per level: for every tree position, the index of the internal node holding it (-1 if in a leaf),
        # and each node's first position, split position (start of its second child) and cut axis.
        self.node_of_position: list[np.ndarray] = []
        self.split: list[np.ndarray] = []
        self.cut_axis: list[np.ndarray] = []
        self.start: list[np.ndarray] = []
        self.end: list[np.ndarray] = []
        starts, ends = np.array([0]), np.array([count])
        low, high = points.min(axis=0)[None, :], points.max(axis=0)[None, :]  # approximate boxes (S, 3)
        while True:
            internal = ends - starts > self._LEAF_SIZE
            if not internal.all():
                starts, ends, low, high = starts[internal], ends[internal], low[internal], high[internal]
            nodes = len(starts)
            if nodes == 0:
                break
            lengths = ends - starts
            first_of_node = np.cumsum(lengths) - lengths  # each node's first entry among the P positions
            node = np.repeat(np.arange(nodes), lengths)
            position = np.arange(lengths.sum()) + np.repeat(starts - first_of_node, lengths)
            values = points[order[position]]  # (P, 3)
            smallest = np.minimum.reduceat(values, first_of_node, axis=0)
            largest = np.maximum.reduceat(values, first_of_node, axis=0)
            axis, cut = self._middle_split(low, high, smallest, largest)

            # planeSplit: two Hoare passes, < cut to the front, then == cut after them.
            local = position - starts[node]
            axis_of_entry = axis[node]
            cut_of_entry = cut[node]
            below = flat[order[position] * 3 + axis_of_entry] < cut_of_entry
            before = np.bincount(node, below, minlength=nodes).astype(np.int64)
            front_part = local < before[node]
            self._swap(order, position, node, ~below & front_part, below & ~front_part, nodes)
            values = flat[order[position] * 3 + axis_of_entry]
            rest = ~front_part
            equal = values <= cut_of_entry
            ties = np.bincount(node, equal & rest, minlength=nodes).astype(np.int64)
            bound = before + ties
            tie_part = local < bound[node]
            self._swap(order, position, node, rest & ~equal & tie_part, rest & equal & ~tie_part, nodes)
            half = lengths // 2
            index = np.where(before > half, before, np.where(bound < half, bound, half))

            node_of_position = np.full(count, -1, dtype=np.int64)
            node_of_position[position] = node
            splits = starts + index
            self.node_of_position.append(node_of_position)
            self.split.append(splits)
            self.cut_axis.append(axis)
            self.start.append(starts)
            self.end.append(ends)

            # The children, first then second of each node: boxes split at the cut.
            rows = np.arange(nodes)
            child_starts = np.empty(2 * nodes, dtype=starts.dtype)
            child_starts[0::2] = starts
            child_starts[1::2] = splits
            child_ends = np.empty(2 * nodes, dtype=ends.dtype)
            child_ends[0::2] = splits
            child_ends[1::2] = ends
            child_low = np.empty((2 * nodes, 3), dtype=low.dtype)
            child_low[0::2] = low
            child_low[1::2] = low
            child_low[1::2][rows, axis] = cut
            child_high = np.empty((2 * nodes, 3), dtype=high.dtype)
            child_high[0::2] = high
            child_high[1::2] = high
            child_high[0::2][rows, axis] = cut
            starts, ends, low, high = child_starts, child_ends, child_low, child_high
        self.point_at_position = order
        self.position_of_point = np.empty(count, dtype=np.int64)
        self.position_of_point[order] = np.arange(count)
        # A node's divlow / divhigh: the exact extent of its first child's points (max) and second's (min).
        sorted_points = points[order]
        self.divide_low: list[np.ndarray] = []
        self.divide_high: list[np.ndarray] = []
        padded = np.vstack([sorted_points, sorted_points[:1]])
        for starts, splits, ends, axis in zip(self.start, self.split, self.end, self.cut_axis, strict=True):
            rows = np.arange(len(starts))
            bounds = np.empty(2 * len(starts), dtype=np.int64)
            bounds[0::2] = starts
            bounds[1::2] = splits
            first = np.maximum.reduceat(padded, bounds, axis=0)[0::2]
            bounds[0::2] = splits
            bounds[1::2] = ends
            second = np.minimum.reduceat(padded, bounds, axis=0)[0::2]
            self.divide_low.append(first[rows, axis])
            self.divide_high.append(second[rows, axis])

    @staticmethod
    def _middle_split(low: np.ndarray, high: np.ndarray, smallest: np.ndarray, largest: np.ndarray,
                      ) -> tuple[np.ndarray, np.ndarray]:
        """FLANN's middleSplit: the axis of largest spread (guessed from the approximate box, checked on the
        points) and the middle of the points' extent along it."""
        rows = np.arange(len(low))
        box_span = high - low
        axis = np.argmax(box_span, axis=1)  # first largest, as FLANN's strict > scan
        exact = largest - smallest
        middle = (smallest + largest) / _F32(2)
        span = exact[rows, axis]
        cut = middle[rows, axis]
        first_axis = axis.copy()
        for other in range(3):
            better = (first_axis != other) & (box_span[:, other] > span) & (exact[:, other] > span)
            if better.any():
                span = np.where(better, exact[:, other], span)
                axis = np.where(better, other, axis)
                cut = np.where(better, middle[:, other], cut)
        return axis, cut.astype(_F32)

    @staticmethod
    def _swap(order: np.ndarray, position: np.ndarray, node: np.ndarray, misplaced_front: np.ndarray,
              misplaced_back: np.ndarray, nodes: int) -> None:
        """Hoare's exchanges: the k-th misplaced element from the front of a node with the k-th from its back.

        ``position`` increases along the entries, node by node, so the misplaced back elements of a node are
        put in decreasing order by reversing each node's run.
        """
        front = position[misplaced_front]
        back = position[misplaced_back]
        if len(back) == 0:
            return
        runs = np.bincount(node[misplaced_back], minlength=nodes)
        run_start = np.cumsum(runs) - runs
        back_node = node[misplaced_back]
        back = back[2 * run_start[back_node] + runs[back_node] - 1 - np.arange(len(back))]
        order[front], order[back] = order[back], order[front].copy()

    def first_found(self, queries: np.ndarray, group: np.ndarray, points: np.ndarray, groups: int,
                    ) -> np.ndarray:
        """For each group of pairs (query ``queries[i]`` (float32), point ``points[i]``), the point that a
        search from the query reaches first; -1 for an empty group. ``group`` (M,) numbers the groups, and
        all the pairs of a group must share their query.

        Goes down the tree level by level, once per group: at each internal node the search enters the
        child on the query's side of the cut first, and stays in it when it holds one of the group's
        points (else it goes on in the other child). In the leaf reached, the points are visited in tree
        order.
        """
        count = len(self.points)
        first = np.full(groups, -1, dtype=np.int64)
        if len(points) == 0:
            return first
        # The pairs as sorted keys group * (count + 1) + tree position: a range of positions of one group is
        # a range of keys.
        stride = np.int64(count + 1)
        keys = np.sort(group.astype(np.int64) * stride + self.position_of_point[points])
        present = np.bincount(group, minlength=groups) > 0
        members = np.flatnonzero(present)
        pair_of_group = np.empty(groups, dtype=np.intp)
        pair_of_group[group] = np.arange(len(group))  # any pair of the group: they share the query
        query = queries[pair_of_group[members]]
        base = members.astype(np.int64) * stride
        low = np.zeros(len(members), dtype=np.int64)  # the positions [low, high) of the current subtree
        high = np.full(len(members), count, dtype=np.int64)
        for level, node_of_position in enumerate(self.node_of_position):
            node = node_of_position[np.minimum(low, count - 1)]
            inside = np.flatnonzero(node >= 0)
            if len(inside) == 0:
                break
            node = node[inside]
            value = query[inside, self.cut_axis[level][node]]
            first_child_first = ((value - self.divide_low[level][node])
                                 + (value - self.divide_high[level][node])) < 0
            split = self.split[level][node]
            start, end = self.start[level][node], self.end[level][node]
            near_low = np.where(first_child_first, start, split)
            near_high = np.where(first_child_first, split, end)
            key_base = base[inside]
            holds = (np.searchsorted(keys, key_base + near_high)
                     > np.searchsorted(keys, key_base + near_low))
            low[inside] = np.where(holds, near_low, np.where(first_child_first, split, start))
            high[inside] = np.where(holds, near_high, np.where(first_child_first, end, split))
        first_position = keys[np.searchsorted(keys, base + low)] - base
        first[members] = self.point_at_position[first_position]
        return first


def _nearest_neighbour(voxel: np.ndarray, point: np.ndarray, squared: np.ndarray, voxels: int, count: int,
                       ) -> np.ndarray:
    """For each voxel, the point of its pairs (``voxel``, ``point``) with the smallest float32 ``squared``
    distance, the lowest point index among equals; -1 for a voxel without pairs."""
    # A non-negative float32's bits, read as an integer, sort as the float does: one int64 key per pair
    # orders by distance, then by point, and a single minimum per voxel finds the nearest.
    key = squared.view(np.int32).astype(np.int64) * np.int64(count) + point
    least = np.full(voxels, np.iinfo(np.int64).max, dtype=np.int64)
    np.minimum.at(least, voxel, key)
    return np.where(least == np.iinfo(np.int64).max, -1, least % np.int64(count))


# The 27 cubes around a cube, itself included.
_AROUND = np.array([(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)], dtype=np.int64)


def _pairs_within(queries: np.ndarray, points: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """(query (M,), point (M,)): candidate pairs holding every pair of ``queries`` (Q, 3) and ``points`` (N, 3)
    closer than ``radius`` (and others up to about twice as far; the caller tests the distance).

    Both are binned in cubes a hair wider than ``radius`` (in float64, so that no pair within ``radius`` is
    more than one cube apart along any axis), and each query is paired with the points of the 27 cubes around
    its own. For a voxel grid's centroids against its surface points, about twice the pairs within the radius,
    in a fifth of the time of cKDTree.sparse_distance_matrix.
    """
    if len(queries) == 0 or len(points) == 0:
        return np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp)
    scale = 1.0 / (radius * (1 + 1e-9))
    point_cells = [np.floor(points[:, axis].astype(np.float64) * scale).astype(np.int64) for axis in range(3)]
    query_cells = [np.floor(queries[:, axis].astype(np.float64) * scale).astype(np.int64) for axis in range(3)]
    lows = [min(int(p.min()), int(q.min())) - 1 for p, q in zip(point_cells, query_cells, strict=True)]
    extents = [max(int(p.max()), int(q.max())) - low + 2
               for p, q, low in zip(point_cells, query_cells, lows, strict=True)]

    def keys(cells: list[np.ndarray]) -> np.ndarray:
        return ((cells[0] - lows[0]) * extents[1] + (cells[1] - lows[1])) * extents[2] + (cells[2] - lows[2])

    point_keys = keys(point_cells)
    order = np.argsort(point_keys, kind="stable")
    occupied, starts, counts = np.unique(point_keys[order], return_index=True, return_counts=True)
    wanted = keys(query_cells)[:, None] + (_AROUND @ np.array([extents[1] * extents[2], extents[2], 1]))[None, :]
    place = np.minimum(np.searchsorted(occupied, wanted), len(occupied) - 1)
    query, slot = np.nonzero(occupied[place] == wanted)
    place = place[query, slot]
    sizes = counts[place]
    total = int(sizes.sum())
    first = np.repeat(starts[place] - (np.cumsum(sizes) - sizes), sizes)
    return np.repeat(query, sizes).astype(np.intp), order[first + np.arange(total)].astype(np.intp)


def _principal_radii(centroids: np.ndarray, points: np.ndarray, normals: np.ndarray, search_radius: float,
                     reference: str = "pcl") -> tuple[np.ndarray, np.ndarray]:
    """pcl::RSDEstimation at each voxel centroid over the whole cloud: (r_min, r_max) per voxel, float32.

    As in ``pcl::computeRSD``, the reference normal is that of the first neighbour PCL's search returns
    (``reference="pcl"``; ``"nearest"``: of the neighbour nearest to the centroid, see GRSD_REFERENCES);
    the other neighbours within ``search_radius`` are binned by their distance to the centroid, and the
    radius of the circle that best fits the smallest (largest) normal angle per distance bin is r_min
    (r_max).
    """
    voxels = len(centroids)
    subdivisions = _RSD_SUBDIVISIONS
    # The pairs' order does not matter below: every pair within the radius, from a grid of cubes.
    voxel, point = _pairs_within(centroids, points, search_radius * (1 + 1e-6))
    # Gathers from single columns are about three times quicker than from (N, 3) rows.
    dx, dy, dz = (centroids[:, axis][voxel] - points[:, axis][point] for axis in range(3))
    squared = (dx * dx + dy * dy) + dz * dz  # float32, as FLANN sums it
    inside = squared < _F32(search_radius * search_radius)  # as perception.normals.within_radius_float32
    voxel, point, squared = voxel[inside], point[inside], squared[inside]

    if reference == "pcl":
        reference_point = _FlannTraversal(points).first_found(centroids[voxel], voxel, point, voxels)
    else:
        reference_point = _nearest_neighbour(voxel, point, squared, voxels, len(points))
    neighbourhood_sizes = np.bincount(voxel, minlength=voxels)
    others = point != reference_point[voxel]
    voxel, point, squared = voxel[others], point[others], squared[others]

    nx, ny, nz = (normals[:, axis] for axis in range(3))
    reference_of_pair = reference_point[voxel]
    cosine = ((nx[point] * nx[reference_of_pair] + ny[point] * ny[reference_of_pair])
              + nz[point] * nz[reference_of_pair]).astype(np.float64)
    angle = np.arccos(np.clip(cosine, -1.0, 1.0))
    angle = np.where(angle > np.pi / 2, np.pi - angle, angle)  # the orientation of a normal is ignored
    distance = np.sqrt(squared.astype(np.float64))
    distance_bin = np.floor(subdivisions * distance / search_radius)
    kept = (distance <= search_radius) & (distance_bin < subdivisions)
    cell = voxel[kept] * subdivisions + distance_bin[kept].astype(np.intp)
    angle = angle[kept]

    smallest = np.full(voxels * subdivisions, np.inf)
    largest = np.full(voxels * subdivisions, -np.inf)
    smallest[::subdivisions] = 0.0  # PCL starts the first distance bin at (0, 0)
    largest[::subdivisions] = 0.0
    np.minimum.at(smallest, cell, angle)
    np.maximum.at(largest, cell, angle)
    smallest = smallest.reshape(voxels, subdivisions)
    largest = largest.reshape(voxels, subdivisions)

    # Least squares fit of distance = radius * angle through the origin, summed bin by bin as PCL does.
    min_squares = np.zeros(voxels)
    min_products = np.zeros(voxels)
    max_squares = np.zeros(voxels)
    max_products = np.zeros(voxels)
    for bin_index in range(subdivisions):
        present = largest[:, bin_index] >= 0
        middle = (bin_index + 0.5) * search_radius / subdivisions
        low = np.where(present, smallest[:, bin_index], 0.0)
        high = np.where(present, largest[:, bin_index], 0.0)
        min_squares += low * low
        min_products += low * middle
        max_squares += high * high
        max_products += high * middle
    with np.errstate(divide="ignore", invalid="ignore"):
        min_radius = np.where(min_squares == 0, _RSD_PLANE_RADIUS,
                              np.minimum(min_products / min_squares, _RSD_PLANE_RADIUS)).astype(_F32)
        max_radius = np.where(max_squares == 0, _RSD_PLANE_RADIUS,
                              np.minimum(max_products / max_squares, _RSD_PLANE_RADIUS)).astype(_F32)
    # PCL's correction of the estimate's systematic error (tuned for 5 subdivisions).
    min_radius = min_radius * _F32(1.1)
    max_radius = max_radius * _F32(0.9)
    r_min = np.minimum(min_radius, max_radius)
    r_max = np.maximum(min_radius, max_radius)
    too_few = neighbourhood_sizes < 2
    r_min[too_few] = 0
    r_max[too_few] = 0
    return r_min, r_max


def surface_classes(r_min: np.ndarray, r_max: np.ndarray) -> np.ndarray:
    """pcl::GRSDEstimation::getSimpleType with its default thresholds: indices into SURFACE_CLASSES."""
    r_min = np.asarray(r_min, dtype=_F32)
    r_max = np.asarray(r_max, dtype=_F32)
    return np.select(
        [r_min > 0.100, r_max > 0.175, r_min < 0.015, (r_max - r_min) < 0.050],
        [1, 2, 0, 3], default=4)


# The 26 neighbouring cells of a voxel.
_NEIGHBOUR_CELLS = np.array([(i, j, k) for k in (-1, 0, 1) for j in (-1, 0, 1) for i in (-1, 0, 1)
                             if (i, j, k) != (0, 0, 0)], dtype=np.int64)


_UPPER_ROWS, _UPPER_COLUMNS = np.triu_indices(len(SURFACE_CLASSES))  # GRSD's 21 pairs of classes
# GRSD finds a voxel's neighbours through a table of all the grid's cells when the grid has at most this many
# cells per occupied voxel (a sparse grid, e.g. two far-apart parts, is binary-searched instead).
_TABLE_CELLS_PER_VOXEL = 64


def _voxel_radii(points: np.ndarray, normals: np.ndarray, radius: float, reference: str,
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[np.ndarray, ...]]:
    _check_reference(reference)
    points, normals = _finite_cloud(points, normals)
    if len(points) == 0:
        raise ValueError("GRSD needs at least one point with a finite normal")
    if not radius > 0:
        raise ValueError(f"GRSD radius must be positive, got {radius}")
    centroids, occupied, lower, upper, multipliers = _voxel_grid(points, radius)
    search_radius = max(radius, np.sqrt(3.0) * radius / 2)
    r_min, r_max = _principal_radii(centroids, points, normals, search_radius, reference)
    return centroids, r_min, r_max, (occupied, lower, upper, multipliers)


def rsd_radii(points: np.ndarray, normals: np.ndarray, radius: float = 0.05, reference: str = "pcl",
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The per-voxel step of GRSD: the centroids (V, 3) of the cloud's voxels of size ``radius`` and PCL's
    RSD minimum and maximum radii (V,) there (``surface_classes`` turns them into surface classes);
    ``reference`` as for :func:`grsd`."""
    centroids, r_min, r_max, _ = _voxel_radii(points, normals, radius, reference)
    return centroids.astype(np.float64), r_min.astype(np.float64), r_max.astype(np.float64)


def grsd(points: np.ndarray, normals: np.ndarray, radius: float = 0.05, reference: str = "pcl") -> np.ndarray:
    """PCL 1.13's GRSD (``GRSDEstimation`` with ``setRadiusSearch(radius)``) of a cluster, shape (21,).

    The cloud is voxelised at ``radius``; each voxel gets a surface class from its RSD radii; the result
    counts, for every pair of classes {a, b} (a <= b, in SURFACE_CLASSES order, "empty" last), how often a
    voxel of one class has a voxel of the other among its 26 neighbours (a pair of the same class counts
    twice, once from each side, as in PCL). Points without a finite normal are left out.

    ``reference`` (GRSD_REFERENCES) picks RSD's reference normal per voxel: ``"pcl"`` the first neighbour
    PCL's search returns (bit for bit PCL's histogram), ``"nearest"`` the neighbour nearest to the voxel
    centroid (no emulation of FLANN's search order, so quicker; otherwise computed the same way).
    """
    centroids, r_min, r_max, (occupied, lower, upper, multipliers) = _voxel_radii(points, normals, radius,
                                                                                   reference)
    classes = surface_classes(r_min, r_max)

    inverse = _F32(1.0) / _F32(radius)
    cells = np.floor(centroids * inverse).astype(np.int64) - lower  # (V, 3), as getNeighborCentroidIndices does
    # A neighbour's linear index is the voxel's plus its offset's; whether it is in the grid is decided axis
    # by axis for the offsets -1, 0, 1 and gathered for the 26 offsets: no (V, 26, 3) arrays.
    steps = cells[:, :, None] + np.array([-1, 0, 1])  # (V, 3 axes, 3 steps)
    in_axis = (steps >= 0) & (steps <= (upper - lower)[:, None])
    shift = _NEIGHBOUR_CELLS + 1  # (26, 3): the step index of each offset along each axis
    in_grid = in_axis[:, 0, shift[:, 0]] & in_axis[:, 1, shift[:, 1]] & in_axis[:, 2, shift[:, 2]]  # (V, 26)
    linear = (cells @ multipliers)[:, None] + (_NEIGHBOUR_CELLS @ multipliers)[None, :]
    cell_count = int(np.prod(upper - lower + 1))
    if cell_count <= _TABLE_CELLS_PER_VOXEL * len(occupied) + 4096:
        # A table from linear cell index to voxel: one gather instead of a binary search per neighbour.
        table = np.full(cell_count, len(occupied), dtype=np.int64)
        table[occupied] = np.arange(len(occupied))
        position = table[np.clip(linear, 0, cell_count - 1)]
        found = in_grid & (position < len(occupied))
        position = np.minimum(position, len(occupied) - 1)
    else:
        position = np.clip(np.searchsorted(occupied, linear), 0, len(occupied) - 1)
        found = in_grid & (occupied[position] == linear)
    neighbour_classes = np.where(found, classes[position], _EMPTY)
    source_classes = np.broadcast_to(classes[:, None], neighbour_classes.shape)
    size = len(SURFACE_CLASSES)
    transitions = np.bincount((source_classes * size + neighbour_classes).ravel(),
                              minlength=size * size).reshape(size, size)
    symmetric = transitions + transitions.T
    return symmetric[_UPPER_ROWS, _UPPER_COLUMNS].astype(np.float64)
