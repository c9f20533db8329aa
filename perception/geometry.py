"""Centre, size and orientation of one cluster in the observer floor frame (paper, Sections 4.1–4.3).

Frame: the observer floor frame of :mod:`perception.floor` — origin at the camera, x right, y down
along the floor normal (the floor is ``y = camera_height``), z forward along the floor.

* ``size``: ``[width, height, depth]``.  Height is from the floor to the top of the cluster.  Width and
  depth are the extents of the footprint (the points projected onto the floor): across and along the
  facing direction for an oriented object, otherwise along the sides of the footprint's minimum-area
  rectangle, width being the side closer to the x axis.
* ``centre``: the centre of that box — of the footprint rectangle on the floor, half the height above
  the floor: the paper's "3D centre point" of the object.  The centroid of the points (PCL's
  ``compute3DCentroid``, kept as ``centroid``) lies on the visible side, up to a quarter of the
  object's depth towards the camera (26 cm for an armchair, against 4 cm for the box centre).
* ``facing``: Section 4.3 searches each cluster for a horizontal plane (the seat) and a vertical plane
  (the back).  Both found: the object is oriented and faces along the back's normal, pointing to the
  side where the seat is.  Only the back: the object is "oriented towards the background" and faces
  ``[0, 0, 1]`` (or, with ``background_facing="plane"``, along the back's normal pointing away from
  the observer).  Otherwise it is not oriented and ``facing`` is None.

Seat candidates are peaks of the histogram of point heights at sitting height or above (a Hough
transform for horizontal planes), keeping only points with nothing just above or below them (the
slice of a vertical surface is not a seat) and spread over a seat-sized footprint; the tops of two
armrests count, as a plane in pieces does for RANSAC.  The back is found by seeded RANSAC among the
points above the lowest candidate, for planes within 25° of vertical (chair backs recline): it must
rise above the seat to the top of the object (armrests and the front of a solid base do not), be wide,
covered across its width and at its top (not a stool's two legs, not the side of an armrest), tall
enough, and flat (a bin's wall fits a plane in a narrow strip only and bends away from it).  Without
a seat the back must also be a solid surface.  A chair seen from the side shows its back edge-on, too
oblique to return points: then the part rising above one end of the seat is the back, square to the
side of the seat that faces it (:func:`back_seen_edge_on`).

Measured on random single-object views (camera 0.6–1.6 m high, pitch 0–40°, roll ±15°, objects fully
in view 1.2–3.5 m away, any yaw; tests/test_geometry.py): with ``background_facing="plane"`` 95 % of
chairs face the right 45° sector (median error under 1°, side views are most of the misses), 89 % with
``"paper"`` (rear views with the seat hidden snap to the background); no stool, bin or table came out
oriented.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import dataclass
from typing import Literal

import numpy as np
from qsn3d.perception.clusters import cell_keys
from qsn3d.perception.floor import DEPTH_NOISE_PER_M2, RansacSettings, ransac_plane
from qsn3d.perception.numeric import cross3, percentile, percentile_columns, ranges_of
from scipy.spatial import ConvexHull, QhullError

UP = np.array([0.0, -1.0, 0.0])  # in the observer floor frame (y down)
BACKGROUND = np.array([0.0, 0.0, 1.0])

Orientation = Literal["oriented", "towards_background", "not_oriented"]


@dataclass(frozen=True)
class Seat:
    height: float  # above the floor, metres
    inliers: np.ndarray  # (M,) bool over the cluster's points
    centre: np.ndarray  # (3,) centroid of the inliers


@dataclass(frozen=True)
class Back:
    plane: np.ndarray  # (4,) floor frame, normal horizontal-projected not guaranteed (may recline)
    inliers: np.ndarray  # (M,) bool over the cluster's points
    centre: np.ndarray  # (3,) centroid of the inliers


@dataclass(frozen=True)
class ObjectGeometry:
    centre: np.ndarray  # (3,) floor frame: centre of the perceived box
    centroid: np.ndarray  # (3,) floor frame: mean of the points
    size: np.ndarray  # (3,) width, height, depth
    facing: np.ndarray | None  # (3,) unit, horizontal, or None
    orientation: Orientation
    seat: Seat | None
    back: Back | None


_RECTANGLES: OrderedDict[bytes, tuple[np.ndarray, np.ndarray, np.ndarray]] = OrderedDict()
_RECTANGLES_LOCK = threading.Lock()
_RECTANGLES_KEPT = 32  # footprints: a frame's clusters, asked for by both merges and the geometry
_RECTANGLES_MAX_POINTS = 100_000  # a larger footprint is not kept (its key alone would be 1.6 MB)


def footprint_rectangle(xz: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-area rectangle of a footprint (M,2): (axes (2,2) unit rows, extents (2,), centre (2,)).

    The orientation comes from the convex hull (rotating calipers over the hull's edge directions);
    the extents are the 1st–99th percentiles of all points along those axes, so that a few noisy
    points do not inflate them.  The first axis is the one closer to the x axis.

    The answers for the last few footprints are kept, by their exact bytes: the segmentation asks for the
    same cluster's three times (both merges of fragments, then its geometry), and gets copies.
    """
    xz = np.asarray(xz)
    # Kept by layout too (``points[:, [0, 2]]`` is Fortran-ordered): the same bytes laid out otherwise, or a
    # strided view, might be multiplied by another kernel and round otherwise.
    layout = b"C" if xz.flags.c_contiguous else b"F" if xz.flags.f_contiguous else None
    if xz.dtype != np.float64 or xz.ndim != 2 or layout is None or not 3 <= len(xz) <= _RECTANGLES_MAX_POINTS:
        return _footprint_rectangle(xz)
    key = layout + xz.shape[1].to_bytes(2, "little") + xz.tobytes(order="A")
    with _RECTANGLES_LOCK:
        kept = _RECTANGLES.get(key)
        if kept is not None:
            _RECTANGLES.move_to_end(key)
    if kept is None:
        kept = _footprint_rectangle(xz)
        with _RECTANGLES_LOCK:
            _RECTANGLES[key] = kept
            while len(_RECTANGLES) > _RECTANGLES_KEPT:
                _RECTANGLES.popitem(last=False)
    return kept[0].copy(), kept[1].copy(), kept[2].copy()


def _footprint_rectangle(xz: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if len(xz) < 3:
        centre = xz.mean(axis=0) if len(xz) else np.zeros(2)
        return np.eye(2), np.zeros(2), centre
    try:
        candidates = _hull_candidates(xz)
        hull = candidates[ConvexHull(candidates).vertices]
        edges = np.roll(hull, -1, axis=0) - hull
        angles = np.unique(np.mod(np.arctan2(edges[:, 1], edges[:, 0]), np.pi / 2))
    except QhullError:  # collinear points
        angles = np.array([0.0])
        hull = xz
    directions = np.stack([np.cos(angles), np.sin(angles)], axis=1)  # (K,2)
    u = hull @ directions.T  # (H,K)
    v = hull @ np.stack([-directions[:, 1], directions[:, 0]], axis=1).T
    areas = (u.max(axis=0) - u.min(axis=0)) * (v.max(axis=0) - v.min(axis=0))
    first = directions[int(np.argmin(areas))]
    axes = np.stack([first, [-first[1], first[0]]])
    if abs(axes[1, 0]) > abs(axes[0, 0]):
        axes = axes[::-1]
    coords = xz @ axes.T
    low, high = percentile_columns(coords, [1, 99])
    return axes, high - low, ((low + high) / 2) @ axes


def _hull_candidates(xz: np.ndarray) -> np.ndarray:
    """The points of a footprint (M, 2) that can be vertices of its convex hull: all but those strictly inside
    the polygon of its extreme points along x, z and the two diagonals (Akl-Toussaint), by a margin far
    above rounding, so that the hull (its vertex set, which is all footprint_rectangle uses) is the one of
    all the points, at a fraction of Qhull's time on a whole cluster."""
    if len(xz) < 64:
        return xz
    x, z = np.ascontiguousarray(xz[:, 0]), np.ascontiguousarray(xz[:, 1])
    plus, minus = x + z, x - z
    # Counter-clockwise (x right, z up): leftmost, lowest-left, lowest, lowest-right, rightmost, ...
    extremes = [int(np.argmin(x)), int(np.argmin(plus)), int(np.argmin(z)), int(np.argmax(minus)),
                int(np.argmax(x)), int(np.argmax(plus)), int(np.argmax(z)), int(np.argmin(minus))]
    corners = [index for position, index in enumerate(extremes) if index != extremes[position - 1]]  # no repeats
    if len(corners) < 3:
        return xz
    span = float(max(x.max() - x.min(), z.max() - z.min()))
    margin = 1e-9 * max(span, 1e-300) ** 2
    inside = np.ones(len(xz), dtype=bool)
    for first, second in zip(corners, corners[1:] + corners[:1], strict=True):
        (ax, az), (bx, bz) = xz[first], xz[second]
        inside &= (bx - ax) * (z - az) - (bz - az) * (x - ax) > margin  # strictly to the left of the edge
    inside[corners] = False
    return xz if not inside.any() else xz[~inside]


def _box_along(xz: np.ndarray, direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Extents (across, along; 1st–99th percentile) of a footprint (M,2) in the frame of a horizontal
    ``direction``, and the centre (2,) of that rectangle."""
    along = np.array([direction[0], direction[2]])
    along /= np.linalg.norm(along)
    axes = np.stack([np.array([-along[1], along[0]]), along])
    low, high = percentile_columns(xz @ axes.T, [1, 99])
    return high - low, ((low + high) / 2) @ axes


def _spread(xz: np.ndarray) -> tuple[float, float]:
    """Extents (5th–95th percentile) of 2D points along their principal axes, largest first."""
    if len(xz) < 3:
        return 0.0, 0.0
    centred = xz - xz.mean(axis=0)
    _, vectors = np.linalg.eigh(centred.T @ centred)
    low, high = percentile_columns(centred @ vectors[:, ::-1], [5, 95])
    return float(high[0] - low[0]), float(high[1] - low[1])


@dataclass(frozen=True)
class SeatSettings:
    """What :func:`find_seats` takes for a seat: a horizontal surface at sitting height or above."""

    min_height: float = 0.33  # metres above the floor: sitting height (a stool's rungs are lower)
    max_height: float = 0.9  # metres above the floor, at most
    threshold: float = 0.015  # metres: the plain inlier band about a candidate height
    noise_sigmas: float = 2.5  # the band, widened by this many standard deviations of depth noise
    min_extent: float = 0.15  # metres: the seat's spread on the floor, both ways, at least
    min_points: int = 25  # points, at least, on a seat (and in a histogram peak)
    cell: float = 0.03  # metres: the floor grid whose columns tell horizontal from vertical surfaces
    clearance: float = 0.08  # metres above and below a seat's points that stay (almost) empty
    bin_size: float = 0.005  # metres: the height histogram's bins
    max_peaks: int = 8  # histogram peaks tried, highest first


def find_seats(
    points: np.ndarray,
    heights: np.ndarray,
    camera_height: float,
    settings: SeatSettings | None = None,
) -> list[Seat]:
    """Seat candidates, lowest first: horizontal planes between ``min_height`` and ``max_height`` above
    the floor (sitting height and up: the rungs of a stool are lower) whose points span at least
    ``min_extent`` metres both ways on the floor.

    Candidate heights are peaks of the height histogram (a Hough transform for horizontal planes).
    Points at a candidate height lie on a horizontal surface only where their ``cell``-sized column of
    the floor grid holds few points just above or below it (within ``clearance``); a vertical surface
    crossing that height continues up and down, so the slice of a back or of a bin's wall is not a seat.
    Like a RANSAC plane, the plane may be in pieces: the tops of two armrests, when the cushion between
    them is hidden, are a horizontal plane in front of the back too.
    """
    settings = settings or SeatSettings()
    min_height, max_height, threshold = settings.min_height, settings.max_height, settings.threshold
    min_points = settings.min_points
    band = (heights >= min_height - threshold) & (heights <= max_height + threshold)
    if band.sum() < min_points:
        return []
    edges = np.arange(min_height - threshold, max_height + threshold + settings.bin_size, settings.bin_size)
    counts = np.histogram(heights[band], bins=edges)[0].astype(float)
    width = max(1, int(round(2 * threshold / settings.bin_size)))
    smoothed = np.convolve(counts, np.ones(width), mode="same")
    is_peak = (smoothed >= np.roll(smoothed, 1)) & (smoothed > np.roll(smoothed, -1)) & (smoothed >= min_points)
    peaks = np.flatnonzero(is_peak)
    peaks = peaks[np.argsort(-smoothed[peaks], kind="stable")][:settings.max_peaks]
    noise = settings.noise_sigmas * DEPTH_NOISE_PER_M2 * ranges_of(points)  # × the plane's distance from the camera
    # The floor grid's column of each point: its cube key with y flattened (only counts per column are
    # taken, so the keys need not be renumbered 0, 1, 2, ...).
    columns, _ = cell_keys(points * np.array([1.0, 0.0, 1.0]), settings.cell)
    n_columns = int(columns.max()) + 1
    seats: list[Seat] = []
    for peak in peaks:
        height = float((edges[peak] + edges[peak + 1]) / 2)
        if not min_height <= height <= max_height:
            continue
        reach = threshold + settings.clearance + noise.max() * camera_height
        nearby = np.flatnonzero(np.abs(heights - height) < reach)
        offsets = np.abs(heights[nearby] - height)
        tolerance = np.maximum(threshold, noise[nearby] * (camera_height - height))
        inliers = offsets < tolerance
        near = ~inliers & (offsets < tolerance + settings.clearance)
        inside = np.bincount(columns[nearby[inliers]], minlength=n_columns)
        around = np.bincount(columns[nearby[near]], minlength=n_columns)
        horizontal = (inside > 0) & (around <= 0.5 * inside)
        members = nearby[inliers & horizontal[columns[nearby]]]
        if len(members) < min_points:
            continue
        if min(_spread(points[members][:, [0, 2]])) < settings.min_extent:
            continue
        surface = np.zeros(len(points), dtype=bool)
        surface[members] = True
        seat_height = float(np.median(heights[members]))
        if all(abs(seat_height - other.height) > threshold for other in seats):
            seats.append(Seat(height=seat_height, inliers=surface, centre=points[members].mean(axis=0)))
    return sorted(seats, key=lambda seat: seat.height)


def _across_plane(points: np.ndarray, plane: np.ndarray) -> np.ndarray:
    """Coordinate of points along the horizontal direction of a near-vertical plane, centred."""
    across = cross3(plane[:3], UP)
    norm = np.linalg.norm(across)
    s = points @ (across / norm) if norm > 1e-6 else points[:, 0]
    return s - s.mean()


def _is_flat(points: np.ndarray, plane: np.ndarray, limit: float) -> bool:
    """False when the points bend away from the plane like a cylinder: the sagitta of a parabola
    fitted to their distance from the plane across its width exceeds ``limit``."""
    if len(points) < 10:
        return True
    s = _across_plane(points, plane)
    e = points @ plane[:3] + plane[3]
    design = np.stack([np.ones_like(s), s, s * s], axis=1)
    coefficients = np.linalg.lstsq(design, e, rcond=None)[0]
    half = (percentile(s, 95) - percentile(s, 5)) / 2
    return abs(coefficients[2]) * half * half <= limit


def _lateral_coverage(points: np.ndarray, plane: np.ndarray, cell: float) -> tuple[float, float]:
    """(width, covered fraction): the extent (2nd–98th percentile) of the points across the plane, and
    the fraction of ``cell``-wide strips of it that hold points.  A back (solid, slatted or spindled
    between rails) covers its width; two legs of a stool in one plane leave a gap."""
    s = _across_plane(points, plane)
    low, high = percentile(s, [2, 98])
    n_cells = max(1, int(np.ceil((high - low) / cell)))
    inside = s[(s >= low) & (s <= high)]
    occupied = np.unique(np.minimum(((inside - low) / cell).astype(int), n_cells - 1))
    return float(high - low), len(occupied) / n_cells


def _surface_coverage(points: np.ndarray, heights: np.ndarray, plane: np.ndarray, cell: float) -> float:
    """Fraction of the (across × height) rectangle of a near-vertical plane's points (2nd–98th
    percentiles) that ``cell``-sized squares holding points cover."""
    s = _across_plane(points, plane)
    (low, bottom), (high, top) = percentile_columns(np.stack([s, heights], axis=1), [2, 98])
    keep = (s >= low) & (s <= high) & (heights >= bottom) & (heights <= top)
    n_across = max(1, int(np.ceil((high - low) / cell)))
    n_up = max(1, int(np.ceil((top - bottom) / cell)))
    column = np.minimum(((s[keep] - low) / cell).astype(int), n_across - 1)
    row = np.minimum(((heights[keep] - bottom) / cell).astype(int), n_up - 1)
    return len(np.unique(column * n_up + row)) / (n_across * n_up)


@dataclass(frozen=True)
class BackSettings:
    """What :func:`find_back` takes for a back: a near-vertical plane rising above the seat to the top."""

    min_bottom: float = 0.3  # metres above the floor: where a back begins when there is no seat
    max_tilt_deg: float = 25.0  # how far from vertical a back may recline
    threshold: float = 0.015  # metres: the plain inlier band of the plane search ...
    noise_sigmas: float = 2.5  # ... or this many standard deviations of depth noise, if larger
    local_cell: float = 0.15  # metres: RANSAC's local samples are drawn within cubes of this side
    max_planes: int = 3  # near-vertical planes tried
    min_points: int = 25  # points, at least, on a back
    min_width: float = 0.25  # metres: a back's width, at least ...
    min_coverage: float = 0.7  # ... with this share of it covered in strips ...
    coverage_cell: float = 0.03  # ... of this width (metres)
    min_top_span: float = 0.6  # the share of its width that its top quarter spans, at least
    min_tall: float = 0.15  # metres: a back's height, at least
    min_rise: float = 0.15  # metres: how far a back rises above the seat, at least
    top_margin: float = 0.12  # metres: a back reaches within this of the object's top
    flatness: float = 0.012  # metres: the sagitta, at most, of a parabola across the back
    min_solid: float = 0.75  # without a seat: the share of a back's extent covered in squares ...
    solid_cell: float = 0.04  # ... of this side (metres)


def find_back(
    points: np.ndarray,
    heights: np.ndarray,
    seat: Seat | None,
    rng: np.random.Generator,
    settings: BackSettings | None = None,
) -> Back | None:
    """The back: a near-vertical plane above the seat (above ``min_bottom`` when there is no seat).

    It must rise ``min_rise`` above the seat and reach within ``top_margin`` of the object's top; be at
    least ``min_width`` wide with ``min_coverage`` of its width covered in ``coverage_cell`` strips (two
    legs of a stool in one plane leave a gap), ``min_tall`` tall, as wide at its top (the top quarter
    spans ``min_top_span`` of its width: a back's top rail or edge does, the side of a back flush with
    the side of an armrest does not), and flat (a bin's wall is not).  Of several, the highest.  When
    the "seat" is the tops of armrests, the back is looked for in the top 0.3 m of the object.  Without
    a seat, the back must be a surface (``min_solid`` of its extent covered in ``solid_cell`` squares),
    not the frame of a stool's legs under the edge of its seat.
    """
    settings = settings or BackSettings()
    min_rise, min_points = settings.min_rise, settings.min_points
    top = float(percentile(heights, 99.5)) if len(heights) else 0.0
    if seat is not None and top < seat.height + min_rise:
        return None  # nothing rises above the seat: a stool, a table
    bottom = min(seat.height + 0.05, top - 0.3) if seat is not None else settings.min_bottom
    candidates = np.flatnonzero(heights > bottom)
    backs: list[tuple[float, int, Back]] = []  # (top, size, back): the back is the one reaching highest
    search = RansacSettings(threshold=settings.threshold, noise_sigmas=settings.noise_sigmas, n_hypotheses=150,
                            local_cell=settings.local_cell)
    for _ in range(settings.max_planes):
        if len(candidates) < min_points:
            break
        fit = ransac_plane(points[candidates], rng, search, constraint="across", axis=UP,
                           max_angle_deg=settings.max_tilt_deg)
        if fit is None or fit.count < min_points:
            break
        members = candidates[fit.inliers]
        candidates = candidates[~fit.inliers]
        plane_points = points[members]
        low, high = percentile(heights[members], [5, 95])
        width, coverage = _lateral_coverage(plane_points, fit.plane, settings.coverage_cell)
        if not (
            width >= settings.min_width
            and coverage >= settings.min_coverage
            and high - low >= settings.min_tall
            and high >= top - settings.top_margin
            and _is_flat(plane_points, fit.plane, settings.flatness)
        ):
            continue
        if seat is not None and high < seat.height + min_rise:
            continue
        upper = heights[members] >= high - 0.25 * (high - low)
        top_width = (_lateral_coverage(plane_points[upper], fit.plane, settings.coverage_cell)[0]
                     if upper.sum() >= 5 else 0.0)
        if top_width < settings.min_top_span * width:
            continue  # its top is narrow: the side of a back flush with the side of an armrest
        if seat is None and (_surface_coverage(plane_points, heights[members], fit.plane, settings.solid_cell)
                             < settings.min_solid):
            continue
        inliers = np.zeros(len(points), dtype=bool)
        inliers[members] = True
        backs.append((round(float(high), 2), len(members), Back(fit.plane, inliers, plane_points.mean(axis=0))))
        if high >= top - 0.03:
            break  # it reaches the top: no other plane can be higher
    if not backs:
        return None
    return max(backs, key=lambda candidate: candidate[:2])[2]  # an armrest's side is lower than the back


@dataclass(frozen=True)
class EdgeOnBackSettings:
    """What :func:`back_seen_edge_on` takes for a back seen edge-on, from the side."""

    upper_fraction: float = 0.4  # the top share of what rises above the seat (above any armrests)
    min_rise: float = 0.15  # metres: how far the object rises above the seat, at least
    min_points: int = 20  # points, at least, in that upper part
    min_offset: float = 0.08  # metres: how far the upper part stands from the seat's centre, at least


def back_seen_edge_on(
    points: np.ndarray,
    heights: np.ndarray,
    seat: Seat,
    settings: EdgeOnBackSettings | None = None,
) -> Back | None:
    """A back seen nearly edge-on, from the side: its face is too oblique to return points, so no plane
    fits, yet something rises above one end of the seat.  The back is the vertical plane through that
    upper part (the top ``upper_fraction`` of what rises above the seat: above any armrests), square
    to the side of the seat's minimum-area rectangle that faces it."""
    settings = settings or EdgeOnBackSettings()
    top = float(percentile(heights, 99.5))
    if top < seat.height + settings.min_rise:
        return None
    upper = heights > top - settings.upper_fraction * (top - seat.height)
    if upper.sum() < settings.min_points:
        return None
    centre = points[upper].mean(axis=0)
    towards_seat = (seat.centre - centre)[[0, 2]]
    if np.linalg.norm(towards_seat) < settings.min_offset:
        return None  # the upper part stands over the seat's middle: not a back
    axes, _, _ = footprint_rectangle(points[seat.inliers][:, [0, 2]])
    axis = axes[int(np.argmax(np.abs(axes @ towards_seat)))]
    normal = np.array([axis[0], 0.0, axis[1]])
    return Back(plane=np.append(normal, -normal @ centre), inliers=upper, centre=centre)


def _horizontal(direction: np.ndarray) -> np.ndarray | None:
    flat = np.array([direction[0], 0.0, direction[2]])
    norm = np.linalg.norm(flat)
    return None if norm < 1e-6 else flat / norm


@dataclass(frozen=True)
class GeometrySettings:
    """What :func:`object_geometry` takes for a seat and a back (section 4.3)."""

    seat: SeatSettings = SeatSettings()  # horizontal planes at sitting height (find_seats)
    back: BackSettings = BackSettings()  # the near-vertical plane above the seat (find_back)
    edge_on: EdgeOnBackSettings = EdgeOnBackSettings()  # a back seen from the side (back_seen_edge_on)


def object_geometry(
    points: np.ndarray,
    camera_height: float,
    settings: GeometrySettings | None = None,
    *,
    seed: int = 0,
    background_facing: Literal["paper", "plane"] = "paper",
) -> ObjectGeometry:
    """Centre, size and orientation of a cluster (M,3) in the observer floor frame.  ``seed`` seeds the
    back's RANSAC; ``background_facing`` is where an object whose back alone was found faces (module
    docstring)."""
    settings = settings or GeometrySettings()
    points = np.asarray(points, dtype=float)
    if len(points) == 0:
        raise ValueError("cannot describe an empty cluster")
    rng = np.random.default_rng(seed)
    centroid = points.mean(axis=0)
    heights = camera_height - points[:, 1]
    height = max(0.0, float(percentile(heights, 99.5)))
    # A back above the lowest seat candidate that has one (a cushion below two armrests' tops); with
    # no horizontal plane, a back alone.
    seats = find_seats(points, heights, camera_height, settings.seat)
    seat: Seat | None = None
    back: Back | None = None
    for candidate in seats:
        back = find_back(points, heights, candidate, rng, settings.back)
        if back is not None:
            seat = candidate
            break
    if not seats:
        back = find_back(points, heights, None, rng, settings.back)
    elif seat is None:
        seat = max(seats, key=lambda candidate: int(candidate.inliers.sum()))
        back = back_seen_edge_on(points, heights, seat, settings.edge_on)
    facing: np.ndarray | None = None
    orientation: Orientation = "not_oriented"
    if back is not None:
        normal = _horizontal(back.plane[:3])
        if normal is not None and seat is not None:
            offset = seat.centre - back.centre
            facing = normal if offset @ normal >= 0 else -normal
            orientation = "oriented"
        elif normal is not None:
            orientation = "towards_background"
            away = normal if normal @ back.centre >= 0 else -normal  # the observer is at the origin
            facing = away if background_facing == "plane" else BACKGROUND.copy()
    xz = points[:, [0, 2]]
    if facing is not None and orientation == "oriented":
        extents, middle = _box_along(xz, facing)
    else:
        _, extents, middle = footprint_rectangle(xz)
    return ObjectGeometry(
        centre=np.array([middle[0], camera_height - height / 2, middle[1]]),
        centroid=centroid,
        size=np.array([extents[0], height, extents[1]]),
        facing=facing,
        orientation=orientation,
        seat=seat,
        back=back,
    )
