"""Realistic sensor profiles of the synthesiser (perception/synth/sensor.py, clutter.py): each effect
measured, deterministic for a seed, and the default frame unchanged."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest
from qsn3d.perception import synth
from qsn3d.perception.camera import KINECT_V2, REALSENSE_D435
from qsn3d.perception.synth.clutter import CLUTTER_KINDS, clutter_mesh, scatter_clutter
from qsn3d.perception.synth.scene import LABEL_CLUTTER
from qsn3d.perception.synth.sensor import (
    KINECT_V1_REALISTIC,
    PROFILES,
    REALSENSE_D435_REALISTIC,
    depth_statistics,
    sensor_profile,
)

REFERENCE = Path(__file__).resolve().parents[2] / "shared" / "reference" / "real"

ROOM = {
    "camera": {"height": 1.2, "pitch_deg": 20.0, "roll_deg": -3.0},
    "walls": [{"side": "back", "distance": 3.6}, {"side": "left", "distance": 1.5}, {"side": "right", "distance": 2.0}],
}
FURNISHED = {
    "camera": {"height": 1.1, "pitch_deg": 18.0, "roll_deg": 2.0},
    "walls": True,
    "objects": [
        {"category": "armChair", "x": -0.6, "z": 2.4, "yaw_deg": 30.0, "seed": 4},
        {"category": "rubbishBin", "x": 0.7, "z": 2.0, "yaw_deg": 0.0, "seed": 9},
    ],
}
# A wall facing a level camera 3.5 m away, and a box-like object in front of it.
WALL = {"camera": {"height": 1.0, "pitch_deg": 0.0, "roll_deg": 0.0}, "walls": [{"side": "back", "distance": 3.5}]}


def digest(*arrays: np.ndarray) -> str:
    hashed = hashlib.sha256()
    for array in arrays:
        hashed.update(np.ascontiguousarray(array).tobytes())
    return hashed.hexdigest()[:16]


def image(rendered: synth.RenderedScene, values: np.ndarray) -> np.ndarray:
    return values.reshape(rendered.intrinsics.height, rendered.intrinsics.width)


def object_layout(colour: list[int] | None = None, material: str | None = None, category: str = "armChair",
                  z: float = 2.2) -> dict:
    item = {"category": category, "x": 0.0, "z": z, "yaw_deg": 0.0, "seed": 2}
    if colour is not None:
        item["colour"] = colour
    if material is not None:
        item["material"] = material
    return {**WALL, "objects": [item]}


def test_default_frames_are_unchanged_bit_for_bit() -> None:
    """Hashes recorded from the code before the sensor profiles existed (commit cdf9205, this machine's
    numpy and Open3D): the default render, noisy and noiseless, and default training views."""
    for seed, expected in ((0, ("2b433c362eaee410", "5b209513dd351c21", "4a4e104d64533ee9")),
                           (7, ("90060c12d8104979", "c1be7728baa3de70", "3b0ab187cabc6bff"))):
        rendered = synth.render_scene(ROOM, seed=seed)
        assert (digest(rendered.points), digest(rendered.labels), digest(rendered.colours)) == expected
        assert rendered.clutter == [] and (rendered.labels != LABEL_CLUTTER).all()
    clean = synth.render_scene(ROOM, seed=0, noise=False)
    assert (digest(clean.points), digest(clean.labels), digest(clean.colours)) == (
        "9721ae3dbe64928f", "a5179826de9e4218", "8d0ec12962cfbafa")
    furnished = synth.render_scene(FURNISHED, seed=3)
    assert digest(furnished.points, furnished.labels, furnished.colours) == "691846b6cd3dca35"
    views = synth.render_training_views("stool", 2, seed=5)
    assert digest(*[v.points for v in views], *[v.colours for v in views]) == "4313bc76b29f0fb1"


def test_profiles_are_named_and_unknown_ones_refused() -> None:
    assert sensor_profile(None) is None
    assert sensor_profile("realistic") is KINECT_V1_REALISTIC
    assert sensor_profile(REALSENSE_D435_REALISTIC) is REALSENSE_D435_REALISTIC
    assert set(PROFILES) == {"realistic", "kinect-v1", "kinect-v2", "realsense-d435"}
    with pytest.raises(ValueError, match="unknown sensor"):
        synth.render_scene(WALL, seed=0, sensor="kinect-v3")
    with pytest.raises(ValueError, match="material"):
        synth.render_scene(object_layout(material="glass"), seed=0, sensor="realistic")


@pytest.mark.parametrize("sensor", ["kinect-v1", "kinect-v2", "realsense-d435"])
def test_a_profile_is_deterministic_for_a_seed(sensor: str) -> None:
    first = synth.render_scene(FURNISHED, seed=11, sensor=sensor)
    again = synth.render_scene(FURNISHED, seed=11, sensor=sensor)
    other = synth.render_scene(FURNISHED, seed=12, sensor=sensor)
    assert digest(first.points, first.labels, first.colours) == digest(again.points, again.labels, again.colours)
    assert first.clutter == again.clutter
    assert digest(first.points) != digest(other.points)


def test_each_profile_has_its_sensor_pixels() -> None:
    for sensor, intrinsics in (("kinect-v2", KINECT_V2), ("realsense-d435", REALSENSE_D435)):
        rendered = synth.render_scene(WALL, seed=0, sensor=sensor)
        assert rendered.intrinsics == intrinsics
        assert rendered.points.shape == (intrinsics.width * intrinsics.height, 3)
        assert rendered.labels.shape == rendered.colours.shape[:1] == (intrinsics.width * intrinsics.height,)
        finite = np.isfinite(rendered.points[:, 2])
        pixel = np.flatnonzero(finite)
        x, y, z = rendered.points[finite].T
        assert np.allclose(intrinsics.fx * x / z + intrinsics.cx, pixel % intrinsics.width, atol=1e-6)
        assert np.allclose(intrinsics.fy * y / z + intrinsics.cy, pixel // intrinsics.width, atol=1e-6)
    assert (KINECT_V2.width, KINECT_V2.height, KINECT_V2.fx) == (512, 424, 365.5)


def test_disparity_quantisation_steps_grow_with_depth_squared() -> None:
    """On a wall 3-4 m away the Kinect v1's depths are at disparities of whole 1/8 px (580 px × 7.5 cm;
    mm output), steps of about 3.5 cm; the D435's at whole 1/32 px of its 425 px × 5 cm; the Kinect v2
    (time of flight) has no disparity: millimetre steps."""
    for sensor, focal_baseline, fraction in (("kinect-v1", 580.0 * 0.075, 8), ("realsense-d435", 425.0 * 0.05, 32)):
        rendered = synth.render_scene(WALL, seed=1, sensor=sensor)
        z = rendered.points[:, 2]
        z = z[np.isfinite(z) & (z > 3.0) & (z < 4.0)]
        assert z.size > 100_000
        sub_pixels = fraction * focal_baseline / z
        assert np.abs(sub_pixels - np.round(sub_pixels)).max() < 0.05  # what the mm rounding leaves
        levels = np.unique(np.round(z, 4))
        expected = levels[:-1] ** 2 / (focal_baseline * fraction)
        assert np.allclose(np.diff(levels), expected, rtol=0.06, atol=1.1e-3)
    v2_frame = synth.render_scene(WALL, seed=1, sensor="kinect-v2")
    v2 = v2_frame.points[:, 2]
    v2 = v2[np.isfinite(v2) & (v2 > 3.0) & (v2 < 4.0)]
    assert np.allclose(v2 * 1000, np.round(v2 * 1000), atol=1e-6)
    assert depth_statistics(image(v2_frame, v2_frame.points[:, 2]))["band_step_m"] == pytest.approx(0.001)


def flying_pixels(layout: dict, sensor: str | None, seed: int = 4) -> tuple[int, int, np.ndarray]:
    """(flying, edge pixels, flying mask): returns more than 15 cm off the true surface of their pixel,
    nearer than 4 m, and how many pixels border a depth jump of more than 10 %."""
    noisy = synth.render_scene(layout, seed=seed, sensor=sensor)
    clean = synth.render_scene(layout, seed=seed, noise=False, sensor=sensor)
    measured, true = image(noisy, noisy.points[:, 2]), image(clean, clean.points[:, 2])
    with np.errstate(invalid="ignore"):
        flying = np.isfinite(measured) & np.isfinite(true) & (np.abs(measured - true) > 0.15) & (true < 4.0)
    filled = np.where(np.isfinite(true), true, 50.0)
    jump = np.zeros(true.shape, dtype=bool)
    for axis in (0, 1):
        step = np.abs(np.diff(filled, axis=axis)) > 0.1 * filled.take(range(filled.shape[axis] - 1), axis=axis)
        pad = [(0, 0), (0, 0)]
        pad[axis] = (0, 1)
        jump |= np.pad(step, pad)
        pad[axis] = (1, 0)
        jump |= np.pad(step, pad)
    return int(flying.sum()), int(jump.sum()), flying & ~_dilate(jump, 2)


def _dilate(mask: np.ndarray, radius: int) -> np.ndarray:
    out = mask.copy()
    for dy in range(-radius, radius + 1):
        for dx in range(-radius, radius + 1):
            out |= np.roll(np.roll(mask, dy, axis=0), dx, axis=1)
    return out


def test_flying_pixels_only_with_a_profile_and_only_at_depth_edges() -> None:
    layout = object_layout(category="armChair")
    default_flying, _, _ = flying_pixels(layout, None)
    assert default_flying == 0
    shares = {}
    for sensor, least_share in (("kinect-v1", 0.015), ("kinect-v2", 0.03)):
        flying, edges, away_from_edges = flying_pixels(layout, sensor)
        assert flying >= least_share * edges, (sensor, flying, edges)
        assert away_from_edges.sum() == 0
        shares[sensor] = flying / edges
    # Of the order the real captures show (1-2 % of their edge pixels float: the last test), not a halo.
    assert max(shares.values()) < 0.15


def missing_share(layout: dict, sensor: str, seeds: range = range(2)) -> float:
    """The share of the object's pixels (by the noiseless frame's labels) with no depth."""
    missing, total = 0, 0
    for seed in seeds:
        rendered = synth.render_scene(layout, seed=seed, sensor=sensor)
        clean = synth.render_scene(layout, seed=seed, noise=False, sensor=sensor)
        mine = clean.labels == 0
        missing += int((~np.isfinite(rendered.points[mine, 2])).sum())
        total += int(mine.sum())
    return missing / total


def test_dark_and_shiny_surfaces_lose_depth() -> None:
    light = missing_share(object_layout(colour=[220, 220, 220], material="matte"), "realistic")
    black = missing_share(object_layout(colour=[12, 12, 12], material="matte"), "realistic")
    dark_material = missing_share(object_layout(colour=[220, 220, 220], material="dark"), "realistic")
    shiny = missing_share(object_layout(colour=[220, 220, 220], material="shiny"), "realistic")
    print(f"missing: light {light:.3f}, black {black:.3f}, dark material {dark_material:.3f}, shiny {shiny:.3f}")
    assert light < 0.25  # edges, the projector's shadow on the back, grazing sides
    assert black > light + 0.3
    assert dark_material > light + 0.3
    assert shiny > light + 0.1
    # The default frame does not care about colour or material.
    for layout in (object_layout(colour=[12, 12, 12]), object_layout(colour=[220, 220, 220], material="shiny")):
        rendered = synth.render_scene(layout, seed=0)
        assert (~np.isfinite(rendered.points[rendered.labels == 0, 2])).mean() < 0.08


def test_a_metal_frame_loses_depth_on_its_thin_parts_only() -> None:
    """An office chair with a metal frame: its five-star base and column (thin parts) lose more depth
    than the same chair's matte base; its seat and back (not thin) do not."""
    def shares(material: str) -> tuple[float, float]:
        layout = {"camera": {"height": 1.0, "pitch_deg": 30.0, "roll_deg": 0.0}, "walls": False,
                  "objects": [{"category": "officeChair", "x": 0.0, "z": 1.6, "yaw_deg": 0.0, "seed": 2,
                               "colour": [200, 200, 200], "material": material}]}
        low, high = [0, 0], [0, 0]
        for seed in range(2):
            rendered = synth.render_scene(layout, seed=seed, sensor="realistic")
            clean = synth.render_scene(layout, seed=seed, noise=False, sensor="realistic")
            mine = clean.labels == 0
            heights = clean.camera.height - clean.points[mine] @ clean.camera_to_floor[1, :3]
            missing = ~np.isfinite(rendered.points[mine, 2])
            for counts, part in ((low, heights < 0.3), (high, heights > 0.45)):
                counts[0] += int(missing[part].sum())
                counts[1] += int(part.sum())
        return low[0] / low[1], high[0] / high[1]

    matte_base, matte_top = shares("matte")
    metal_base, metal_top = shares("metal-frame")
    assert metal_base > matte_base + 0.15
    assert abs(metal_top - matte_top) < 0.05
    thin = synth.scene.thin_parts(synth.furniture_mesh("officeChair", 2))
    assert thin.any() and not thin.all()


def test_the_emitter_shadow_falls_left_of_foreground_edges() -> None:
    """Kinect v1: background pixels just left of a nearer object (the projector is 7.5 cm to the right)
    have no depth; just right of it they do."""
    layout = object_layout(colour=[220, 220, 220], material="matte", category="rubbishBin", z=1.5)
    rendered = synth.render_scene(layout, seed=0, sensor="realistic")
    clean = synth.render_scene(layout, seed=0, noise=False, sensor="realistic")
    labels, measured = image(clean, clean.labels), image(rendered, rendered.points[:, 2])
    left_of, right_of = [], []
    for row in np.flatnonzero((labels == 0).any(axis=1)):
        columns = np.flatnonzero(labels[row] == 0)
        first, last = columns.min(), columns.max()
        if first > 40 and last < labels.shape[1] - 40:
            left_of.append(~np.isfinite(measured[row, first - 6:first - 1]))
            right_of.append(~np.isfinite(measured[row, last + 2:last + 7]))
    assert len(left_of) > 50
    assert np.mean(left_of) > 0.8 and np.mean(right_of) < 0.2


def test_a_hand_held_camera_within_the_profile_ranges() -> None:
    rng = np.random.default_rng(3)
    cameras = [KINECT_V1_REALISTIC.hand_held_camera(rng) for _ in range(300)]
    pitch = np.array([c["pitch_deg"] for c in cameras])
    roll = np.array([c["roll_deg"] for c in cameras])
    height = np.array([c["height"] for c in cameras])
    assert pitch.min() >= 0.0 and pitch.max() <= 35.0 and pitch.max() > 30.0
    assert np.abs(roll).max() <= 8.0 and roll.min() < -5.0 and roll.max() > 5.0
    assert height.min() >= 0.8 and height.max() <= 1.8 and height.max() - height.min() > 0.8
    views = synth.render_training_views("officeChair", 4, seed=11, sensor="realistic")
    for view in views:
        assert 0.0 <= view.camera.pitch_deg <= 35.0 and abs(view.camera.roll_deg) <= 8.0
        assert 0.8 <= view.camera.height <= 1.8
        assert len(view.points) >= 150
    again = synth.render_training_views("officeChair", 4, seed=11, sensor="realistic")
    assert all(np.array_equal(a.points, b.points) for a, b in zip(views, again, strict=True))


def test_clutter_is_labelled_and_never_furniture() -> None:
    layout = {**FURNISHED, "clutter": [{"kind": "backpack", "x": 0.0, "z": 1.6, "yaw_deg": 0.0, "seed": 1},
                                       {"kind": "legs", "x": 1.0, "z": 3.0, "yaw_deg": 90.0, "seed": 2}]}
    rendered = synth.render_scene(layout, seed=0)  # a layout's own clutter renders without a profile too
    assert [c["kind"] for c in rendered.clutter] == ["backpack", "legs"]
    assert {c["category"] for c in rendered.clutter} == {"clutter"}
    assert [o["category"] for o in rendered.objects] == ["armChair", "rubbishBin"]
    clutter_points = rendered.points[rendered.labels == LABEL_CLUTTER]
    assert len(clutter_points) > 500
    floor_frame = clutter_points @ rendered.camera_to_floor[:3, :3].T
    assert np.abs(np.median(floor_frame[:, 2]) - 1.6) < 1.0
    # A profile scatters its own clutter, away from the furniture, and labels it the same way.
    kinds = []
    for seed in range(6):
        scattered = synth.render_scene(FURNISHED, seed=seed, sensor="realistic")
        assert len(scattered.objects) == 2
        for thing in scattered.clutter:
            kinds.append(thing["kind"])
            for furniture in scattered.objects:
                gap = np.hypot(thing["centre"][0] - furniture["centre"][0], thing["centre"][2] - furniture["centre"][2])
                assert gap > 0.35
        assert ((scattered.labels == LABEL_CLUTTER).any()) == bool(scattered.clutter) or not any(
            np.isfinite(scattered.points[:, 2]))
    assert len(kinds) >= 4
    for kind in CLUTTER_KINDS:
        vertices = np.asarray(clutter_mesh(kind, 0).vertices)
        size = vertices.max(axis=0) - vertices.min(axis=0)
        assert 0.1 < size[1] < 1.9
    with pytest.raises(ValueError, match="unknown clutter kind"):
        clutter_mesh("sofa", 0)
    assert scatter_clutter(np.random.default_rng(0), 3, []) == scatter_clutter(np.random.default_rng(0), 3, [])


@pytest.mark.skipif(not REFERENCE.is_dir(), reason="no reference captures")
def test_the_realistic_kinect_v1_frame_looks_like_real_kinect_v1_frames() -> None:
    """Against the organised Kinect v1 captures of the reference: the share of missing pixels within the
    real frames' range widened by a third, the same quantisation step at 3-4 m, flying pixels per edge
    pixel of the same order."""
    from qsn3d.perception.cloud_io import read_cloud

    real = []
    for name in ("pcl_office1_kinect_officechair_desk_bin.pcd", "pcl_kinect_officechair_drawers_bottles_floor.pcd"):
        cloud = read_cloud(REFERENCE / name, max_points=10**7)
        real.append(depth_statistics(cloud.points[:, 2].reshape(cloud.height, cloud.width)))
    layout = {**FURNISHED, "camera": {"height": 1.3, "pitch_deg": 10.0, "roll_deg": 1.0}}
    rendered = synth.render_scene(layout, seed=3, sensor="realistic")
    mine = depth_statistics(image(rendered, rendered.points[:, 2]))
    low, high = min(r["missing"] for r in real), max(r["missing"] for r in real)
    assert 0.75 * low <= mine["missing"] <= 1.33 * high
    assert mine["band_step_m"] == pytest.approx(real[0]["band_step_m"], rel=0.1)
    assert mine["floating_per_edge"] <= 3 * max(r["floating_per_edge"] for r in real)
    assert mine["floating_per_edge"] > 0
