"""Synthetic Kinect scenes (perception/synth/): frames, ground truth, sensor model, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest
from qsn3d.kb.api import category_table
from qsn3d.perception import synth
from qsn3d.perception.camera import KINECT_V1
from qsn3d.perception.floor import to_frame

LAYOUT = {
    "camera": {"height": 1.0, "pitch_deg": 15, "roll_deg": 0},
    "walls": True,
    "objects": [
        {"category": "armChair", "x": -0.9, "z": 2.6, "yaw_deg": 30, "seed": 1},
        {"category": "stool", "x": 0.3, "z": 1.7, "yaw_deg": 0, "seed": 3},
    ],
}


@pytest.fixture(scope="module")
def rendered() -> synth.RenderedScene:
    return synth.render_scene(LAYOUT, seed=0)


@pytest.fixture(scope="module")
def noiseless() -> synth.RenderedScene:
    return synth.render_scene(LAYOUT, seed=0, noise=False)


def test_frame_is_an_organised_kinect_cloud(rendered: synth.RenderedScene) -> None:
    points = rendered.points
    assert points.shape == (synth.HEIGHT * synth.WIDTH, 3)
    finite = np.isfinite(points).all(axis=1)
    assert 0.5 < finite.mean() < 1.0  # missing returns are NaN rows, as in an organised PCD
    assert np.isnan(points[~finite]).all()
    depth = points[finite, 2]
    assert depth.min() >= synth.MIN_RANGE and depth.max() <= synth.MAX_RANGE * 1.01
    # Organised: row-major pixels, so a point projects back onto its own pixel.
    v, u = np.divmod(np.flatnonzero(finite), synth.WIDTH)
    u_back = synth.FX * points[finite, 0] / depth + synth.CX
    v_back = synth.FY * points[finite, 1] / depth + synth.CY
    assert np.abs(u_back - u).max() < 1e-6 and np.abs(v_back - v).max() < 1e-6


def test_render_is_deterministic_per_seed() -> None:
    first, truth_first = synth.render_layout(LAYOUT, seed=5)
    second, truth_second = synth.render_layout(LAYOUT, seed=5)
    other, _ = synth.render_layout(LAYOUT, seed=6)
    assert np.array_equal(first, second, equal_nan=True)
    assert truth_first == truth_second
    assert not np.array_equal(first, other, equal_nan=True)


def test_floor_is_at_camera_height_in_the_floor_frame(noiseless: synth.RenderedScene) -> None:
    floor_points = noiseless.points[noiseless.labels == synth.LABEL_FLOOR]
    in_floor_frame = to_frame(noiseless.camera_to_floor, floor_points)
    assert np.allclose(in_floor_frame[:, 1], LAYOUT["camera"]["height"], atol=1e-4)


def test_camera_pose_convention() -> None:
    rotation = synth.camera_to_floor_rotation(pitch_deg=20, roll_deg=0)
    optical_axis = rotation @ [0.0, 0.0, 1.0]
    assert optical_axis[1] > 0 and optical_axis[0] == pytest.approx(0.0)  # pitched down, y is down
    assert math.degrees(math.asin(optical_axis[1])) == pytest.approx(20.0)
    rolled = synth.camera_to_floor_rotation(pitch_deg=0, roll_deg=10) @ [1.0, 0.0, 0.0]
    assert rolled[1] > 0  # positive roll turns the camera's x axis downwards
    assert np.allclose(rotation @ rotation.T, np.eye(3)) and np.linalg.det(rotation) == pytest.approx(1.0)


def test_yaw_convention() -> None:
    assert np.allclose(synth.facing_from_yaw(0), [0, 0, -1])  # faces the observer
    assert np.allclose(synth.facing_from_yaw(90), [1, 0, 0])  # faces the observer's right
    assert np.allclose(synth.facing_from_yaw(180), [0, 0, 1])  # faces away
    for yaw in (-135.0, -30.0, 0.0, 45.0, 170.0):
        assert synth.yaw_from_facing(synth.facing_from_yaw(yaw)) == pytest.approx(yaw)


def test_ground_truth_in_scene_format(rendered: synth.RenderedScene) -> None:
    armchair, stool = rendered.objects
    assert set(armchair) == {"id", "category", "confidence", "centre", "size", "facing"}
    assert armchair["id"] == "object_0" and armchair["category"] == "armChair"
    assert np.allclose(armchair["facing"], synth.facing_from_yaw(30), atol=1e-5)
    assert stool["facing"] is None  # stools, bins and tables are not oriented
    width, height, depth = stool["size"]
    assert stool["centre"][1] == pytest.approx(1.0 - height / 2, abs=1e-3)  # y down, floor at y = 1
    assert stool["centre"][0] == pytest.approx(0.3, abs=0.02) and stool["centre"][2] == pytest.approx(1.7, abs=0.02)
    assert 0.4 <= height <= 0.8 and 0.25 <= width <= 0.45


def test_ground_truth_matches_the_rendered_points(noiseless: synth.RenderedScene) -> None:
    for index, truth in enumerate(noiseless.objects):
        points = to_frame(noiseless.camera_to_floor, noiseless.points[noiseless.labels == index])
        assert len(points) > 500
        heights = 1.0 - points[:, 1]
        assert heights.max() <= truth["size"][1] + 1e-6
        assert heights.max() == pytest.approx(truth["size"][1], abs=0.03)  # the top is visible
        assert np.linalg.norm(points[:, [0, 2]].mean(axis=0) - np.array(truth["centre"])[[0, 2]]) < 0.45


def test_depth_noise_follows_the_kinect_model() -> None:
    layout = {"camera": {"height": 1.0, "pitch_deg": 0}, "walls": [{"side": "back", "distance": 3.0}]}
    noisy = synth.render_scene(layout, seed=1)
    clean = synth.render_scene(layout, seed=1, noise=False)
    wall = (noisy.labels == synth.LABEL_WALL) & (clean.labels == synth.LABEL_WALL)
    errors = noisy.points[wall, 2] - clean.points[wall, 2]
    expected = synth.AXIAL_SIGMA_PER_Z2 * 3.0**2  # 1.3 cm at 3 m
    step = 3.0**2 / (synth.DISPARITY_FOCAL_BASELINE / synth.DISPARITY_STEP)  # 2.6 cm quantisation step
    assert abs(errors.mean()) < 0.1 * expected
    assert 0.8 * expected < errors.std() < 2.0 * expected
    levels = np.unique(np.round(noisy.points[wall, 2], 5))
    assert np.diff(levels).min() > 0.8 * step  # depth comes in disparity steps


def test_missing_returns_at_range_limits_and_grazing_angles() -> None:
    layout = {"camera": {"height": 1.0, "pitch_deg": 0}, "walls": False}
    points, _ = synth.render_layout(layout, seed=2)
    rows = points.reshape(synth.HEIGHT, synth.WIDTH, 3)
    # Level camera, floor only: the upper half sees nothing, the far floor beyond 4.5 m is missing.
    assert np.isnan(rows[: synth.HEIGHT // 2]).all()
    finite = np.isfinite(points).all(axis=1)
    assert points[finite, 2].max() <= synth.MAX_RANGE  # the limit is on depth, as for a Kinect
    # The floor row v is at depth 525 / (v - 239.5) m: returns thin out as incidence grows past 70°.
    row_depth = synth.FY / (np.arange(synth.HEIGHT) - synth.CY + 1e-9)
    returned = np.isfinite(rows[:, :, 2]).mean(axis=1)
    near = returned[(row_depth > 2.2) & (row_depth < 2.6)].mean()  # incidence 66-69°
    far = returned[(row_depth > 3.8) & (row_depth < 4.4)].mean()  # incidence 75-77°
    assert near > 0.98 and far < 0.8 * near


def test_every_category_varies_with_its_seed() -> None:
    for category in synth.CATEGORIES:
        sizes = []
        for seed in range(4):
            mesh = synth.furniture_mesh(category, seed)
            assert len(mesh.triangles) > 0
            vertices = np.asarray(mesh.vertices)
            assert vertices[:, 1].min() == pytest.approx(0.0, abs=0.03)  # stands on the floor
            sizes.append(np.ptp(vertices, axis=0))
        assert len({tuple(np.round(size, 3)) for size in sizes}) == 4, category


def test_rubbish_bin_is_open_at_the_top() -> None:
    layout = {"camera": {"height": 1.6, "pitch_deg": 40}, "objects": [{"category": "rubbishBin", "x": 0, "z": 1.2}]}
    rendered = synth.render_scene(layout, seed=0, noise=False)
    points = to_frame(rendered.camera_to_floor, rendered.points[rendered.labels == 0])
    heights = 1.6 - points[:, 1]
    assert (heights < 0.05).sum() > 100  # the camera sees the bottom through the opening


def test_unknown_category_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown category"):
        synth.furniture_mesh("hammock", 0)
    with pytest.raises(ValueError, match="unknown category"):
        synth.render_training_views("hammock", 1, 0)


def test_training_views_are_cropped_clusters() -> None:
    views = synth.render_training_views("white-chair", 3, seed=4)
    assert len(views) == 3
    for view in views:
        assert view.points.ndim == 2 and view.points.shape[1] == 3 and len(view.points) >= 150
        assert np.isfinite(view.points).all()
        assert view.truth["category"] == "white-chair" and view.truth["facing"] is not None
        assert 1.0 <= view.distance <= 4.0 and 0.6 <= view.camera.height <= 1.6
        # Camera frame, cropped to the object: nothing at floor level, nothing far from the object.
        in_floor = to_frame(view.camera.camera_to_floor, view.points)
        assert (view.camera.height - in_floor[:, 1]).min() > 0.015
        horizontal = in_floor[:, [0, 2]] - np.array(view.truth["centre"])[[0, 2]]
        assert np.linalg.norm(horizontal, axis=1).max() < 0.6
    assert len({round(view.distance, 6) for view in views}) == 3
    again = synth.render_training_views("white-chair", 3, seed=4)
    assert all(np.array_equal(a.points, b.points) for a, b in zip(views, again, strict=True))


def test_layout_from_scene_round_trip() -> None:
    scene = {"objects": synth.layout_truth(LAYOUT)}
    layout = synth.layout_from_scene(scene)
    assert layout["camera"] == synth.DEFAULT_CAMERA
    for item, original in zip(layout["objects"], LAYOUT["objects"], strict=True):
        assert item["category"] == original["category"]
        if item["category"] == "armChair":
            assert item["yaw_deg"] == pytest.approx(original["yaw_deg"])
    # The armchair's box centre is off its footprint centre only by the reclined back (a few cm).
    assert layout["objects"][0]["x"] == pytest.approx(-0.9, abs=0.1)
    assert layout["objects"][1]["x"] == pytest.approx(0.3, abs=1e-3)
    with pytest.raises(ValueError, match="unknown category"):
        synth.layout_from_scene({"objects": [{"id": "o", "category": "hammock", "centre": [0, 0, 2]}]})


def test_in_view_checks_the_whole_box() -> None:
    camera = synth.Camera(height=1.0, pitch_deg=15, roll_deg=0)
    near = synth.layout_truth({"camera": {"height": 1.0}, "objects": [{"category": "stool", "x": 0, "z": 2}]})[0]
    aside = synth.layout_truth({"camera": {"height": 1.0}, "objects": [{"category": "stool", "x": 3, "z": 2}]})[0]
    assert synth.in_view(near, camera) and not synth.in_view(aside, camera)


def test_colour_image_is_registered_and_shaded(rendered: synth.RenderedScene) -> None:
    colours = rendered.colours
    assert colours is not None and colours.shape == (synth.WIDTH * synth.HEIGHT, 3) and colours.dtype == np.uint8
    assert (colours[rendered.labels == synth.LABEL_NONE] == 0).all()  # no return, no colour
    for index, item in enumerate(LAYOUT["objects"]):
        albedo = synth.object_colour(item["category"], item["seed"])[0] * 255
        seen = colours[rendered.labels == index].astype(float)
        # Lambert shading under ambient light: every pixel between the ambient share and full light.
        ratio = seen.sum(axis=1) / max(1.0, albedo.sum())
        assert np.median(ratio) > synth.AMBIENT and np.percentile(ratio, 95) < 1.25
    again = synth.render_scene(LAYOUT, seed=0)
    assert np.array_equal(again.colours, colours)


@pytest.mark.parametrize("seed", range(6))
def test_colour_families_follow_the_category_names(seed: int) -> None:
    import colorsys

    for category in synth.CATEGORIES:
        rgb = synth.object_colour(category, seed)[0]
        hue, saturation, value = colorsys.rgb_to_hsv(*rgb)
        if category.startswith("white-"):
            assert saturation <= 0.08 and value >= 0.82
        if category == "wooden-chair":
            assert 18 <= 360 * hue <= 42 and saturation >= 0.3
        assert np.array_equal(rgb, synth.object_colour(category, seed)[0])  # the same instance, the same colour
    given = synth.object_colour("armChair", seed, [0, 128, 255])[0]
    assert np.allclose(given * 255, [0, 128, 255])
    with pytest.raises(ValueError, match="0-255"):
        synth.object_colour("armChair", seed, [0, 300, 0])


def test_training_views_carry_their_colours() -> None:
    (view,) = synth.render_training_views("white-table", 1, seed=9)
    assert view.colours is not None and view.colours.shape == view.points.shape
    assert view.colours.astype(float).mean() > 120  # a white table, lit


def test_object_visibility_measures_occlusion_not_the_frame() -> None:
    camera = {"height": 1.0, "pitch_deg": 15, "roll_deg": 0}
    behind = {"category": "stool", "x": 0.0, "z": 3.0, "seed": 1}
    alone = synth.object_visibility({"camera": camera, "objects": [behind]})
    assert alone == [1.0]
    hidden = synth.object_visibility(
        {"camera": camera, "objects": [behind, {"category": "armChair", "x": 0.0, "z": 2.0, "seed": 2}]})
    assert hidden[0] < 0.5 and hidden[1] == 1.0
    outside = synth.object_visibility({"camera": camera, "objects": [{"category": "stool", "x": 6.0, "z": 1.0}]})
    assert outside == [0.0]
    assert synth.object_visibility({"camera": camera, "objects": []}) == []


def test_furniture_fronts_agree_with_the_knowledge_base() -> None:
    # The synthesiser keeps whether a model has a front as data of its furniture models (perception does not
    # read the knowledge base); the knowledge base states it of the categories.  They must say the same.
    table = category_table()
    assert {category: model.has_front for category, model in synth.FURNITURE.items()} == {
        category: table[category]["oriented"] for category in synth.ALL_CATEGORIES
    }


def test_the_sensor_reads_the_one_set_of_kinect_intrinsics() -> None:
    assert (synth.WIDTH, synth.HEIGHT, synth.FX, synth.FY, synth.CX, synth.CY) == (
        KINECT_V1.width, KINECT_V1.height, KINECT_V1.fx, KINECT_V1.fy, KINECT_V1.cx, KINECT_V1.cy
    )


# --- the furniture of ordinary rooms, and the variety of the paper's seven ----------------------------------

# Plausible sizes (width across, height, depth along the front; metres) of what the models build.
ROOM_FURNITURE_SIZES = {
    "sofa": ((1.2, 2.6), (0.7, 1.0), (0.75, 2.3)),
    "diningChair": ((0.4, 0.55), (0.8, 1.1), (0.4, 0.7)),
    "diningTable": ((0.8, 2.3), (0.7, 0.8), (0.7, 1.2)),
    "coffeeTable": ((0.55, 1.45), (0.28, 0.52), (0.4, 1.05)),
    "desk": ((1.05, 1.85), (0.68, 0.8), (0.58, 0.9)),
    "cabinet": ((0.35, 2.15), (0.5, 1.35), (0.35, 0.65)),
    "bed": ((0.9, 1.95), (0.7, 1.35), (1.9, 2.2)),
}


def test_room_furniture_has_its_categories_sizes_and_stands_centred_on_the_floor() -> None:
    assert set(synth.ROOM_CATEGORIES) == set(ROOM_FURNITURE_SIZES)
    assert synth.ALL_CATEGORIES == synth.CATEGORIES + synth.ROOM_CATEGORIES
    for category, ranges in ROOM_FURNITURE_SIZES.items():
        sizes = []
        for seed in range(25):
            vertices = np.asarray(synth.furniture_mesh(category, seed).vertices)
            low, high = vertices.min(axis=0), vertices.max(axis=0)
            assert low[1] == pytest.approx(0.0, abs=0.01), category  # stands on the floor
            assert abs(low[0] + high[0]) < 0.1 and abs(low[2] + high[2]) < 0.12, category  # origin mid-footprint
            size = high - low
            for value, (least, most) in zip(size, ranges, strict=True):
                assert least <= value <= most, (category, seed, size)
            sizes.append(tuple(np.round(size, 3)))
        assert len(set(sizes)) == 25, category


def test_sofas_come_straight_and_in_an_l() -> None:
    depths = [np.ptp(np.asarray(synth.furniture_mesh("sofa", seed).vertices)[:, 2]) for seed in range(40)]
    assert min(depths) < 1.0 and max(depths) > 1.4  # two- and three-seaters, and corner sofas reaching forward


def test_a_cantilever_dining_chair_has_nothing_under_the_back_of_its_seat() -> None:
    def under_the_back(mesh: synth.Mesh) -> int:
        v = np.asarray(mesh.vertices)
        back = v[:, 2] < v[:, 2].min() + 0.1
        return int((back & (v[:, 1] > 0.1) & (v[:, 1] < 0.3)).sum())

    counts = [under_the_back(synth.furniture_mesh("diningChair", seed)) for seed in range(20)]
    assert 0 in counts and max(counts) > 0  # cantilevers among chairs with back legs


def test_variety_leaves_the_papers_seven_as_they_are_unless_asked() -> None:
    for category in synth.CATEGORIES:
        for seed in range(8):
            plain = np.asarray(synth.furniture_mesh(category, seed).vertices)
            again = np.asarray(synth.furniture_mesh(category, seed, variety=False).vertices)
            assert np.array_equal(plain, again)
    # With variety, some stools are footstools or bar stools and some bins are square.
    heights = [np.asarray(synth.furniture_mesh("stool", s, variety=True).vertices)[:, 1].max() for s in range(60)]
    assert min(heights) < 0.42 and max(heights) > 0.76
    plain_heights = [np.asarray(synth.furniture_mesh("stool", s).vertices)[:, 1].max() for s in range(40)]
    assert min(plain_heights) >= 0.45 and max(plain_heights) <= 0.75
    from scipy.spatial import ConvexHull

    def squareness(mesh: synth.Mesh) -> float:  # footprint hull area / its box's area: a disc pi/4, a box 1
        xz = np.asarray(mesh.vertices)[:, [0, 2]]
        return float(ConvexHull(xz).volume / np.prod(np.ptp(xz, axis=0)))

    varied = [squareness(synth.furniture_mesh("rubbishBin", seed, variety=True)) for seed in range(30)]
    plain = [squareness(synth.furniture_mesh("rubbishBin", seed)) for seed in range(30)]
    assert max(plain) < 0.8 and max(varied) > 0.98 and min(varied) < 0.8


def test_variety_reaches_rendered_layouts_and_their_ground_truth() -> None:
    item = {"category": "officeChair", "x": 0.0, "z": 2.0, "yaw_deg": 0.0}
    widths = set()
    for seed in range(6):
        layout = {"camera": {"height": 1.0}, "objects": [{**item, "seed": seed, "variety": True}]}
        truth = synth.layout_truth(layout)[0]
        rendered = synth.render_scene(layout, seed=0, noise=False)
        assert rendered.objects[0]["size"] == truth["size"]
        widths.add(truth["size"][0])
    plain = {synth.layout_truth({"objects": [{**item, "seed": seed}]})[0]["size"][0] for seed in range(6)}
    assert widths != plain


@pytest.mark.parametrize("category", ["sofa", "diningChair", "coffeeTable", "desk", "cabinet", "bed"])
def test_room_furniture_renders_as_training_views(category: str) -> None:
    (view,) = synth.render_training_views(category, 1, seed=3, variety=True)
    assert view.truth["category"] == category and len(view.points) >= 150
    assert (view.truth["facing"] is not None) == synth.FURNITURE[category].has_front
