"""The depth camera's pinhole intrinsics, and the paper's camera: the Kinect v1 (stated here once); the
synthesiser's other sensors (:mod:`perception.synth.sensor`): the Kinect v2 and the RealSense D435.

The cloud reader back-projects depth images with them, the synthesiser casts its rays through them, the live
pipeline knows from them where the top of the image is, and the server's camera view projects with them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["KINECT_V1", "KINECT_V2", "REALSENSE_D435", "CameraIntrinsics"]


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics of a depth camera; ``depth_scale`` is depth units per metre when known."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    depth_scale: float | None = None

    @property
    def top_of_view_deg(self) -> float:
        """Elevation of the image's top row (v = 0) above the optical axis, in degrees."""
        return math.degrees(math.atan2(self.cy, self.fy))


# Open3D's PrimeSense default, used by the paper's Kinect v1.
KINECT_V1 = CameraIntrinsics(width=640, height=480, fx=525.0, fy=525.0, cx=319.5, cy=239.5)

# Kinect v2 (time of flight) depth camera: 512×424, 70.6° × 60° field of view; the generic values (individual
# devices differ by a few pixels), as in the reference captures' ESANet frame.  Depth in millimetres.
KINECT_V2 = CameraIntrinsics(width=512, height=424, fx=365.5, fy=365.5, cx=255.5, cy=211.5, depth_scale=1000.0)

# Intel RealSense D435 depth aligned to its colour camera at 640×480 (about 55° × 43°), as its
# data sets store it; the native depth imagers (848×480, 87° wide) have fx ≈ 425.  Depth in millimetres.
REALSENSE_D435 = CameraIntrinsics(width=640, height=480, fx=615.0, fy=615.0, cx=319.5, cy=239.5, depth_scale=1000.0)
