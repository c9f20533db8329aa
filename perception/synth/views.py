"""Training views (paper, Fig. 4): single objects from many viewpoints, cropped like a segmented cluster."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from qsn3d.perception.pipeline import voxel_grid
from qsn3d.perception.synth.furniture import ALL_CATEGORIES, FURNITURE
from qsn3d.perception.synth.poses import Camera
from qsn3d.perception.synth.scene import render_scene
from qsn3d.perception.synth.sensor import SensorProfile, sensor_profile


@dataclass(frozen=True)
class TrainingView:
    points: np.ndarray  # (M, 3) camera coordinates of the object's visible points
    truth: dict[str, Any]  # scene-format ground truth in the observer floor frame
    camera: Camera
    distance: float  # horizontal distance from the camera to the object, metres
    azimuth_deg: float  # bearing of the object from the optical axis, positive to the right
    colours: np.ndarray | None = None  # (M, 3) uint8 RGB of those points


def random_view(
    category: str,
    rng: np.random.Generator,
    *,
    height: tuple[float, float] = (0.6, 1.6),
    pitch_deg: tuple[float, float] = (0.0, 40.0),
    roll_deg: tuple[float, float] = (-10.0, 10.0),
    distance: tuple[float, float] = (1.0, 4.0),
    azimuth_deg: tuple[float, float] = (-22.0, 22.0),
    variety: bool = False,
) -> tuple[dict[str, Any], float, float]:
    """``(layout, distance, azimuth)``: one object of ``category`` at a random horizontal distance and
    bearing (degrees, positive to the right) from a random camera, with a random yaw and instance (with
    ``variety``, the instance may be one of its model's variants: :func:`.furniture.furniture_mesh`)."""
    camera = {
        "height": float(rng.uniform(*height)),
        "pitch_deg": float(rng.uniform(*pitch_deg)),
        "roll_deg": float(rng.uniform(*roll_deg)),
    }
    along = float(rng.uniform(*distance))
    bearing = float(rng.uniform(*azimuth_deg))
    item = {
        "category": category,
        "x": along * math.sin(math.radians(bearing)),
        "z": along * math.cos(math.radians(bearing)),
        "yaw_deg": float(rng.uniform(-180.0, 180.0)),
        "seed": int(rng.integers(2**31)),
    }
    if variety:
        item["variety"] = True
    return {"camera": camera, "objects": [item]}, along, bearing


def render_training_views(
    category: str,
    n: int,
    seed: int,
    *,
    voxel: float | None = 0.01,
    floor_margin: float = 0.02,
    min_points: int = 150,
    variety: bool = False,
    sensor: str | SensorProfile | None = None,
) -> list[TrainingView]:
    """``n`` single-object views of ``category``: each a different instance (dimensions drawn anew),
    yaw, distance (1–4 m), bearing, camera height (0.6–1.6 m), pitch (0–40°) and roll (±10°).

    Each view keeps only the object's own returns more than ``floor_margin`` above the floor and is
    voxel-downsampled like the live pipeline, so it looks like a segmented cluster.  With ``variety``, the
    instances are drawn from the model's variants too (training).

    ``sensor`` (opt in: ``"realistic"``, ``"kinect-v1"``, ``"kinect-v2"``, ``"realsense-d435"`` or a
    :class:`.sensor.SensorProfile`) renders each view through that sensor (:func:`.scene.render_scene`: missing
    depth on dark, shiny and edge pixels, flying pixels, quantisation, clutter that may hide part of the
    object) from a hand-held camera: height, pitch and roll drawn from the profile's ranges (0.8-1.8 m,
    0-35° down, ±8°) instead of the defaults.  The same draws in the same order: a view's seed gives the same
    layout with or without a profile, only its camera's ranges differ.
    """
    if category not in FURNITURE:
        raise ValueError(f"unknown category {category!r}; expected one of {', '.join(ALL_CATEGORIES)}")
    profile = sensor_profile(sensor)
    poses = {} if profile is None else {"height": profile.camera_height, "pitch_deg": profile.camera_pitch_deg,
                                        "roll_deg": profile.camera_roll_deg}
    rng = np.random.default_rng(seed)
    views: list[TrainingView] = []
    attempts = 0
    while len(views) < n:
        attempts += 1
        if attempts > 20 * n + 20:
            raise RuntimeError(f"could not render {n} visible views of {category}")
        layout, distance, azimuth = random_view(category, rng, variety=variety, **poses)
        camera = Camera.from_layout(layout["camera"])
        rendered = render_scene(layout, int(rng.integers(2**31)), sensor=profile)
        points = rendered.points[rendered.labels == 0]
        colours = rendered.colours[rendered.labels == 0]
        heights = camera.height - points @ camera.camera_to_floor[1, :3]
        points, colours = points[heights > floor_margin], colours[heights > floor_margin]
        if voxel:
            points, _, one = voxel_grid(points, voxel)
            colours = colours[one]
        if len(points) < min_points:
            continue
        views.append(TrainingView(points, rendered.objects[0], camera, distance, azimuth, colours))
    return views
