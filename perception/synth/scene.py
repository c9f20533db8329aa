"""A layout rendered as one organised Kinect frame: its furniture placed on the floor of a room with walls,
ray-cast through the sensor model, with ground truth and per-pixel labels."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from qsn3d.perception.camera import KINECT_V1, CameraIntrinsics
from qsn3d.perception.synth.clutter import clutter_colour, placed_clutter, scatter_clutter
from qsn3d.perception.synth.colour import object_colour, room_colours, shaded
from qsn3d.perception.synth.furniture import furniture_mesh
from qsn3d.perception.synth.meshes import Mesh, box
from qsn3d.perception.synth.poses import Camera, object_to_floor
from qsn3d.perception.synth.raycast import camera_rays, ray_scene, raycast
from qsn3d.perception.synth.sensor import HEIGHT, WIDTH, SensorProfile, pixel_rays, sensor_profile
from qsn3d.perception.synth.truth import ground_truth

DEFAULT_WALLS: tuple[dict[str, Any], ...] = (
    {"side": "back", "distance": 4.2},
    {"side": "left", "distance": 2.2},
)
WALL_HEIGHT = 2.6

# Labels of the per-pixel ``labels`` array besides object indices.
LABEL_FLOOR, LABEL_WALL, LABEL_NONE = -1, -2, -3
LABEL_CLUTTER = -4  # things on the floor that are not furniture (:mod:`.clutter`)


@dataclass(frozen=True)
class RenderedScene:
    """A rendered frame and everything known about it."""

    points: np.ndarray  # (480*640, 3) camera coordinates, NaN where the sensor has no return
    objects: list[dict[str, Any]]  # ground truth, scene format, observer floor frame
    labels: np.ndarray  # (480*640,) object index, or LABEL_FLOOR / LABEL_WALL / LABEL_NONE
    camera: Camera
    colours: np.ndarray | None = None  # (480*640, 3) uint8 RGB of the registered colour image, 0 where no return
    clutter: list[dict[str, Any]] = field(default_factory=list)  # ground truth of the clutter (not furniture)
    intrinsics: CameraIntrinsics = KINECT_V1  # the pixels of points, labels and colours (a sensor profile's)

    @property
    def camera_to_floor(self) -> np.ndarray:
        return self.camera.camera_to_floor


def _floor_and_walls(camera_height: float, walls: Sequence[Mapping[str, Any]]) -> tuple[Mesh, list[Mesh]]:
    """The floor (top face at y = camera height) and vertical walls, built in the floor frame."""
    x_min, x_max, z_max = -8.0, 8.0, 10.0
    wall_centre_y = camera_height - WALL_HEIGHT / 2
    wall_meshes = []
    for wall in walls:
        side, distance = wall["side"], float(wall["distance"])
        if side == "back":
            z_max = min(z_max, distance)
            wall_meshes.append(box((16.0, WALL_HEIGHT, 0.05), (0.0, wall_centre_y, distance + 0.025)))
        elif side in ("left", "right"):
            sign = -1.0 if side == "left" else 1.0
            wall_meshes.append(box((0.05, WALL_HEIGHT, 20.0), (sign * (distance + 0.025), wall_centre_y, 0.0)))
            if side == "left":
                x_min = max(x_min, -distance)
            else:
                x_max = min(x_max, distance)
        else:
            raise ValueError(f"unknown wall side {side!r}; expected 'back', 'left' or 'right'")
    floor = box((x_max - x_min, 0.02, z_max + 2.0), ((x_max + x_min) / 2, camera_height + 0.01, z_max / 2 - 1.0))
    return floor, wall_meshes


def _walls_of(layout: Mapping[str, Any]) -> list[Mapping[str, Any]]:
    walls = layout.get("walls", False)
    if walls is True:
        return list(DEFAULT_WALLS)
    if walls is False or walls is None:
        return []
    return list(walls)


def placed_objects(layout: Mapping[str, Any], camera: Camera) -> tuple[list[Mesh], list[dict[str, Any]]]:
    """The layout's furniture meshes in the floor frame, and their ground truth."""
    meshes: list[Mesh] = []
    objects = []
    for index, spec in enumerate(layout.get("objects", [])):
        category = spec["category"]
        x, z = float(spec["x"]), float(spec["z"])
        yaw = float(spec.get("yaw_deg", 0.0))
        local = furniture_mesh(category, int(spec.get("seed", index)), bool(spec.get("variety", False)))
        objects.append(ground_truth(category, local, x, z, yaw, camera.height, index))
        placed = Mesh(local)
        placed.transform(object_to_floor(x, z, yaw, camera.height))
        meshes.append(placed)
    return meshes, objects


def object_visibility(layout: Mapping[str, Any], step: int = 2) -> list[float]:
    """For each object of a layout, the share of the pixels whose rays cross it that see it first: 1.0
    when nothing stands in front of it, 0.0 when it is hidden or outside the image.  Noise-free geometry,
    one ray every ``step`` pixels each way through the furniture alone (the floor and the walls bound the
    room, so they hide no furniture); what the frame cuts off does not count as hidden."""
    camera = Camera.from_layout(layout.get("camera"))
    meshes, _ = placed_objects(layout, camera)
    if not meshes:
        return []
    scene, lookup = ray_scene(meshes)
    _, rays = camera_rays(pixel_rays().reshape(HEIGHT, WIDTH, 3)[::step, ::step].reshape(-1, 3), camera)
    first = scene.cast_rays(rays)["geometry_ids"].numpy().astype(np.int64)
    seen = np.bincount(lookup[np.minimum(first, len(lookup) - 1)] + 1, minlength=len(meshes) + 1)[1:]
    crossings = scene.list_intersections(rays)
    pairs = np.unique(crossings["ray_ids"].numpy().astype(np.int64) * len(lookup)
                      + crossings["geometry_ids"].numpy().astype(np.int64))
    crossed = np.bincount(lookup[pairs % len(lookup)], minlength=len(meshes))
    return [round(float(a) / float(b), 4) if b else 0.0 for a, b in zip(seen, crossed, strict=True)]


MATERIALS = ("dark", "shiny", "matte", "metal-frame")


def thin_parts(mesh: Mesh, thickness: float = 0.07) -> np.ndarray:
    """One flag per triangle: whether its part (a connected piece of the mesh) is thin, its two smaller
    principal extents under ``thickness`` m: legs, columns, the arms of a five-star base, frames."""
    parts = np.asarray(mesh.cluster_connected_triangles()[0])
    triangles, vertices = np.asarray(mesh.triangles), np.asarray(mesh.vertices)
    thin = np.zeros(parts.max() + 1 if parts.size else 0, dtype=bool)
    for part in range(thin.size):
        corners = vertices[np.unique(triangles[parts == part])]
        centred = corners - corners.mean(axis=0)
        axes = np.linalg.svd(centred, full_matrices=False)[2] if len(corners) > 2 else np.eye(3)
        extents = np.sort(np.ptp(centred @ axes.T, axis=0))
        thin[part] = len(extents) == 3 and extents[1] < thickness
    return thin[parts]


def _materials(layout: Mapping[str, Any], meshes: Sequence[Mesh], albedo: np.ndarray, profile: SensorProfile,
               seed: int) -> tuple[np.ndarray, list[np.ndarray | bool]]:
    """Each mesh's albedo luminance and shiny flags (per mesh, or per triangle) for a sensor profile: an
    object's ``"material"`` (``"dark"``: luminance 0.03 whatever its colour; ``"shiny"``; ``"matte"``;
    ``"metal-frame"``: its thin parts shiny, :func:`thin_parts`), else shiny, or with a metal frame, with
    the profile's shares (two draws per object from the frame's seed); clutter, floor and walls matte."""
    n_objects = len(meshes)
    luminance = albedo @ np.array([0.2126, 0.7152, 0.0722])
    draws = np.random.default_rng([seed, 0x5A1])
    drawn = draws.random(n_objects) < profile.shiny_share
    framed = draws.random(n_objects) < profile.metal_frame_share
    shiny: list[np.ndarray | bool] = [False] * len(albedo)
    for index, spec in enumerate(layout.get("objects", [])):
        material = spec.get("material")
        if material not in (None, *MATERIALS):
            raise ValueError(f"an object's material is one of {', '.join(MATERIALS)}, got {material!r}")
        if material == "shiny" or (material is None and drawn[index]):
            shiny[index] = True
        elif material == "metal-frame" or (material is None and framed[index]):
            shiny[index] = thin_parts(meshes[index])
        if material == "dark":
            luminance[index] = min(luminance[index], 0.03)
    return luminance, shiny


def render_scene(layout: Mapping[str, Any], seed: int, noise: bool = True,
                 sensor: str | SensorProfile | None = None) -> RenderedScene:
    """Render a layout as one organised 640×480 Kinect frame, with ground truth and pixel labels.

    ``sensor`` (opt in; :data:`.sensor.PROFILES`: ``"realistic"``, ``"kinect-v1"``, ``"kinect-v2"``,
    ``"realsense-d435"``, or a :class:`.sensor.SensorProfile`) renders through that sensor's pixels and
    depth model instead (missing depth on dark and shiny surfaces and at edges, flying pixels, the
    emitter's shadow, quantisation) and scatters its share of clutter on the floor (drawn from the seed,
    labelled ``LABEL_CLUTTER``, listed in ``clutter``, never in ``objects``).  The layout's camera stays as
    given (:meth:`.sensor.SensorProfile.hand_held_camera` draws a hand-held one).  A layout's own
    ``"clutter"`` list is rendered with or without a profile.  Without ``sensor`` the frame is the default
    one, bit for bit."""
    profile = sensor_profile(sensor)
    camera = Camera.from_layout(layout.get("camera"))
    floor, walls = _floor_and_walls(camera.height, _walls_of(layout))
    meshes, objects = placed_objects(layout, camera)
    clutter_specs = list(layout.get("clutter", []))
    if profile is not None:
        clutter_rng = np.random.default_rng([seed, 0xC1A77E])
        count = int(clutter_rng.integers(profile.clutter[0], profile.clutter[1] + 1))
        pixels = profile.intrinsics
        half_fov_tan = 0.9 * min(pixels.cx, pixels.width - pixels.cx) / pixels.fx
        clutter_specs += scatter_clutter(clutter_rng, count, objects, half_fov_tan=half_fov_tan)
    clutter_meshes, clutter_truth = placed_clutter(clutter_specs, camera.height)
    n_objects, n_clutter = len(meshes), len(clutter_meshes)
    albedo = np.vstack([
        *[object_colour(spec["category"], int(spec.get("seed", index)), spec.get("colour"))
          for index, spec in enumerate(layout.get("objects", []))],
        *[clutter_colour(spec["kind"], int(spec.get("seed", index))) for index, spec in enumerate(clutter_specs)],
        *room_colours(len(walls), seed),
    ])
    everything = [*meshes, *clutter_meshes, floor, *walls]
    if profile is None:
        points, mesh_index, cos_incidence = raycast(everything, camera, np.random.default_rng(seed), noise)
    else:
        luminance, shiny = _materials(layout, meshes, albedo, profile, seed)
        points, mesh_index, cos_incidence = raycast(everything, camera, np.random.default_rng(seed), noise,
                                                    sensor=profile, luminance=luminance, shiny=shiny)
    first_room = n_objects + n_clutter
    labels = np.where(
        mesh_index < 0,
        LABEL_NONE,
        np.where(mesh_index < n_objects, mesh_index,
                 np.where(mesh_index < first_room, LABEL_CLUTTER,
                          np.where(mesh_index == first_room, LABEL_FLOOR, LABEL_WALL))),
    )
    labels = np.where(np.isfinite(points[:, 0]), labels, LABEL_NONE)
    colours = shaded(albedo, mesh_index, cos_incidence, np.random.default_rng([seed, 0xC010]), noise)
    colours[labels == LABEL_NONE] = 0
    return RenderedScene(points=points, objects=objects, labels=labels, camera=camera, colours=colours,
                         clutter=clutter_truth, intrinsics=KINECT_V1 if profile is None else profile.intrinsics)


def render_layout(layout: Mapping[str, Any], seed: int) -> tuple[np.ndarray, list[dict[str, Any]]]:
    """``(points, ground_truth_objects)``: an organised (480*640, 3) camera-frame cloud with NaN for
    missing returns, and the scene-format ground truth in the observer floor frame."""
    rendered = render_scene(layout, seed)
    return rendered.points, rendered.objects
