"""The depth sensor (Kinect v1): its image, the ray through each pixel, and its depth noise.

640×480 with the intrinsics of :data:`qsn3d.perception.camera.KINECT_V1` (fx = fy = 525, cx = 319.5,
cy = 239.5).  Depth noise is Gaussian in disparity with an axial standard deviation of 1.425e-3·z² m
(Khoshelham and Elberink, 2012), then quantised to 1/8 pixel of disparity (baseline × focal length =
0.075 m × 580 px, a step of about 2.9e-3·z² m).  Returns are missing (NaN) nearer than 0.5 m, beyond 4.5 m
and at grazing incidence (dropped with a probability rising from 0 at 70° to 1 at 85°), plus 0.5 % random
dropouts.  The colour image is registered to the depth image (one colour per pixel; :mod:`.colour`).
"""

from __future__ import annotations

import numpy as np
from qsn3d.perception.camera import KINECT_V1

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
