"""Live mode without the classifier (perception/pipeline.py): point cloud in, perceived objects out."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from qsn3d.kb.scene_format import validate_object
from qsn3d.perception import synth
from qsn3d.perception.floor import FloorSettings
from qsn3d.perception.pipeline import (
    EmptyCloudError,
    HiddenBase,
    NoFloorError,
    Perception,
    SegmentSettings,
    drop_invalid,
    perceive,
    segment,
    voxel_downsample,
)

from tests.support import needs_reference

REAL = Path(__file__).resolve().parents[2] / "shared" / "reference" / "real"

# The bench scene: four objects of the paper's home scenario and two walls (a room corner).
FOUR_OBJECTS = {
    "camera": {"height": 1.0, "pitch_deg": 15, "roll_deg": 0},
    "walls": True,
    "objects": [
        {"category": "armChair", "x": -0.9, "z": 2.6, "yaw_deg": 30, "seed": 1},
        {"category": "officeChair", "x": 0.5, "z": 3.0, "yaw_deg": -20, "seed": 2},
        {"category": "stool", "x": 0.3, "z": 1.7, "yaw_deg": 0, "seed": 3},
        {"category": "rubbishBin", "x": -0.6, "z": 1.5, "yaw_deg": 0, "seed": 4},
    ],
}


@pytest.fixture(scope="module")
def four_objects() -> tuple[np.ndarray, list[dict]]:
    return synth.render_layout(FOUR_OBJECTS, seed=0)


@pytest.fixture(scope="module")
def perceived(four_objects: tuple[np.ndarray, list[dict]]) -> Perception:
    return perceive(four_objects[0])


def _match(objects: list[dict], truth: list[dict]) -> dict[int, dict]:
    """Each true object's nearest perceived object (by footprint centre)."""
    centres = np.array([item["centre"] for item in objects])[:, [0, 2]]
    return {
        index: objects[int(np.argmin(np.linalg.norm(centres - np.array(true["centre"])[[0, 2]], axis=1)))]
        for index, true in enumerate(truth)
    }


def test_four_objects_two_walls(four_objects: tuple[np.ndarray, list[dict]], perceived: Perception) -> None:
    _, truth = four_objects
    objects = perceived.objects
    assert len(objects) == 4
    assert perceived.segmentation.camera_height == pytest.approx(1.0, abs=0.02)
    assert len(perceived.segmentation.walls.planes) == 2
    matched = _match(objects, truth)
    assert len({id(item) for item in matched.values()}) == 4  # one perceived object per true object
    for index, true in enumerate(truth):
        item = matched[index]
        assert np.linalg.norm(np.subtract(item["centre"], true["centre"])) < 0.15
        assert item["size"][1] == pytest.approx(true["size"][1], abs=0.05)
        if true["facing"] is None:
            assert item["facing"] is None
        else:
            assert item["facing"] is not None
            error = synth.yaw_from_facing(item["facing"]) - synth.yaw_from_facing(true["facing"])
            assert abs((error + 180) % 360 - 180) < 10


def test_perceived_objects_are_in_the_scene_format(perceived: Perception) -> None:
    for index, item in enumerate(perceived.objects):
        assert item["id"] == f"object_{index}"
        assert item["category"] == "unknown" and item["confidence"] == 0.0  # no classifier
        validated = validate_object(item, index)  # the knowledge base's own check
        assert validated["centre"] == item["centre"]
        if item["facing"] is not None:
            assert item["facing"][1] == 0.0 and math.hypot(item["facing"][0], item["facing"][2]) == pytest.approx(1.0)


def test_stage_timings_are_recorded(perceived: Perception) -> None:
    stages = ("finite", "voxel", "floor", "walls", "clusters", "geometry")
    assert all(perceived.segmentation.timings[stage] > 0 for stage in stages)
    assert perceived.segmentation.timings["total"] == pytest.approx(
        sum(perceived.segmentation.timings[stage] for stage in stages)
    )
    assert "classify" in perceived.timings


def test_classifier_plugs_in(four_objects: tuple[np.ndarray, list[dict]]) -> None:
    calls = []

    def classifier(points: np.ndarray, normals: np.ndarray) -> tuple[str, float] | None:
        calls.append((points, normals))
        return ("stool", 0.75) if len(points) < 3500 else None  # "not recognised": the large ones

    result = perceive(four_objects[0], classifier)
    assert len(calls) == 4
    for (points, normals), cluster in zip(calls, result.segmentation.clusters, strict=True):
        assert points.shape == normals.shape and np.array_equal(points, cluster.points_camera)  # camera frame
        finite = np.isfinite(normals).all(axis=1)
        assert finite.mean() > 0.95
        assert np.allclose(np.linalg.norm(normals[finite], axis=1), 1.0)
        assert (np.einsum("ij,ij->i", normals[finite], points[finite]) <= 1e-9).mean() > 0.99  # face the camera
    assert [item["category"] for item in result.objects] == ["stool"] * len(result.objects)
    assert 0 < len(result.objects) < 4  # unrecognised clusters are not processed further (paper, 4.1)
    assert [item["id"] for item in result.objects] == [f"object_{i}" for i in range(len(result.objects))]
    kept = perceive(four_objects[0], classifier, keep_unrecognised=True)
    assert len(kept.objects) == 4 and {"stool", "unknown"} == {item["category"] for item in kept.objects}


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_well_separated_objects_give_one_cluster_each(seed: int) -> None:
    """2–3 random objects, random yaws, at spots 1.2 m or more apart and not hiding each other."""
    rng = np.random.default_rng(seed)
    spots = [(-1.05, 2.8), (0.0, 2.2), (1.05, 2.8)]
    while True:
        chosen = rng.choice(len(spots), size=int(rng.integers(2, 4)), replace=False)
        objects = [
            {
                "category": str(rng.choice(synth.CATEGORIES)),
                "x": spots[index][0],
                "z": spots[index][1],
                "yaw_deg": float(rng.uniform(-180, 180)),
                "seed": int(rng.integers(1000)),
            }
            for index in chosen
        ]
        camera = {"height": float(rng.uniform(0.9, 1.4)), "pitch_deg": float(rng.uniform(10, 25)), "roll_deg": 0.0}
        layout = {"camera": camera, "walls": bool(rng.integers(2)), "objects": objects}
        if all(synth.in_view(true, synth.Camera.from_layout(camera)) for true in synth.layout_truth(layout)):
            break
    points, truth = synth.render_layout(layout, seed)
    segmentation = segment(points)
    assert len(segmentation.clusters) == len(objects), [item["category"] for item in truth]
    centres = np.array([cluster.geometry.centre for cluster in segmentation.clusters])
    for true in truth:
        assert np.min(np.linalg.norm(centres - true["centre"], axis=1)) < 0.15


# Scenes of `qsn3d evaluate --seed 2` (4, 21, 22) where the "floating" rule of merge_stacked_fragments once
# joined two pieces of furniture: an armchair whose base the bottom of the image cuts off was joined to
# the bin behind it; a white chair whose legs a nearer armchair hides, to the armchair behind it; and a
# chair leg already joined to its chair pulled that chair into the chair behind.
MERGED_ONCE = [
    (2465405654, {"camera": {"height": 1.172, "pitch_deg": 24.1, "roll_deg": 1.6}, "walls": True, "objects": [
        {"category": "wooden-chair", "x": 1.316, "z": 3.184, "yaw_deg": 1.6, "seed": 2851370656},
        {"category": "wooden-chair", "x": -1.072, "z": 2.833, "yaw_deg": -102.1, "seed": 3377410527},
        {"category": "rubbishBin", "x": 0.685, "z": 2.001, "yaw_deg": 42.9, "seed": 3181654313},
        {"category": "armChair", "x": -0.206, "z": 1.424, "yaw_deg": 32.1, "seed": 2550362283},
        {"category": "white-table", "x": 0.46, "z": 3.784, "yaw_deg": 128.2, "seed": 2816992217}]}),
    (3230697020, {"camera": {"height": 0.962, "pitch_deg": 11.6, "roll_deg": -2.0}, "walls": True, "objects": [
        {"category": "armChair", "x": -0.661, "z": 2.601, "yaw_deg": 18.8, "seed": 3880919532},
        {"category": "white-chair", "x": 0.591, "z": 3.027, "yaw_deg": -49.0, "seed": 2890793677},
        {"category": "armChair", "x": 0.044, "z": 1.44, "yaw_deg": 25.2, "seed": 3375642378},
        {"category": "armChair", "x": 1.314, "z": 3.76, "yaw_deg": 175.3, "seed": 2987659676}]}),
    (3536829538, {"camera": {"height": 1.005, "pitch_deg": 22.4, "roll_deg": 1.7}, "walls": True, "objects": [
        {"category": "wooden-chair", "x": -0.293, "z": 2.587, "yaw_deg": -74.5, "seed": 2159394392},
        {"category": "stool", "x": 0.935, "z": 2.734, "yaw_deg": 64.2, "seed": 2801796997},
        {"category": "wooden-chair", "x": -0.619, "z": 1.637, "yaw_deg": -114.9, "seed": 4072413490}]}),
]


@pytest.mark.parametrize(("seed", "layout"), MERGED_ONCE, ids=["cut-by-frame", "hidden-legs", "joined-leg"])
def test_objects_whose_base_is_hidden_are_not_joined_to_their_neighbours(seed: int, layout: dict) -> None:
    points, truth = synth.render_layout(layout, seed)
    centres = np.array([cluster.geometry.centre for cluster in segment(points).clusters])[:, [0, 2]]
    for true in truth:  # every object has a cluster of its own, centred on it
        assert np.min(np.linalg.norm(centres - np.array(true["centre"])[[0, 2]], axis=1)) < 0.35, true["category"]


def _patch(column: float, row: float, distance: float, size: int = 6) -> np.ndarray:
    """A square of camera-frame points seen at angles (column, row) degrees, ``distance`` metres away."""
    angles = np.radians(np.stack(np.meshgrid(column + 0.2 * np.arange(size), row + 0.2 * np.arange(size)), -1))
    directions = np.stack([np.tan(angles[..., 0]), np.tan(angles[..., 1]), np.ones(angles.shape[:2])], -1)
    return (distance * directions / np.linalg.norm(directions, axis=-1, keepdims=True)).reshape(-1, 3)


def test_hidden_base_sees_occluders_and_the_bottom_of_the_frame() -> None:
    cluster = _patch(0.0, 0.0, 3.0)  # a piece of furniture, 3 m away
    below_far = _patch(0.0, 1.3, 3.4)  # what is seen under it: further away (floor, a table leg)
    below_near = _patch(0.0, 1.3, 2.0)  # a nearer object hides what is under it
    bottom = _patch(-5.0, 10.0, 4.0)  # the lowest rays of the frame
    for under, hidden in ((below_far, False), (below_near, True)):
        cloud = np.vstack([cluster, under, bottom])
        assert HiddenBase(cloud)(np.arange(len(cluster))) is hidden
    at_the_edge = np.vstack([bottom, cluster])  # now the cluster is at the bottom of the frame itself
    assert HiddenBase(at_the_edge)(np.arange(len(bottom))) is True
    assert HiddenBase(cluster)(np.arange(0)) is False


def test_voxel_downsample_averages_each_cube() -> None:
    points = np.array([[0.001, 0.001, 0.001], [0.009, 0.009, 0.009], [0.011, 0.0, 0.0], [-0.001, 0.0, 0.0]])
    means, inverse = voxel_downsample(points, 0.01, return_inverse=True)
    assert len(means) == 3
    assert np.allclose(means[inverse[0]], [0.005, 0.005, 0.005]) and inverse[0] == inverse[1]
    assert np.allclose(means[inverse[2]], points[2]) and np.allclose(means[inverse[3]], points[3])
    assert voxel_downsample(np.zeros((0, 3)), 0.01).shape == (0, 3)
    with pytest.raises(ValueError, match="voxel"):
        voxel_downsample(points, 0.0)


def test_bad_input_is_refused_clearly() -> None:
    with pytest.raises(EmptyCloudError, match="empty"):
        segment(np.zeros((0, 3)))
    with pytest.raises(EmptyCloudError, match="NaN"):
        segment(np.full((480 * 640, 3), np.nan))
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        drop_invalid(np.zeros((5, 4)))
    rng = np.random.default_rng(0)
    wall = np.column_stack([rng.uniform(-2, 2, 20000), rng.uniform(-1.5, 1, 20000), rng.normal(3.0, 0.005, 20000)])
    with pytest.raises(NoFloorError, match="no floor"):
        segment(wall)
    assert issubclass(EmptyCloudError, ValueError) and issubclass(NoFloorError, ValueError)


def test_seeded_and_repeatable(four_objects: tuple[np.ndarray, list[dict]]) -> None:
    first, second = perceive(four_objects[0]).objects, perceive(four_objects[0]).objects
    assert first == second


@needs_reference(REAL)
@pytest.mark.parametrize(
    ("name", "height", "pitch"),
    [
        ("pcl_kinect_officechair_drawers_bottles_floor.pcd", 0.80, 32),  # README: ~0.80 m, ~32° down
        ("pcl_office1_kinect_officechair_desk_bin.pcd", 1.33, 0),  # ~1.33 m, roughly level
        ("doilab_rgbd_chair_table_bin_backpack_optical.pcd", 0.91, 23),
        ("nyu_diningroom_f5_from_depth.pcd", 1.35, 15),
    ],
)
def test_real_captures_get_their_floor(name: str, height: float, pitch: float) -> None:
    from qsn3d.perception.cloud_io import read_cloud

    segmentation = segment(read_cloud(REAL / name).points)
    assert segmentation.camera_height == pytest.approx(height, abs=0.1)
    optical_axis_down = math.degrees(math.asin(segmentation.camera_to_floor[1, 2]))
    assert optical_axis_down == pytest.approx(pitch, abs=5)
    assert segmentation.clusters


def test_colours_follow_the_points_to_their_clusters() -> None:
    rendered = synth.render_scene(FOUR_OBJECTS, 0)
    segmentation = segment(rendered.points, colours=rendered.colours)
    plain = segment(rendered.points)
    assert [len(c.points) for c in segmentation.clusters] == [len(c.points) for c in plain.clusters]
    for cluster in segmentation.clusters:
        assert cluster.colours is not None and cluster.colours.shape == cluster.points.shape
        # The cluster's colour is the colour of the object it stands on: compare with that object's pixels.
        nearest = int(np.argmin([np.hypot(*(np.array(t["centre"]) - cluster.geometry.centre)[[0, 2]])
                                 for t in rendered.objects]))
        expected = rendered.colours[rendered.labels == nearest].astype(float).mean(axis=0)
        assert np.abs(cluster.colours.astype(float).mean(axis=0) - expected).max() < 25
    assert all(c.colours is None for c in plain.clusters)
    with pytest.raises(ValueError, match="colours"):
        segment(rendered.points, colours=rendered.colours[:10])


def test_settings_reach_every_stage(four_objects: tuple[np.ndarray, list[dict]]) -> None:
    points = four_objects[0]
    default = segment(points)
    np.testing.assert_array_equal(segment(points, SegmentSettings()).labels, default.labels)
    assert (default.labels == -2).any()  # the walls of the room corner
    assert not (segment(points, SegmentSettings(remove_walls=False)).labels == -2).any()
    assert segment(points, SegmentSettings(min_cluster_size=10**7)).clusters == []
    with pytest.raises(NoFloorError):  # the camera is 1 m above the floor
        segment(points, SegmentSettings(floor=FloorSettings(camera_height_range=(2.0, 3.0))))
    with pytest.raises(dataclasses.FrozenInstanceError):
        SegmentSettings().voxel = 0.02  # type: ignore[misc]


def test_a_table_against_a_wall_the_wall_finder_missed_is_cut_from_it() -> None:
    # Real far walls are often too noisy for find_walls (issue 17: NYU's dining room): turned off here, the
    # wall and the table standing against it are one 4 m cluster, which split_oversized cuts apart.
    layout = {"camera": {"height": 1.2, "pitch_deg": 15}, "walls": [{"side": "back", "distance": 3.4}],
              "objects": [{"category": "white-table", "x": 0.0, "z": 3.21},
                          {"category": "armChair", "x": -1.2, "z": 2.2}]}
    points = synth.render_scene(layout, 0).points
    joined = segment(points, SegmentSettings(remove_walls=False, split_oversized=False), seed=0)
    assert max(cluster.geometry.size[0] for cluster in joined.clusters) > 3.5  # the wall with the table
    cut = segment(points, SegmentSettings(remove_walls=False), seed=0)
    assert len(cut.clusters) == 2
    table = min(cut.clusters, key=lambda cluster: abs(cluster.geometry.centre[0]))
    assert abs(table.geometry.centre[0]) < 0.1 and 2.95 < table.geometry.centre[2] < 3.25
    assert max(table.geometry.size) < 0.7  # the table alone
