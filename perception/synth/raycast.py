"""Ray casting: one ray per pixel from the camera into meshes placed in the observer floor frame."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import open3d as o3d
from qsn3d.perception.synth.meshes import Mesh
from qsn3d.perception.synth.poses import Camera, camera_to_floor_rotation
from qsn3d.perception.synth.sensor import (
    MAX_RANGE,
    MIN_RANGE,
    SensorProfile,
    kinect_depth,
    pixel_rays,
    profile_rays,
    realistic_depth,
)


def ray_scene(meshes: Sequence[Mesh]) -> tuple[o3d.t.geometry.RaycastingScene, np.ndarray]:
    """A ray-casting scene of ``meshes``, and the table from Open3D's geometry ids to mesh indices (its
    last entry, -1, is where a missing hit's id is clipped to)."""
    scene = o3d.t.geometry.RaycastingScene()
    ids = [scene.add_triangles(o3d.t.geometry.TriangleMesh.from_legacy(mesh)) for mesh in meshes]
    lookup = np.full(max(ids) + 2, -1, dtype=np.int64)
    lookup[np.asarray(ids)] = np.arange(len(meshes))
    return scene, lookup


def camera_rays(directions_camera: np.ndarray, camera: Camera) -> tuple[np.ndarray, o3d.core.Tensor]:
    """Camera-frame ray directions turned into the floor frame, and the rays (from the camera at the
    origin) as Open3D wants them."""
    rotation = camera_to_floor_rotation(camera.pitch_deg, camera.roll_deg)
    directions_floor = directions_camera @ np.ascontiguousarray(rotation.T)
    rays = np.concatenate([np.zeros_like(directions_floor), directions_floor], axis=1).astype(np.float32)
    return directions_floor, o3d.core.Tensor(rays)


def _pixel_flags(meshes: Sequence[Mesh], flags: Sequence[np.ndarray | bool] | None, mesh_index: np.ndarray,
                 triangle: np.ndarray) -> np.ndarray:
    """Each pixel's flag from per-mesh flags (a bool or one per triangle); False where no mesh was hit."""
    if flags is None:
        return np.zeros(mesh_index.shape, dtype=bool)
    per_triangle = [np.broadcast_to(np.asarray(flag, dtype=bool), (len(mesh.triangles),))
                    for mesh, flag in zip(meshes, flags, strict=True)]
    offsets = np.concatenate([[0], np.cumsum([len(f) for f in per_triangle])])
    table = np.concatenate([*per_triangle, [False]])
    hit = mesh_index >= 0
    return np.where(hit, table[np.where(hit, offsets[np.maximum(mesh_index, 0)] + triangle, -1)], False)


def raycast(
    meshes: Sequence[Mesh],
    camera: Camera,
    rng: np.random.Generator,
    noise: bool = True,
    *,
    sensor: SensorProfile | None = None,
    luminance: np.ndarray | None = None,
    shiny: Sequence[np.ndarray | bool] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cast one ray per pixel into ``meshes`` (floor frame); returns camera points, mesh index and the
    cosine of each ray's incidence on the surface it hit.  With a ``sensor`` profile (and ``noise``), its
    pixels and its depth model (:func:`.sensor.realistic_depth`), given each mesh's albedo ``luminance``
    and ``shiny`` flag (a bool, or one per triangle); without, the default Kinect v1 frame."""
    scene, lookup = ray_scene(meshes)
    directions_camera = pixel_rays() if sensor is None else profile_rays(sensor.intrinsics)
    directions_floor, rays = camera_rays(directions_camera, camera)
    hits = scene.cast_rays(rays)
    depth = hits["t_hit"].numpy().astype(np.float64)
    hit_ids = hits["geometry_ids"].numpy().astype(np.int64)
    normals = hits["primitive_normals"].numpy().astype(np.float64)
    hit = np.isfinite(depth)
    mesh_index = np.full(depth.shape, -1, dtype=np.int64)
    mesh_index[hit] = lookup[hit_ids[hit]]
    cos_incidence = np.abs(np.einsum("ij,ij->i", normals, directions_floor)) / np.linalg.norm(
        directions_floor, axis=1
    )
    if noise and sensor is not None:
        per_mesh_luminance = np.append(np.ones(len(meshes)) if luminance is None else luminance, 1.0)
        triangle = hits["primitive_ids"].numpy().astype(np.int64)
        depth = realistic_depth(np.where(hit, depth, np.inf), cos_incidence, per_mesh_luminance[mesh_index],
                                _pixel_flags(meshes, shiny, mesh_index, triangle), rng, sensor)
    elif noise:
        depth = kinect_depth(np.where(hit, depth, np.inf), cos_incidence, rng)
    else:
        low, high = (MIN_RANGE, MAX_RANGE) if sensor is None else (sensor.min_range, sensor.max_range)
        depth = np.where(hit & (depth >= low) & (depth <= high), depth, np.nan)
    points = directions_camera * depth[:, None]
    return points, mesh_index, cos_incidence
