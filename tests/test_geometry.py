"""Centre, size and orientation of clusters (perception/geometry.py, paper Section 4.3).

Clusters here are cut from rendered single-object views by the renderer's own pixel labels, so the
figures measure geometry alone, not segmentation (tests/test_pipeline.py runs the whole chain).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from qsn3d.perception import synth
from qsn3d.perception.floor import to_frame
from qsn3d.perception.geometry import ObjectGeometry, footprint_rectangle, object_geometry
from qsn3d.perception.pipeline import voxel_downsample

CHAIRS = ("armChair", "officeChair", "wooden-chair", "white-chair")
NOT_ORIENTED = ("stool", "rubbishBin", "white-table")
VIEWS_PER_CHAIR = 12
VIEWS_PER_OTHER = 8


@dataclass(frozen=True)
class View:
    truth: dict
    plane: ObjectGeometry  # background_facing="plane"
    paper: ObjectGeometry  # background_facing="paper"


def sector(yaw_deg: float) -> int:
    """The 45° facing sector of kb/model.pl (0 = front, towards the observer)."""
    return round(yaw_deg / 45.0) % 8


def _views(category: str, count: int, seed: int) -> list[View]:
    """Random, fully visible single-object views: camera 0.6–1.6 m high, pitch 0–40°, roll ±15°,
    object 1.2–3.5 m away anywhere across the image, any yaw."""
    rng = np.random.default_rng(seed)
    views = []
    while len(views) < count:
        layout, _, _ = synth.random_view(category, rng, roll_deg=(-15, 15), distance=(1.2, 3.5), azimuth_deg=(-20, 20))
        camera = synth.Camera.from_layout(layout["camera"])
        if not synth.in_view(synth.layout_truth(layout)[0], camera):
            continue
        rendered = synth.render_scene(layout, int(rng.integers(2**31)))
        points = voxel_downsample(to_frame(camera.camera_to_floor, rendered.points[rendered.labels == 0]), 0.01)
        points = points[camera.height - points[:, 1] > 0.02]  # what floor removal leaves
        views.append(
            View(
                rendered.objects[0],
                object_geometry(points, camera.height, background_facing="plane"),
                object_geometry(points, camera.height, background_facing="paper"),
            )
        )
    return views


@pytest.fixture(scope="module")
def chair_views() -> list[View]:
    return [view for index, category in enumerate(CHAIRS) for view in _views(category, VIEWS_PER_CHAIR, 100 + index)]


@pytest.fixture(scope="module")
def other_views() -> list[View]:
    return [
        view for index, category in enumerate(NOT_ORIENTED) for view in _views(category, VIEWS_PER_OTHER, 200 + index)
    ]


def _yaw_error(perceived: np.ndarray, truth: list[float]) -> float:
    difference = synth.yaw_from_facing(perceived) - synth.yaw_from_facing(truth)
    return abs((difference + 180.0) % 360.0 - 180.0)


def test_chairs_face_the_right_sector(chair_views: list[View]) -> None:
    right = [
        view.plane.facing is not None
        and sector(synth.yaw_from_facing(view.plane.facing)) == sector(synth.yaw_from_facing(view.truth["facing"]))
        for view in chair_views
    ]
    assert np.mean(right) >= 0.9, f"{sum(right)}/{len(right)} chairs in the right facing sector"


def test_oriented_chairs_face_within_a_few_degrees(chair_views: list[View]) -> None:
    errors = [
        _yaw_error(view.plane.facing, view.truth["facing"]) for view in chair_views if view.plane.facing is not None
    ]
    assert np.median(errors) < 3.0 and np.percentile(errors, 80) < 10.0


def test_paper_rule_for_chairs_seen_from_behind(chair_views: list[View]) -> None:
    """Paper mode: a back without a seat means "oriented towards the background" (facing +z), and
    that happens for chairs that do face away from the observer."""
    background = [view for view in chair_views if view.paper.orientation == "towards_background"]
    assert all(np.array_equal(view.paper.facing, [0.0, 0.0, 1.0]) for view in background)
    away = [view.truth["facing"][2] > 0 for view in background]
    assert np.mean(away) >= 0.9 if away else True
    oriented = [view for view in chair_views if view.paper.orientation == "oriented"]
    assert len(oriented) >= 0.6 * len(chair_views)
    for view in oriented:  # the two modes differ only for a back without a seat
        assert np.array_equal(view.paper.facing, view.plane.facing)


def test_stools_bins_and_tables_are_not_oriented(other_views: list[View]) -> None:
    oriented = [view.truth["category"] for view in other_views if view.plane.facing is not None]
    assert len(oriented) <= 0.1 * len(other_views), oriented
    assert all(view.plane.orientation == "not_oriented" for view in other_views if view.plane.facing is None)


def test_centre_and_size_match_ground_truth(chair_views: list[View], other_views: list[View]) -> None:
    errors, height_errors = [], []
    for view in chair_views + other_views:
        centre, truth = view.plane.centre, np.asarray(view.truth["centre"])
        errors.append(np.linalg.norm(centre[[0, 2]] - truth[[0, 2]]))
        height_errors.append(abs(view.plane.size[1] - view.truth["size"][1]))
        assert centre[1] == pytest.approx(truth[1], abs=0.05)  # half the height above the floor
    assert np.median(errors) < 0.05 and np.percentile(errors, 90) < 0.15
    assert np.median(height_errors) < 0.02 and max(height_errors) < 0.08
    for view in chair_views:  # width across, depth along the front, for what was seen
        if view.plane.orientation == "oriented":
            width, _, depth = view.plane.size
            assert width <= view.truth["size"][0] + 0.08 and depth <= view.truth["size"][2] + 0.08


def test_centroid_is_the_mean_of_the_points() -> None:
    rng = np.random.default_rng(0)
    points = rng.uniform([-0.2, 0.5, 1.8], [0.2, 1.0, 2.2], (500, 3))
    geometry = object_geometry(points, camera_height=1.0)
    assert np.allclose(geometry.centroid, points.mean(axis=0))
    assert geometry.facing is None and geometry.orientation == "not_oriented"


def test_footprint_rectangle_of_a_turned_rectangle() -> None:
    rng = np.random.default_rng(1)
    local = rng.uniform([-0.3, -0.1], [0.3, 0.1], (2000, 2))  # 0.6 × 0.2
    angle = math.radians(30)
    rotation = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    axes, extents, centre = footprint_rectangle(local @ rotation.T + [1.0, 2.0])
    assert extents == pytest.approx([0.6, 0.2], abs=0.02)
    assert abs(axes[0] @ rotation[:, 0]) == pytest.approx(1.0, abs=1e-3)  # the side closer to x first
    assert centre == pytest.approx([1.0, 2.0], abs=0.01)
    assert np.allclose(footprint_rectangle(np.zeros((2, 2)))[1], 0.0)


def test_geometry_is_deterministic() -> None:
    layout = {"camera": {"height": 1.1, "pitch_deg": 20}, "objects": [{"category": "officeChair", "x": 0, "z": 2}]}
    rendered = synth.render_scene(layout, 3)
    camera = synth.Camera.from_layout(layout["camera"])
    points = to_frame(camera.camera_to_floor, rendered.points[rendered.labels == 0])
    first, second = object_geometry(points, 1.1, seed=4), object_geometry(points, 1.1, seed=4)
    assert np.array_equal(first.centre, second.centre) and np.array_equal(first.facing, second.facing)


def test_empty_cluster_is_refused() -> None:
    with pytest.raises(ValueError, match="empty cluster"):
        object_geometry(np.zeros((0, 3)), 1.0)
