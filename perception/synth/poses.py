"""Poses in the observer floor frame: an object's yaw and placement, and the camera's height, pitch and roll."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

DEFAULT_CAMERA: dict[str, float] = {"height": 1.0, "pitch_deg": 15.0, "roll_deg": 0.0}


def facing_from_yaw(yaw_deg: float) -> np.ndarray:
    """Unit front direction in the floor frame: yaw 0 faces the observer (−z), +90 faces +x."""
    yaw = math.radians(yaw_deg)
    return np.array([math.sin(yaw), 0.0, -math.cos(yaw)])


def yaw_from_facing(facing: Sequence[float]) -> float:
    """Inverse of :func:`facing_from_yaw`, in degrees in (−180, 180]."""
    return math.degrees(math.atan2(facing[0], -facing[2]))


def object_to_floor(x: float, z: float, yaw_deg: float, camera_height: float) -> np.ndarray:
    """4×4 transform of an object's local frame (y up, front +z) into the observer floor frame."""
    up = np.array([0.0, -1.0, 0.0])
    front = facing_from_yaw(yaw_deg)
    transform = np.eye(4)
    transform[:3, :3] = np.stack([np.cross(up, front), up, front], axis=1)
    transform[:3, 3] = (x, camera_height, z)
    return transform


def camera_to_floor_rotation(pitch_deg: float, roll_deg: float) -> np.ndarray:
    """3×3 rotation taking camera coordinates to the observer floor frame (columns: camera axes)."""
    pitch, roll = math.radians(pitch_deg), math.radians(roll_deg)
    x_axis = np.array([1.0, 0.0, 0.0])
    y_axis = np.array([0.0, math.cos(pitch), -math.sin(pitch)])
    z_axis = np.array([0.0, math.sin(pitch), math.cos(pitch)])
    x_rolled = math.cos(roll) * x_axis + math.sin(roll) * y_axis
    y_rolled = -math.sin(roll) * x_axis + math.cos(roll) * y_axis
    return np.stack([x_rolled, y_rolled, z_axis], axis=1)


@dataclass(frozen=True)
class Camera:
    """The synthetic camera's pose: height above the floor (metres), pitch (down) and roll (degrees)."""

    height: float = 1.0
    pitch_deg: float = 15.0
    roll_deg: float = 0.0

    @classmethod
    def from_layout(cls, camera: Mapping[str, float] | None) -> Camera:
        merged = {**DEFAULT_CAMERA, **(camera or {})}
        return cls(float(merged["height"]), float(merged["pitch_deg"]), float(merged["roll_deg"]))

    @property
    def camera_to_floor(self) -> np.ndarray:
        transform = np.eye(4)
        transform[:3, :3] = camera_to_floor_rotation(self.pitch_deg, self.roll_deg)
        return transform
