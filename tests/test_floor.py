"""Floor extraction, wall removal and the observer floor frame (perception/floor.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from qsn3d.perception import synth
from qsn3d.perception.floor import (
    EmptyCloudError,
    NoFloorError,
    RansacSettings,
    find_floor,
    find_walls,
    floor_frame_transform,
    ransac_plane,
    to_frame,
)
from qsn3d.perception.pipeline import drop_invalid, voxel_downsample


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    return math.degrees(math.acos(np.clip(abs(np.dot(a, b)) / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)))


def _frame(layout: dict, seed: int = 0) -> tuple[np.ndarray, synth.RenderedScene]:
    rendered = synth.render_scene(layout, seed)
    return voxel_downsample(drop_invalid(rendered.points), 0.01), rendered


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    height=st.floats(0.6, 1.6),
    pitch=st.floats(0.0, 40.0),
    roll=st.floats(-15.0, 15.0),
    with_stool=st.booleans(),
)
def test_floor_frame_levels_any_camera(height: float, pitch: float, roll: float, with_stool: bool) -> None:
    camera = {"height": height, "pitch_deg": pitch, "roll_deg": roll}
    objects = [{"category": "stool", "x": 0.0, "z": 2.0, "seed": 1}] if with_stool else []
    points, rendered = _frame({"camera": camera, "objects": objects})
    floor = find_floor(points)
    assert floor.camera_height == pytest.approx(height, abs=0.02)
    truth = rendered.camera_to_floor[:3, :3]
    estimate = floor.camera_to_floor[:3, :3]
    assert _angle_deg(estimate[1], truth[1]) < 1.0  # y: the floor normal, down
    assert _angle_deg(estimate[2], truth[2]) < 1.0  # z: the optical axis along the floor
    floor_points = to_frame(floor.camera_to_floor, points[floor.mask])
    assert np.median(floor_points[:, 1]) == pytest.approx(height, abs=0.02)  # the floor is y = height
    assert np.allclose(estimate @ estimate.T, np.eye(3), atol=1e-9) and np.linalg.det(estimate) == pytest.approx(1)


@pytest.mark.parametrize(("pitch", "roll"), [(45.0, 20.0), (45.0, -20.0), (0.0, 20.0)])
def test_floor_at_the_limits_of_the_prior(pitch: float, roll: float) -> None:
    points, _ = _frame({"camera": {"height": 1.2, "pitch_deg": pitch, "roll_deg": roll}, "walls": True})
    assert find_floor(points).camera_height == pytest.approx(1.2, abs=0.02)


def test_floor_mask_takes_the_floor_and_spares_the_objects() -> None:
    rendered = synth.render_scene(
        {"camera": {"height": 1.0, "pitch_deg": 20}, "objects": [{"category": "wooden-chair", "x": 0, "z": 2}]}, 0
    )
    floor = find_floor(rendered.points)  # NaN rows are allowed and are never floor
    assert floor.mask.shape == (len(rendered.points),)
    on_floor = rendered.labels == synth.LABEL_FLOOR
    assert floor.mask[on_floor].mean() > 0.97
    assert floor.mask[rendered.labels == 0].mean() < 0.05  # only the feet of the legs
    assert not floor.mask[~np.isfinite(rendered.points).all(axis=1)].any()


def test_table_top_is_not_the_floor() -> None:
    # A big table top seen from close above is a large horizontal plane, but it has the floor below it.
    layout = {"camera": {"height": 1.3, "pitch_deg": 40}, "objects": [{"category": "white-table", "x": 0, "z": 1.3}]}
    points, _ = _frame(layout)
    assert find_floor(points).camera_height == pytest.approx(1.3, abs=0.02)


def test_walls_are_removed_and_furniture_is_not() -> None:
    layout = {
        "camera": {"height": 1.0, "pitch_deg": 10},
        "walls": True,  # back wall at z = 4.2, left wall at x = -2.2
        "objects": [
            {"category": "armChair", "x": -0.9, "z": 2.6, "yaw_deg": 30, "seed": 1},
            {"category": "white-chair", "x": 0.6, "z": 3.7, "yaw_deg": 0, "seed": 2},  # near the back wall
        ],
    }
    rendered = synth.render_scene(layout, 0)
    finite = np.isfinite(rendered.points).all(axis=1)
    points, labels = rendered.points[finite], rendered.labels[finite]
    floor = find_floor(points)
    above = ~floor.mask
    walls = find_walls(to_frame(floor.camera_to_floor, points[above]), floor.camera_height)
    assert len(walls.planes) == 2
    back, left = sorted(walls.planes, key=lambda plane: abs(plane[0]))
    assert _angle_deg(back[:3], [0, 0, 1]) < 2 and _angle_deg(left[:3], [1, 0, 0]) < 2
    # Each plane passes through its wall where the wall is seen (the left one only beyond z = 3.6 m).
    assert abs(back @ [0.0, 0.5, 4.2, 1.0]) < 0.03
    assert max(abs(left @ [-2.2, 0.5, z, 1.0]) for z in (3.7, 4.2)) < 0.03
    removed = np.zeros(len(points), dtype=bool)
    removed[np.flatnonzero(above)[walls.mask]] = True
    assert removed[labels == synth.LABEL_WALL].mean() > 0.97
    for index in range(2):
        assert removed[labels == index].mean() < 0.02


def test_a_row_of_chairs_is_not_a_wall() -> None:
    objects = [{"category": "white-chair", "x": x, "z": 2.5, "yaw_deg": 0, "seed": 7} for x in (-1.2, -0.4, 0.4, 1.2)]
    points, _ = _frame({"camera": {"height": 1.0, "pitch_deg": 15}, "objects": objects})
    floor = find_floor(points)
    walls = find_walls(to_frame(floor.camera_to_floor, points[~floor.mask]), floor.camera_height)
    assert walls.planes == [] and not walls.mask.any()


def test_empty_and_all_nan_clouds_are_refused() -> None:
    with pytest.raises(EmptyCloudError, match="no finite points"):
        find_floor(np.zeros((0, 3)))
    with pytest.raises(EmptyCloudError):
        find_floor(np.full((480 * 640, 3), np.nan))
    assert issubclass(EmptyCloudError, ValueError) and issubclass(NoFloorError, ValueError)
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        find_floor(np.zeros((10, 2)))


def test_clouds_without_a_floor_are_refused() -> None:
    rng = np.random.default_rng(0)
    wall = np.column_stack([rng.uniform(-2, 2, 5000), rng.uniform(-1, 1, 5000), np.full(5000, 3.0)])
    with pytest.raises(NoFloorError, match="no floor found"):
        find_floor(wall)  # a wall facing the camera: vertical, outside the floor prior
    with pytest.raises(NoFloorError):
        find_floor(rng.normal(size=(5000, 3)) + [0, 0, 3])  # a blob of noise
    view = synth.render_training_views("officeChair", 1, seed=3)[0]
    with pytest.raises(NoFloorError):
        find_floor(view.points)  # a segmented chair: its seat has legs below it and is too small


def test_ransac_is_seeded_and_honours_constraints() -> None:
    rng = np.random.default_rng(1)
    plane_points = np.column_stack([rng.uniform(-1, 1, 3000), np.full(3000, 0.8), rng.uniform(1, 4, 3000)])
    plane_points += rng.normal(0, 0.003, plane_points.shape)
    clutter = rng.uniform([-1, -1, 1], [1, 0.7, 4], (2000, 3))
    points = np.vstack([plane_points, clutter])
    tight = RansacSettings(threshold=0.01)
    first = ransac_plane(points, np.random.default_rng(7), tight)
    second = ransac_plane(points, np.random.default_rng(7), tight)
    assert first is not None and second is not None
    assert np.array_equal(first.plane, second.plane) and np.array_equal(first.inliers, second.inliers)
    assert np.allclose(first.plane, [0, -1, 0, 0.8], atol=0.01)  # oriented with the camera on the + side
    assert first.inliers[:3000].mean() > 0.95 and first.inliers[3000:].mean() < 0.05
    up = np.array([0.0, -1.0, 0.0])
    vertical = ransac_plane(points, np.random.default_rng(7), tight, constraint="perpendicular", axis=up)
    assert vertical is not None and abs(vertical.plane[1]) < 1e-9
    flat = ransac_plane(points, np.random.default_rng(7), tight, constraint="parallel", axis=up)
    assert flat is not None and np.allclose(flat.plane, [0, -1, 0, 0.8], atol=0.01)
    leaning = ransac_plane(
        points, np.random.default_rng(7), tight, constraint="across", axis=up, max_angle_deg=20
    )
    assert leaning is not None and abs(leaning.plane[1]) <= math.sin(math.radians(20)) + 1e-9
    with pytest.raises(ValueError, match="needs an axis"):
        ransac_plane(points, np.random.default_rng(0), constraint="cone")


def test_floor_frame_transform_conventions() -> None:
    # A camera pitched 30° down, 1.2 m above the floor: the floor normal (up) in camera coordinates.
    pitch = math.radians(30)
    up = np.array([0.0, -math.cos(pitch), -math.sin(pitch)])
    transform = floor_frame_transform(np.append(up, 1.2))
    assert np.allclose(transform[:3, :3], synth.camera_to_floor_rotation(30, 0), atol=1e-12)
    assert np.allclose(transform[:3, 3], 0.0)  # the origin stays at the camera
    point_on_floor = -1.2 * up
    assert to_frame(transform, point_on_floor[None])[0] == pytest.approx([0.0, 1.2, 0.0])


# (x, y, z) → (x, z, −y): the optical frame (y down, z forward) turned into a z-up frame such as SUN RGB-D's.
_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


@pytest.mark.parametrize(
    "layout",
    [
        {"camera": {"height": 1.1, "pitch_deg": 15}, "objects": [{"category": "wooden-chair", "x": 0, "z": 2}]},
        {
            "camera": {"height": 0.8, "pitch_deg": 20, "roll_deg": 5},
            "walls": True,
            "objects": [{"category": "white-table", "x": 0.3, "z": 2.2}],
        },
        {"camera": {"height": 1.4, "pitch_deg": 0}, "walls": True},
    ],
)
def test_floor_of_a_z_up_cloud(layout: dict) -> None:
    # The optical-frame search finds no floor (the floor normal is far from −y); the fallback over planes
    # of any orientation does, at the camera height, and levels the frame with forward along the view.
    points, _ = synth.render_layout(layout, 0)
    rendered = synth.render_scene(layout, 0)
    points = voxel_downsample(drop_invalid(points), 0.01) @ _Z_UP.T
    floor = find_floor(points)
    assert floor.camera_height == pytest.approx(layout["camera"]["height"], abs=0.02)
    truth = rendered.camera_to_floor[:3, :3] @ _Z_UP.T  # camera_to_floor of the z-up cloud
    estimate = floor.camera_to_floor[:3, :3]
    assert _angle_deg(estimate[1], truth[1]) < 1.0  # y: the floor normal, down
    assert _angle_deg(estimate[2], truth[2]) < 5.0  # z: the mean viewing direction, near the optical axis
    assert np.allclose(estimate @ estimate.T, np.eye(3), atol=1e-9) and np.linalg.det(estimate) == pytest.approx(1)
    floor_points = to_frame(floor.camera_to_floor, points[floor.mask])
    assert np.median(floor_points[:, 1]) == pytest.approx(layout["camera"]["height"], abs=0.02)
