"""The depth sensor (Kinect v1): its image, the ray through each pixel, and its depth noise; and opt-in
realistic sensor profiles (Kinect v1, Kinect v2, RealSense D435).

640×480 with the intrinsics of :data:`qsn3d.perception.camera.KINECT_V1` (fx = fy = 525, cx = 319.5,
cy = 239.5).  Depth noise is Gaussian in disparity with an axial standard deviation of 1.425e-3·z² m
(Khoshelham and Elberink, 2012), then quantised to 1/8 pixel of disparity (baseline × focal length =
0.075 m × 580 px, a step of about 2.9e-3·z² m).  Returns are missing (NaN) nearer than 0.5 m, beyond 4.5 m
and at grazing incidence (dropped with a probability rising from 0 at 70° to 1 at 85°), plus 0.5 % random
dropouts.  The colour image is registered to the depth image (one colour per pixel; :mod:`.colour`).

That is the default frame (the paper's; ``qsn3d evaluate`` and the tests render it, unchanged bit for bit).

Realistic sensors, opt in (:class:`SensorProfile`, :data:`PROFILES`): ``"realistic"`` (= ``"kinect-v1"``),
``"kinect-v2"`` (time of flight, 512×424) and ``"realsense-d435"`` (stereo, 640×480 aligned to colour) add
what the real captures of ``shared/reference/real`` show: missing depth on dark and shiny surfaces (in
blobs), at depth edges and in the emitter's shadow left of foreground edges; flying pixels between
foreground and background; disparity quantisation (Kinect v1 1/8 px of 580 px × 7.5 cm, D435 1/32 px of
425 px × 5 cm) or time-of-flight noise, depth in mm; the registered Kinect v1 frame's empty border; the
Kinect v2's dark corners; a hand-held camera (0.8-1.8 m, pitch 0-35° down, roll ±8°) and clutter on the
floor (:mod:`.clutter`).  Every draw comes from a generator seeded by the frame's seed.  Switch it on with:

* ``render_scene(layout, seed, sensor="realistic")`` — the layout's camera as given, plus 0-3 clutter things
  labelled ``LABEL_CLUTTER`` (listed in ``RenderedScene.clutter``, never in ``objects``: matched to no object,
  their clusters become ``clutter`` training clusters); set ``layout["camera"] =
  KINECT_V1_REALISTIC.hand_held_camera(rng)`` first for a hand-held pose;
* ``render_training_views(category, n, seed, sensor="realistic")`` — views from hand-held cameras;
* a layout object's ``"material": "dark" | "shiny" | "matte" | "metal-frame"`` (its thin parts, legs, bases
  and frames, shiny), else shiny, or with a metal frame, with the profile's shares.

:func:`depth_statistics` measures a depth image (missing share, floating pixels, the step at 3-4 m) to
compare synthetic frames with real ones.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from qsn3d.perception.camera import KINECT_V1, KINECT_V2, REALSENSE_D435, CameraIntrinsics

WIDTH, HEIGHT = KINECT_V1.width, KINECT_V1.height
FX, FY, CX, CY = KINECT_V1.fx, KINECT_V1.fy, KINECT_V1.cx, KINECT_V1.cy
MIN_RANGE, MAX_RANGE = 0.5, 4.5
AXIAL_SIGMA_PER_Z2 = 1.425e-3  # m / m², Khoshelham and Elberink (2012)
DISPARITY_FOCAL_BASELINE = 580.0 * 0.075  # px·m, IR camera focal length × projector baseline
DISPARITY_STEP = 1.0 / 8.0  # px, Kinect v1 sub-pixel disparity resolution
GRAZING_START_DEG, GRAZING_END_DEG = 70.0, 85.0
DROPOUT_RATE = 0.005


def pixel_rays() -> np.ndarray:
    """(480*640, 3) ray directions in camera coordinates with unit z (so a hit distance is a depth)."""
    v, u = np.mgrid[0:HEIGHT, 0:WIDTH]
    return np.stack([(u.ravel() - CX) / FX, (v.ravel() - CY) / FY, np.ones(u.size)], axis=1)


def kinect_depth(depth: np.ndarray, cos_incidence: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Kinect v1 depth from true depth: noise in disparity, 1/8 px quantisation, missing returns."""
    disparity = DISPARITY_FOCAL_BASELINE / depth
    sigma_disparity = AXIAL_SIGMA_PER_Z2 * DISPARITY_FOCAL_BASELINE  # σ_z = z²/(f·b)·σ_d
    disparity = disparity + rng.normal(0.0, sigma_disparity, size=depth.shape)
    disparity = np.round(disparity / DISPARITY_STEP) * DISPARITY_STEP
    with np.errstate(divide="ignore", invalid="ignore"):
        measured = DISPARITY_FOCAL_BASELINE / disparity
    incidence = np.degrees(np.arccos(np.clip(cos_incidence, 0.0, 1.0)))
    drop_probability = np.clip((incidence - GRAZING_START_DEG) / (GRAZING_END_DEG - GRAZING_START_DEG), 0, 1)
    missing = (
        ~np.isfinite(measured)
        | (measured < MIN_RANGE)
        | (measured > MAX_RANGE)
        | (rng.random(depth.shape) < np.maximum(drop_probability, DROPOUT_RATE))
    )
    return np.where(missing, np.nan, measured)


# --- realistic sensor profiles (opt in) ------------------------------------------------------------------
#
# The model above is the paper's frame, the one `qsn3d evaluate` and the tests render by default.  The
# profiles below add what real frames show besides Gaussian noise; nothing above uses them.


@dataclass(frozen=True)
class SensorProfile:
    """A depth sensor as real frames show it.  ``kind`` is ``"structured-light"`` (Kinect v1), ``"stereo"``
    (RealSense) or ``"time-of-flight"`` (Kinect v2).  Every random draw comes from the generator passed in.

    Depth: disparity sensors add Gaussian noise of ``disparity_sigma`` px to the disparity
    ``disparity_focal · baseline / z`` and round it to ``disparity_step`` px (steps growing with z²);
    time of flight adds noise of ``tof_sigma[0] + tof_sigma[1]·z²`` m.  Output depth is rounded to
    ``depth_unit`` m.  Missing returns: out of range, grazing incidence, ``dropout_rate`` at random; dark
    surfaces (albedo luminance below ``dark_luminance``: up to ``dark_dropout`` of their pixels, in
    blobs); shiny surfaces (``shiny_dropout`` in blobs, more at oblique incidence, and the specular spot);
    depth edges (a pixel whose neighbours within ``edge_band`` px are more than ``edge_jump``·z nearer or
    farther: missing with ``edge_dropout``, else with ``flying_rate`` a *flying pixel* at a depth drawn
    between the foreground's and the background's); the projector's or second imager's shadow beside
    foreground edges (``shadow``: background pixels the emitter, ``baseline`` m to the right, cannot see);
    the frame's ``border`` (registered Kinect v1 frames have none of their outer 8-28 px); the weak
    illumination of a time-of-flight camera's corners (``vignette``).
    Pose and room: a hand-held camera (``camera_height``, ``camera_pitch_deg`` down, ``camera_roll_deg``)
    and ``clutter`` things on the floor per room (:mod:`.clutter`)."""

    name: str
    intrinsics: CameraIntrinsics
    kind: str
    min_range: float
    max_range: float
    baseline: float = 0.0  # m, emitter or second imager to the right of the depth camera
    disparity_focal: float = 0.0  # px, focal length of the disparity computation
    disparity_sigma: float = 0.0  # px
    disparity_step: float = 0.0  # px
    tof_sigma: tuple[float, float] = (0.0, 0.0)  # m, m/m²
    depth_unit: float = 0.001  # m
    dropout_rate: float = 0.005  # isolated missing pixels (the real captures' walls have almost none)
    grazing_deg: tuple[float, float] = (70.0, 85.0)
    dark_luminance: float = 0.12
    dark_dropout: float = 0.8
    shiny_share: float = 0.15  # share of furniture drawn shiny when its layout does not say
    shiny_dropout: float = 0.5
    metal_frame_share: float = 0.3  # share of furniture whose thin parts (legs, bases, frames) are metal
    edge_jump: float = 0.06  # fraction of the depth
    edge_band: int = 1  # px
    edge_dropout: float = 0.3
    flying_rate: float = 0.15
    shadow: bool = True
    blob_px: int = 12  # size of the missing blobs on dark and shiny surfaces, px
    border: tuple[int, int, int, int] = (0, 0, 0, 0)  # px without depth at the top, bottom, left, right
    vignette: tuple[float, float] = (0.0, 0.0)  # radius (1 at the image's corners) beyond which returns at
    # 1.5 m fail, and how much sooner per metre farther (0: no vignette)
    camera_height: tuple[float, float] = (0.8, 1.8)
    camera_pitch_deg: tuple[float, float] = (0.0, 35.0)
    camera_roll_deg: tuple[float, float] = (-8.0, 8.0)
    clutter: tuple[int, int] = (0, 3)  # things on the floor per room, inclusive

    def hand_held_camera(self, rng: np.random.Generator) -> dict[str, float]:
        """A layout's ``"camera"``: height, pitch and roll drawn from the profile's ranges (three draws)."""
        return {
            "height": round(float(rng.uniform(*self.camera_height)), 3),
            "pitch_deg": round(float(rng.uniform(*self.camera_pitch_deg)), 2),
            "roll_deg": round(float(rng.uniform(*self.camera_roll_deg)), 2),
        }


KINECT_V1_REALISTIC = SensorProfile(
    name="kinect-v1", intrinsics=KINECT_V1, kind="structured-light", min_range=0.5, max_range=8.0,
    baseline=0.075, disparity_focal=580.0, disparity_sigma=AXIAL_SIGMA_PER_Z2 * DISPARITY_FOCAL_BASELINE,
    disparity_step=DISPARITY_STEP, flying_rate=0.07, border=(10, 10, 10, 26), dropout_rate=0.001,
)
KINECT_V2_REALISTIC = SensorProfile(
    name="kinect-v2", intrinsics=KINECT_V2, kind="time-of-flight", min_range=0.5, max_range=8.0,
    tof_sigma=(1.5e-3, 2.5e-4), dropout_rate=0.001, dark_luminance=0.1, dark_dropout=0.6, edge_jump=0.04, edge_band=2,
    edge_dropout=0.1, flying_rate=0.05, shadow=False, shiny_dropout=0.35, vignette=(0.95, 0.12),
)
REALSENSE_D435_REALISTIC = SensorProfile(
    name="realsense-d435", intrinsics=REALSENSE_D435, kind="stereo", min_range=0.3, max_range=6.0,
    baseline=0.050, disparity_focal=425.0, disparity_sigma=0.08, disparity_step=1.0 / 32.0,
    dark_dropout=0.5, edge_dropout=0.35, flying_rate=0.1, dropout_rate=0.005,
)
PROFILES: dict[str, SensorProfile] = {
    "realistic": KINECT_V1_REALISTIC,
    "kinect-v1": KINECT_V1_REALISTIC,
    "kinect-v2": KINECT_V2_REALISTIC,
    "realsense-d435": REALSENSE_D435_REALISTIC,
}


def sensor_profile(sensor: str | SensorProfile | None) -> SensorProfile | None:
    """``None`` (the default frame), a profile, or a profile's name (:data:`PROFILES`; ``"realistic"`` is
    the Kinect v1's)."""
    if sensor is None or isinstance(sensor, SensorProfile):
        return sensor
    if sensor not in PROFILES:
        raise ValueError(f"unknown sensor {sensor!r}; expected one of {', '.join(PROFILES)}")
    return PROFILES[sensor]


def profile_rays(intrinsics: CameraIntrinsics) -> np.ndarray:
    """(height*width, 3) ray directions with unit z through the pixels of ``intrinsics``."""
    v, u = np.mgrid[0:intrinsics.height, 0:intrinsics.width]
    return np.stack([(u.ravel() - intrinsics.cx) / intrinsics.fx, (v.ravel() - intrinsics.cy) / intrinsics.fy,
                     np.ones(u.size)], axis=1)


def _shifted(image: np.ndarray, dy: int, dx: int) -> np.ndarray:
    """``image`` moved so that out[v, u] = image[v + dy, u + dx], the border repeated."""
    h, w = image.shape
    rows = np.clip(np.arange(h) + dy, 0, h - 1)
    columns = np.clip(np.arange(w) + dx, 0, w - 1)
    return image[rows[:, None], columns[None, :]]


def _smooth_field(rng: np.random.Generator, shape: tuple[int, int], size: int) -> np.ndarray:
    """Uniform noise on a grid ``size`` px apart, interpolated bilinearly to ``shape``."""
    h, w = shape
    coarse = rng.random((h // size + 2, w // size + 2))
    y, x = np.arange(h) / size, np.arange(w) / size
    y0, x0 = y.astype(int), x.astype(int)
    fy, fx = (y - y0)[:, None], (x - x0)[None, :]
    field = (coarse[y0][:, x0] * (1 - fy) * (1 - fx) + coarse[y0 + 1][:, x0] * fy * (1 - fx)
             + coarse[y0][:, x0 + 1] * (1 - fy) * fx + coarse[y0 + 1][:, x0 + 1] * fy * fx)
    return field


@functools.cache
def _field_quantiles(shape: tuple[int, int], size: int) -> np.ndarray:
    """The distribution of :func:`_smooth_field` (the same for every draw): its 0, 0.5, ..., 100th
    percentiles, from one field drawn with a fixed seed."""
    return np.percentile(_smooth_field(np.random.default_rng(0x0B10B), shape, size), np.linspace(0, 100, 201))


def _blobs(rng: np.random.Generator, shape: tuple[int, int], size: int) -> np.ndarray:
    """A smooth random field, uniform on [0, 1] pixel for pixel (through its distribution's quantiles),
    varying over ``size`` px: ``field < p`` marks a share p of the image in blobs."""
    return np.interp(_smooth_field(rng, shape, size), _field_quantiles(shape, size), np.linspace(0.0, 1.0, 201))


def realistic_depth(
    depth: np.ndarray,
    cos_incidence: np.ndarray,
    luminance: np.ndarray,
    shiny: np.ndarray,
    rng: np.random.Generator,
    profile: SensorProfile,
) -> np.ndarray:
    """Measured depth (NaN where missing) from true depth (inf where no surface), per pixel of
    ``profile.intrinsics`` (row-major): each pixel's incidence cosine, surface albedo luminance and shiny
    flag.  Draws, in this order: flying-pixel choice and blend, depth noise, random dropout, grazing,
    edge dropout, dark blobs, shiny blobs, vignette blobs (time of flight only)."""
    shape = (profile.intrinsics.height, profile.intrinsics.width)
    true = np.where(np.isfinite(depth), depth, np.inf).reshape(shape)
    capped = np.minimum(true, 50.0)
    nearest, farthest = capped.copy(), capped.copy()
    for step in range(1, profile.edge_band + 1):
        for dy, dx in ((0, step), (0, -step), (step, 0), (-step, 0)):
            neighbour = _shifted(capped, dy, dx)
            nearest, farthest = np.minimum(nearest, neighbour), np.maximum(farthest, neighbour)
    jump = profile.edge_jump * capped
    background_side = capped - nearest > jump
    edge = ((farthest - capped > jump) | background_side) & np.isfinite(true)
    fly_draw, blend = rng.random(shape), rng.uniform(0.1, 0.9, shape)
    flying = edge & (fly_draw < profile.flying_rate)
    other = np.where(background_side, nearest, farthest)
    z = np.where(flying, capped + blend * (other - capped), true)

    if profile.kind == "time-of-flight":
        sigma = profile.tof_sigma[0] + profile.tof_sigma[1] * np.minimum(z, 50.0) ** 2
        measured = z + rng.normal(0.0, 1.0, shape) * sigma
    else:
        focal_baseline = profile.disparity_focal * profile.baseline
        disparity = focal_baseline / z + rng.normal(0.0, profile.disparity_sigma, shape)
        disparity = np.round(disparity / profile.disparity_step) * profile.disparity_step
        with np.errstate(divide="ignore", invalid="ignore"):
            measured = focal_baseline / disparity
    with np.errstate(invalid="ignore"):
        measured = np.round(measured / profile.depth_unit) * profile.depth_unit

    cos = np.clip(cos_incidence.reshape(shape), 0.0, 1.0)
    incidence = np.degrees(np.arccos(cos))
    start, end = profile.grazing_deg
    grazing = np.clip((incidence - start) / (end - start), 0.0, 1.0)
    missing = (
        ~np.isfinite(measured) | (measured < profile.min_range) | (measured > profile.max_range)
        | (rng.random(shape) < np.maximum(grazing, profile.dropout_rate))
    )
    missing |= edge & ~flying & (rng.random(shape) < profile.edge_dropout)
    if profile.shadow:
        # Background the emitter (baseline to the right) cannot see: a nearer pixel s columns to the right
        # whose disparity, in this image's pixels, exceeds this pixel's by at least s.
        disparity_px = profile.intrinsics.fx * profile.baseline / capped
        widest = int(np.ceil(np.nanmax(disparity_px) - np.nanmin(disparity_px)))
        shadowed = np.zeros(shape, dtype=bool)
        for s in range(1, min(widest, shape[1]) + 1):
            shadowed[:, :-s] |= disparity_px[:, s:] - disparity_px[:, :-s] >= s
        missing |= shadowed
    lum = luminance.reshape(shape)
    darkness = np.clip((profile.dark_luminance - lum) / profile.dark_luminance, 0.0, 1.0)
    range_factor = np.clip(0.5 + capped / 4.0, 0.5, 1.5)
    missing |= _blobs(rng, shape, profile.blob_px) < profile.dark_dropout * darkness * range_factor
    shiny_image = shiny.reshape(shape)
    shiny_p = profile.shiny_dropout * (0.4 + 0.6 * (1.0 - cos))
    missing |= shiny_image & ((_blobs(rng, shape, profile.blob_px) < shiny_p) | (cos > 0.985))
    cut, per_metre = profile.vignette
    if cut > 0:
        v, u = np.mgrid[0:shape[0], 0:shape[1]]
        cx, cy = profile.intrinsics.cx, profile.intrinsics.cy
        radius = np.hypot((u - cx) / max(cx, 1.0), (v - cy) / max(cy, 1.0)) / np.sqrt(2.0)
        ragged = 0.04 * (2.0 * _blobs(rng, shape, profile.blob_px) - 1.0)
        missing |= radius * (1.0 + per_metre * (capped - 1.5)) > cut + ragged
    top, bottom, left, right = profile.border
    missing[:top], missing[shape[0] - bottom:] = True, True
    missing[:, :left], missing[:, shape[1] - right:] = True, True
    return np.where(missing, np.nan, measured).ravel()


def depth_statistics(depth: np.ndarray, *, jump: float = 0.1, band: tuple[float, float] = (3.0, 4.0)) -> dict:
    """Simple statistics of a depth image (metres, NaN or 0 where missing), to compare synthetic frames
    with real ones: the share of missing pixels; the share of *floating* pixels (valid, with a valid
    neighbour more than ``jump`` m nearer on one side and one more than ``jump`` m farther on the other,
    along a row or a column: between a foreground and a background), also per *edge* pixel (valid, with a
    valid neighbour more than ``jump`` m away); and, over the pixels whose depth
    is in ``band``, the median spacing of the distinct depth values (the quantisation step there) and
    the number of distinct values."""
    image = np.where(np.asarray(depth, dtype=float) > 0, depth, np.nan)
    valid = np.isfinite(image)
    floating = np.zeros(image.shape, dtype=bool)
    edge = np.zeros(image.shape, dtype=bool)
    for dy, dx in ((0, 1), (1, 0)):
        before, after = _shifted(image, -dy, -dx), _shifted(image, dy, dx)
        with np.errstate(invalid="ignore"):
            floating |= ((before < image - jump) & (after > image + jump)) | (
                (before > image + jump) & (after < image - jump))
            edge |= (np.abs(before - image) > jump) | (np.abs(after - image) > jump)
    in_band = image[valid & (image >= band[0]) & (image <= band[1])]
    levels = np.unique(np.round(in_band, 5))
    return {
        "missing": round(float(1.0 - valid.mean()), 4),
        "floating": round(float(floating.sum() / max(int(valid.sum()), 1)), 5),
        "floating_per_edge": round(float(floating.sum() / max(int(edge.sum()), 1)), 4),
        "band_levels": int(levels.size),
        "band_step_m": round(float(np.median(np.diff(levels))), 5) if levels.size > 1 else None,
    }
