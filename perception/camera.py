"""The depth camera's pinhole intrinsics, and the paper's camera: the Kinect v1 (stated here once).

The cloud reader back-projects depth images with them, the synthesiser casts its rays through them, the live
pipeline knows from them where the top of the image is, and the server's camera view projects with them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["KINECT_V1", "CameraIntrinsics"]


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
