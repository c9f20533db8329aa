"""Floor extraction by RANSAC (paper, Section 4.1, step 1), wall removal, and the observer floor frame.

Observer floor frame
--------------------
Origin at the camera's optical centre; y is the floor normal pointing *down*, so the floor is the plane
``y = camera_height``; z is the camera's optical axis projected onto the floor (forward); ``x = y × z``
points right.  Camera pitch and roll therefore never change what is left, right, near or far.  Because
the origin stays at the camera, ranges from the camera (and the viewpoint of VFH) are the same in the
camera frame and in the floor frame.

Planes are ``(a, b, c, d)`` with unit normal ``(a, b, c)`` and signed distance ``n·p + d``, oriented so
that the camera (the origin) is on the positive side: ``d`` is the camera's distance to the plane and,
for the floor, ``n`` points up and ``d`` is the camera height.

RANSAC here is seeded numpy: hypotheses from minimal samples are scored on a random subset of at most
a few thousand points and the best is refined by least squares, so a 640×480 frame takes milliseconds
and every run gives the same answer.  Inlier thresholds grow with the Kinect's depth noise: a point at
range r on a plane at distance D from the camera errs along the plane normal by about ``k·r·D`` (axial
noise k·z² projected onto the normal, whose cosine with the viewing ray is D/r).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from qsn3d.perception.numeric import cross3, finite_rows, percentile, percentile_columns, ranges_of

# Standard deviation of Kinect v1 depth per squared metre of range: Gaussian noise (1.425e-3,
# Khoshelham and Elberink 2012) combined with 1/8 px disparity quantisation (uniform, ≈0.83e-3).
DEPTH_NOISE_PER_M2 = 1.65e-3

PlaneConstraint = Literal["free", "cone", "across", "perpendicular", "parallel"]


class EmptyCloudError(ValueError):
    """The cloud has no finite points."""


class NoFloorError(ValueError):
    """No plane in the cloud can be the floor."""


@dataclass(frozen=True)
class PlaneFit:
    plane: np.ndarray  # (4,) a, b, c, d: unit normal, camera (origin) on the positive side
    inliers: np.ndarray  # (N,) bool over the points given to ransac_plane

    @property
    def count(self) -> int:
        return int(self.inliers.sum())


def noise_thresholds(
    ranges: np.ndarray, distance: float | np.ndarray, threshold: float, noise_sigmas: float
) -> np.ndarray:
    """Inlier thresholds of points at ``ranges`` for planes at ``distance`` from the camera:
    the larger of ``threshold`` and ``noise_sigmas`` standard deviations of the depth noise along the
    plane normal.  (N,) for a scalar distance, (H, N) for H distances."""
    if noise_sigmas <= 0:
        return np.full(np.shape(distance) + ranges.shape, threshold)
    noise = (noise_sigmas * DEPTH_NOISE_PER_M2) * np.multiply.outer(np.abs(distance), ranges)
    return np.maximum(threshold, noise)


def _oriented(normals: np.ndarray, offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Flip planes so that the origin (the camera) is on the positive side (d ≥ 0)."""
    sign = np.where(offsets < 0, -1.0, 1.0)
    return normals * sign[:, None], offsets * sign


def _hypotheses(
    points: np.ndarray,
    rng: np.random.Generator,
    n_hypotheses: int,
    constraint: PlaneConstraint,
    axis: np.ndarray | None,
    max_angle_deg: float,
    neighbourhood: int = 48,
    local_cell: float = 0.6,
) -> tuple[np.ndarray, np.ndarray]:
    """Candidate planes (normals (H,3), offsets (H,)) from minimal samples of ``points``."""
    m = len(points)
    if constraint == "parallel":  # normal = axis: one point fixes the plane
        anchors = points[rng.integers(0, m, n_hypotheses)]
        normals = np.broadcast_to(axis, anchors.shape).copy()
    else:
        n_draw = n_hypotheses if constraint in ("free", "perpendicular") else 4 * n_hypotheses  # most miss
        indices = rng.integers(0, m, (n_draw, 2 if constraint == "perpendicular" else 3))
        if m > neighbourhood:
            # Every other sample is local, so that a plane holding a few per cent of the points (a far
            # floor, a wall at the edge of the view) is still drawn often: its other points are near the
            # anchor in the order of ``local_cell`` cubes (points of one cube are consecutive in it).
            order = np.argsort(np.floor(points / local_cell).astype(np.int64) @ np.array([1 << 40, 1 << 20, 1]))
            rank = np.empty(m, dtype=np.int64)
            rank[order] = np.arange(m)
            local = indices[1::2]
            offsets = rng.integers(-neighbourhood, neighbourhood + 1, local[:, 1:].shape)
            local[:, 1:] = order[np.clip(rank[local[:, :1]] + offsets, 0, m - 1)]
            indices[1::2] = local
        picks = points[indices]
        anchors = picks[:, 0]
        if constraint == "perpendicular":  # normal ⊥ axis: two points fix the plane
            normals = np.cross(picks[:, 1] - anchors, axis)
        else:
            normals = np.cross(picks[:, 1] - anchors, picks[:, 2] - anchors)
        lengths = np.linalg.norm(normals, axis=1)
        good = lengths > 1e-9
        normals, anchors = normals[good] / lengths[good, None], anchors[good]
    normals, offsets = _oriented(normals, -np.einsum("ij,ij->i", normals, anchors))
    if constraint in ("cone", "across"):
        if constraint == "cone":
            within = normals @ axis >= np.cos(np.radians(max_angle_deg))
        else:
            within = np.abs(normals @ axis) <= np.sin(np.radians(max_angle_deg))
        keep = np.flatnonzero(within)[:n_hypotheses]
        normals, offsets = normals[keep], offsets[keep]
    return normals, offsets


def _basis_across(axis: np.ndarray) -> np.ndarray:
    """(2,3) orthonormal rows spanning the plane perpendicular to the unit vector ``axis``."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    first = cross3(axis, helper)
    first /= np.linalg.norm(first)
    return np.stack([first, cross3(axis, first)])


def _within(normal: np.ndarray, constraint: PlaneConstraint, axis: np.ndarray | None, max_angle_deg: float) -> bool:
    if constraint == "cone":
        return bool(normal @ axis >= np.cos(np.radians(max_angle_deg)))
    if constraint == "across":
        return bool(abs(normal @ axis) <= np.sin(np.radians(max_angle_deg)))
    return True


def refit_plane(
    points: np.ndarray,
    plane: np.ndarray,
    constraint: PlaneConstraint = "free",
    axis: np.ndarray | None = None,
    max_angle_deg: float = 90.0,
) -> np.ndarray:
    """Least-squares plane through ``points`` honouring ``constraint``; ``plane`` if degenerate, if it
    turns more than 30° or if it leaves the constraint's cone (a cone hypothesis cutting a wall would
    otherwise be refitted into the wall)."""
    if len(points) < 3:
        return plane
    centroid = points.mean(axis=0)
    centred = points - centroid
    if constraint == "parallel":
        normal = plane[:3]
    elif constraint == "perpendicular":
        # The normal is the direction across the axis in which the points spread least.
        basis = _basis_across(axis)  # (2,3)
        flat = centred @ basis.T
        _, vectors = np.linalg.eigh(flat.T @ flat)
        normal = vectors[:, 0] @ basis
    else:
        _, vectors = np.linalg.eigh(centred.T @ centred)
        normal = vectors[:, 0]
    normals, offsets = _oriented(normal[None], np.array([-normal @ centroid]))
    if normals[0] @ plane[:3] < np.cos(np.radians(30.0)) or not _within(normals[0], constraint, axis, max_angle_deg):
        return plane  # the inliers are not one plane, or not one the constraint allows
    return np.append(normals[0], offsets[0])


@dataclass(frozen=True)
class RansacSettings:
    """How :func:`ransac_plane` searches: what counts as an inlier, and how many hypotheses it draws and scores."""

    threshold: float = 0.02  # metres: a point within this distance of the plane is an inlier ...
    noise_sigmas: float = 0.0  # ... or within this many standard deviations of the depth noise, if larger
    n_hypotheses: int = 200  # candidate planes drawn from minimal samples
    score_size: int = 1024  # candidates are scored on at most this many points
    draw_size: int = 4096  # minimal samples are drawn from at most this many points
    local_cell: float = 0.6  # metres: half of the samples are local, within cubes of this side
    refine_iterations: int = 2  # least-squares refits of the best candidate on all the points


def ransac_plane(
    points: np.ndarray,
    rng: np.random.Generator,
    settings: RansacSettings | None = None,
    *,
    constraint: PlaneConstraint = "free",
    axis: np.ndarray | None = None,
    max_angle_deg: float = 90.0,
    offset_range: tuple[float, float] | None = None,
) -> PlaneFit | None:
    """Best plane through ``points`` (N,3) by seeded RANSAC, or None if none can be formed.

    ``constraint`` restricts the normal: ``"cone"`` within ``max_angle_deg`` of ``axis`` (the normal
    oriented towards the camera side), ``"across"`` within ``max_angle_deg`` of perpendicular to
    ``axis`` (a near-vertical plane when ``axis`` is up), ``"perpendicular"`` exactly perpendicular to
    ``axis`` (a vertical plane), ``"parallel"`` to ``axis`` (a horizontal plane).  A point is an inlier within
    ``settings.threshold``, or within ``settings.noise_sigmas`` standard deviations of the depth noise if
    larger.  ``offset_range`` bounds the camera's distance to the plane (``d``).  Hypotheses are drawn from at
    most ``settings.draw_size`` points (half of them local: within ``settings.local_cell`` cubes), scored on at
    most ``settings.score_size``, and the best is refined on all of ``points``.
    """
    if len(points) < 3:
        return None
    settings = settings or RansacSettings()
    threshold, noise_sigmas = settings.threshold, settings.noise_sigmas
    if constraint != "free":
        if axis is None:
            raise ValueError(f"plane constraint {constraint!r} needs an axis")
        axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    draw_size, score_size = settings.draw_size, settings.score_size
    drawn = points if len(points) <= draw_size else points[rng.integers(0, len(points), draw_size)]
    normals, offsets = _hypotheses(
        drawn, rng, settings.n_hypotheses, constraint, axis, max_angle_deg, local_cell=settings.local_cell
    )
    if offset_range is not None:
        keep = (offsets >= offset_range[0]) & (offsets <= offset_range[1])
        normals, offsets = normals[keep], offsets[keep]
    if len(normals) == 0:
        return None
    scored = points if len(points) <= score_size else points[rng.integers(0, len(points), score_size)]
    residuals = normals @ scored.T  # (H, M); in place below: the same values without temporaries
    residuals += offsets[:, None]
    np.abs(residuals, out=residuals)
    if noise_sigmas > 0:
        scores = np.count_nonzero(
            residuals < noise_thresholds(ranges_of(scored), offsets, threshold, noise_sigmas), axis=1
        )
    else:  # every threshold is ``threshold``
        scores = np.count_nonzero(residuals < threshold, axis=1)
    best = int(np.argmax(scores))
    plane = np.append(normals[best], offsets[best])
    ranges = ranges_of(points) if noise_sigmas > 0 else None

    def inliers_of(plane: np.ndarray) -> np.ndarray:
        distances = np.abs(points @ plane[:3] + plane[3])
        if ranges is None:
            return distances < threshold
        return distances < noise_thresholds(ranges, plane[3], threshold, noise_sigmas)

    inliers = inliers_of(plane)
    for _ in range(settings.refine_iterations):
        plane = refit_plane(points[inliers], plane, constraint, axis, max_angle_deg)
        inliers = inliers_of(plane)
    return PlaneFit(plane=plane, inliers=inliers)


def floor_frame_transform(plane: np.ndarray, viewing: np.ndarray | None = None) -> np.ndarray:
    """4×4 transform camera → observer floor frame for a floor ``plane`` (normal up, camera side +).

    Forward is ``viewing`` (the camera's viewing direction in the cloud's coordinates; by default the
    optical axis, +z) projected onto the floor."""
    down = -np.asarray(plane[:3], dtype=float)
    if viewing is None:
        forward = np.array([0.0, 0.0, 1.0]) - down[2] * down  # the optical axis projected onto the floor
        if np.linalg.norm(forward) < 1e-6:  # looking straight down: the image's up direction is forward
            forward = np.array([0.0, -1.0, 0.0]) - down[1] * down
    else:
        viewing = np.asarray(viewing, dtype=float)
        forward = viewing - (viewing @ down) * down
        if np.linalg.norm(forward) < 1e-6:  # looking straight down: any direction along the floor
            forward = _basis_across(down)[0]
    forward /= np.linalg.norm(forward)
    transform = np.eye(4)
    transform[:3, :3] = np.stack([np.cross(down, forward), down, forward])
    return transform


def to_frame(transform: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a 4×4 rigid transform to (N,3) points."""
    # A contiguous copy of the transposed rotation: numpy's matmul is ~10x slower on the transposed view.
    return points @ np.ascontiguousarray(transform[:3, :3].T) + transform[:3, 3]


def _sample(points: np.ndarray, size: int, rng: np.random.Generator) -> np.ndarray:
    return points if len(points) <= size else points[rng.integers(0, len(points), size)]


def _principal_extents(points: np.ndarray, normal: np.ndarray) -> tuple[float, float]:
    """Extents (2nd–98th percentile) of ``points`` along the two principal directions of the plane."""
    if len(points) < 3:
        return 0.0, 0.0
    centred = points - points.mean(axis=0)
    flat = centred - np.outer(centred @ normal, normal)
    _, vectors = np.linalg.eigh(flat.T @ flat)
    coords = flat @ vectors[:, 1:]
    low, high = percentile_columns(coords, [2, 98])
    return float(high[0] - low[0]), float(high[1] - low[1])


def viewing_direction(points: np.ndarray) -> np.ndarray:
    """Unit mean direction from the camera (the origin) to ``points`` (N,3): where the camera looks."""
    ranges = ranges_of(points)
    seen = ranges > 1e-9
    mean = (points[seen] / ranges[seen, None]).mean(axis=0) if seen.any() else np.array([0.0, 0.0, 1.0])
    length = np.linalg.norm(mean)
    return mean / length if length > 1e-9 else np.array([0.0, 0.0, 1.0])


def _centre_of_view(points: np.ndarray, plane: np.ndarray, viewing: np.ndarray) -> np.ndarray:
    """The camera's forward direction along the floor ``plane``: the middle of the points' bearings
    (2nd–98th percentile) about the floor normal, starting from ``viewing`` projected on the floor.  The
    field of view is symmetric about the optical axis; the mean direction leans towards the fuller side."""
    down = -plane[:3]
    forward = viewing - (viewing @ down) * down
    if np.linalg.norm(forward) < 1e-6:
        return viewing
    forward /= np.linalg.norm(forward)
    right = cross3(down, forward)
    bearings = np.arctan2(points @ right, points @ forward)
    low, high = percentile(bearings, [2, 98])
    middle = 0.5 * (low + high)
    return np.cos(middle) * forward + np.sin(middle) * right


@dataclass(frozen=True)
class FloorSettings:
    """What :func:`find_floor` takes for the floor, and how it searches."""

    threshold: float = 0.02  # metres: the plain inlier band of the plane search
    noise_sigmas: float = 2.5  # the floor mask's band, widened by this many standard deviations of depth noise
    up_prior: tuple[float, float, float] = (0.0, -1.0, 0.0)  # the expected floor normal, camera frame (−y)
    max_tilt_deg: float = 60.0  # how far the floor normal may be from up_prior
    max_candidates: int = 5  # roughly horizontal planes looked at (twice as many of any orientation)
    min_fraction: float = 0.02  # of the sampled points, at least, on the floor
    min_extent: float = 0.8  # metres: the floor's footprint, both ways, at least
    max_below_fraction: float = 0.1  # of the sampled points, at most, below the floor
    camera_height_range: tuple[float, float] = (0.1, 3.0)  # metres: the camera's height above the floor
    sample_size: int = 4096  # planes are searched for on a random sample of this many points
    max_pitch_deg: float = 70.0  # any-orientation fallback: how far below the floor's plane the camera may look


def _any_orientation_floor(
    sample: np.ndarray, rng: np.random.Generator, settings: FloorSettings, min_count: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The floor of a cloud in an unknown frame, as ``(plane, on_plane, viewing direction)``, or None.

    Large planes of any orientation are found one after another.  The floor is the largest (most points
    in its band, at least ``min_count``) of those with a footprint of ``settings.min_extent`` metres both
    ways, the camera ``settings.camera_height_range`` above it and (almost) nothing beyond it, that the
    camera looks down at rather than up at (the viewing direction — the points' mean direction — points
    into it) but not head-on (the viewing direction at most ``settings.max_pitch_deg`` below the plane: a
    wall facing the camera is not a floor)."""
    threshold, camera_height_range = settings.threshold, settings.camera_height_range
    viewing = viewing_direction(sample)
    remaining = np.ones(len(sample), dtype=bool)
    usable: list[tuple[np.ndarray, np.ndarray]] = []
    search = RansacSettings(threshold=threshold)
    for _ in range(2 * settings.max_candidates):
        if remaining.sum() < min_count:
            break
        fit = ransac_plane(sample[remaining], rng, search, offset_range=camera_height_range)
        if fit is None or fit.count < min_count:
            break
        plane = fit.plane
        distances = sample @ plane[:3] + plane[3]
        on_plane = np.abs(distances) < threshold
        remaining &= ~on_plane
        looking_down = -(viewing @ plane[:3])
        if (
            on_plane.sum() >= min_count
            and np.mean(distances < -2 * threshold) <= settings.max_below_fraction
            and np.sin(np.radians(settings.max_pitch_deg)) >= looking_down > 0.0
            and min(_principal_extents(sample[on_plane], plane[:3])) >= settings.min_extent
        ):
            usable.append((plane, on_plane))
    if not usable:
        return None
    plane, on_plane = max(usable, key=lambda candidate: int(candidate[1].sum()))
    return plane, on_plane, viewing


@dataclass(frozen=True)
class Floor:
    plane: np.ndarray  # (4,) camera coordinates, normal up, d = camera height
    camera_to_floor: np.ndarray  # (4,4) camera → observer floor frame
    mask: np.ndarray  # (N,) bool: floor points and everything below the floor

    @property
    def camera_height(self) -> float:
        return float(self.plane[3])


def find_floor(points: np.ndarray, settings: FloorSettings | None = None, *, seed: int = 0) -> Floor:
    """The floor of a camera-frame cloud (N,3); NaN rows are allowed and never floor.  ``seed`` seeds the
    sampling and RANSAC; the names below are fields of ``settings`` (:class:`FloorSettings`).

    Roughly horizontal planes — normal, oriented towards the camera, within ``max_tilt_deg`` of
    ``up_prior`` (camera −y: pitch up to ~45° with roll up to ~20°, while walls and ceilings stay
    outside the cone) — are found one after another on a random sample.  The floor is the lowest of
    those with at least ``min_fraction`` of the points, a footprint of ``min_extent`` metres both ways
    and almost nothing below it (a seat or table top has legs and floor beneath it).  The search uses the
    plain ``threshold`` (bands widened for far planes would favour slanted planes through far clutter);
    the mask marks the floor band, widened by ``noise_sigmas`` standard deviations of depth noise, and
    everything below it.

    When no such plane qualifies — the cloud need not be in the optical frame: SUN RGB-D's upright frame
    has z up — planes of any orientation are tried (``_any_orientation_floor``), and the floor frame's
    forward is then the middle of the view along the floor instead of the projected +z axis.

    Raises EmptyCloudError when no point is finite, NoFloorError when no plane qualifies.
    """
    settings = settings or FloorSettings()
    threshold, noise_sigmas, max_tilt_deg = settings.threshold, settings.noise_sigmas, settings.max_tilt_deg
    camera_height_range = settings.camera_height_range
    points = np.asarray(points, dtype=float)
    finite = finite_rows(points)
    all_finite = bool(finite.all())
    valid = points if all_finite else points[finite]
    if len(valid) == 0:
        raise EmptyCloudError("the point cloud has no finite points (it is empty or all NaN)")
    rng = np.random.default_rng(seed)
    up = np.asarray(settings.up_prior, dtype=float) / np.linalg.norm(settings.up_prior)
    sample = _sample(valid, settings.sample_size, rng)
    sample_ranges = ranges_of(sample)
    min_count = max(30, int(settings.min_fraction * len(sample)))
    remaining = np.ones(len(sample), dtype=bool)
    candidates: list[tuple[np.ndarray, np.ndarray, float]] = []
    for _ in range(settings.max_candidates):
        if remaining.sum() < min_count:
            break
        fit = ransac_plane(
            sample[remaining],
            rng,
            RansacSettings(threshold=threshold),
            constraint="cone",
            axis=up,
            max_angle_deg=max_tilt_deg,
            offset_range=camera_height_range,
        )
        if fit is None or fit.count < min_count or (candidates and fit.count < 0.3 * candidates[0][1].sum()):
            break
        plane = fit.plane
        distances = sample @ plane[:3] + plane[3]
        band = threshold
        on_plane = np.abs(distances) < band
        candidates.append((plane, on_plane, float(np.mean(distances < -2 * band))))
        remaining &= ~on_plane
    usable = [
        (plane, on_plane)
        for plane, on_plane, below in candidates
        if on_plane.sum() >= min_count
        and below <= settings.max_below_fraction
        and camera_height_range[0] <= plane[3] <= camera_height_range[1]
        and min(_principal_extents(sample[on_plane], plane[:3])) >= settings.min_extent
    ]
    viewing = None
    if not usable:
        # The cloud may not be in the optical frame (SUN RGB-D's upright frame has z up): any large plane
        # with the camera above it and (almost) nothing beyond it can be the floor.
        found = _any_orientation_floor(sample, rng, settings, min_count)
        if found is not None:
            usable, viewing = [found[:2]], found[2]
    if not usable:
        described = "; ".join(
            f"{plane[3]:.2f} m from the camera, {on.sum()}/{len(sample)} sampled points, {below:.0%} below it"
            for plane, on, below in candidates
        )
        raise NoFloorError(
            "no floor found: no large, roughly horizontal plane with nothing below it "
            + (f"(candidate planes: {described})" if described else "(no roughly horizontal plane at all)")
        )
    plane, on_plane = max(usable, key=lambda candidate: candidate[0][3])
    for _ in range(2):
        if viewing is None:
            plane = refit_plane(sample[on_plane], plane, "cone", up, max_tilt_deg)
        else:
            plane = refit_plane(sample[on_plane], plane, "cone", plane[:3], 20.0)
        on_plane = np.abs(sample @ plane[:3] + plane[3]) < noise_thresholds(
            sample_ranges, plane[3], threshold, noise_sigmas
        )
    floor_band = (valid @ plane[:3] + plane[3]) < noise_thresholds(
        ranges_of(valid), plane[3], threshold, noise_sigmas
    )
    if all_finite:
        mask = floor_band
    else:
        mask = np.zeros(len(points), dtype=bool)
        mask[finite] = floor_band
    if viewing is not None:
        viewing = _centre_of_view(sample, plane, viewing)
    return Floor(plane=plane, camera_to_floor=floor_frame_transform(plane, viewing), mask=mask)


@dataclass(frozen=True)
class Walls:
    planes: list[np.ndarray]  # (4,) each, in the observer floor frame
    mask: np.ndarray  # (N,) bool: wall points and everything behind a wall


@dataclass(frozen=True)
class WallSettings:
    """What :func:`find_walls` takes for a wall, and how it searches."""

    threshold: float = 0.03  # metres: the plain inlier band of the plane search
    noise_sigmas: float = 2.5  # the wall's band (and what is behind it), widened by this many noise deviations
    max_walls: int = 4  # walls found, at most
    max_attempts: int = 8  # vertical planes looked at, at most
    min_length: float = 1.2  # metres along the floor: a long wall ...
    min_coverage: float = 0.9  # ... with this share of its length occupied in 10 cm bins
    min_fraction: float = 0.02  # of the cloud, at least, on a wall
    min_points: int = 300  # points, at least, on a wall
    min_top: float = 0.5  # metres: a wall reaches this high above the floor (or the top of what was seen)
    tall_top: float = 1.3  # metres: a narrower wall rises above this, taller than the furniture
    max_behind: float = 0.05  # of the wall's own points, at most, behind it
    end_margin: float = 0.25  # metres: the masked extent is lengthened by this at each end
    top_of_view_deg: float | None = None  # elevation of the image's top row above the optical axis, if known
    view_margin_deg: float = 1.0  # a wall's points within this of the top row rise out of the view
    sample_size: int = 4096  # planes are searched for on a random sample of this many points


def find_walls(
    points_floor: np.ndarray,
    camera_height: float,
    settings: WallSettings | None = None,
    *,
    camera_to_floor: np.ndarray | None = None,
    seed: int = 0,
) -> Walls:
    """Walls among observer-floor-frame points (N,3) that are not floor: large vertical planes.  ``seed``
    seeds the sampling and RANSAC; the names below are fields of ``settings`` (:class:`WallSettings`).

    A wall has at least ``min_points`` points and ``min_fraction`` of the cloud.  It spans ``min_length``
    metres along the floor with ``min_coverage`` of that span occupied in 10 cm bins (a row of chair
    backs has gaps; furniture in front of a wall hides its foot, not the wall above it) or, narrower,
    rises above ``tall_top`` metres, taller than the furniture, or from the floor out of the top of the
    image (given ``camera_to_floor`` and ``top_of_view_deg``, the elevation of the image's top row above
    the optical axis: its points come within ``view_margin_deg`` of it).  It reaches ``min_top`` metres above the
    floor or the top of what was seen, and has almost nothing behind it (at most ``max_behind`` of its
    own points' worth, within its extent): the back of a chair or a person has the rest of the room
    behind it.  Its points and what is behind it within its extent, lengthened by ``end_margin`` at each
    end, are masked (behind a wall there can only be noise).
    """
    settings = settings or WallSettings()
    threshold, noise_sigmas, min_points = settings.threshold, settings.noise_sigmas, settings.min_points
    top_of_view_deg = settings.top_of_view_deg
    points_floor = np.asarray(points_floor, dtype=float)
    rng = np.random.default_rng(seed)
    walls: list[tuple[np.ndarray, float, float]] = []  # plane and its extent along the floor
    n = len(points_floor)
    mask = np.zeros(n, dtype=bool)
    if n < min_points:
        return Walls([], mask)
    up = np.array([0.0, -1.0, 0.0])
    sample = _sample(points_floor, settings.sample_size, rng)
    sample_ranges = ranges_of(sample)
    sample_heights = camera_height - sample[:, 1]
    top_seen = float(percentile(sample_heights, 99))
    if camera_to_floor is not None and top_of_view_deg is not None:
        camera_points = sample @ camera_to_floor[:3, :3]  # floor → camera (the inverse rotation)
        elevation = np.degrees(np.arctan2(-camera_points[:, 1], camera_points[:, 2]))  # above the optical axis
    min_count = max(20, int(settings.min_fraction * len(sample)), int(min_points * len(sample) / n))
    remaining = np.ones(len(sample), dtype=bool)
    search = RansacSettings(threshold=threshold, n_hypotheses=150, score_size=768)

    def behind_wall(
        points: np.ndarray, ranges: np.ndarray, plane: np.ndarray, low: float, high: float, beyond: bool = False
    ) -> np.ndarray:
        """Points on the wall (within its noise band) or behind it, within its extent along the floor;
        with ``beyond``, only those behind its noise band."""
        along = points @ cross3(plane[:3], up)
        within = (along >= low - threshold) & (along <= high + threshold)
        band = noise_thresholds(ranges, plane[3], threshold, noise_sigmas)
        return within & (points @ plane[:3] + plane[3] < (-band if beyond else band))

    for _ in range(settings.max_attempts):
        if remaining.sum() < min_count or len(walls) == settings.max_walls:
            break
        # The plain threshold: bands widened for far planes would favour planes through clutter.
        fit = ransac_plane(sample[remaining], rng, search, constraint="perpendicular", axis=up)
        if fit is None or fit.count < min_count:
            break
        plane = fit.plane
        members = np.flatnonzero(remaining)[fit.inliers]
        remaining[members] = False
        along = sample[members] @ cross3(plane[:3], up)
        low, high = percentile(along, [1, 99])
        n_bins = max(1, int(np.ceil((high - low) / 0.1)))
        occupied = np.unique(np.clip(((along - low) / 0.1).astype(int), 0, n_bins - 1))
        foot, top = percentile(sample_heights[members], [5, 95])
        long_wall = high - low >= settings.min_length and len(occupied) / n_bins >= settings.min_coverage
        # Narrower: taller than furniture, or from the floor up out of the view.
        out_of_view = (
            camera_to_floor is not None
            and top_of_view_deg is not None
            and float(percentile(elevation[members], 99)) >= top_of_view_deg - settings.view_margin_deg
        )
        tall_wall = high - low >= 0.3 and (top >= settings.tall_top or (foot <= 0.1 and out_of_view))
        if not ((long_wall or tall_wall) and (top >= settings.min_top or top >= top_seen - 0.1)):
            continue
        if behind_wall(sample, sample_ranges, plane, low, high, beyond=True).sum() > settings.max_behind * len(members):
            continue
        walls.append((plane, float(low) - settings.end_margin, float(high) + settings.end_margin))
        remaining &= ~behind_wall(sample, sample_ranges, plane, low, high)
    ranges = ranges_of(points_floor)
    for plane, low, high in walls:
        mask |= behind_wall(points_floor, ranges, plane, low, high)
    return Walls([plane for plane, _, _ in walls], mask)
