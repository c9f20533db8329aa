"""Ray casting: one ray per pixel from the camera into meshes placed in the observer floor frame."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import open3d as o3d
from qsn3d.perception.synth.meshes import Mesh
from qsn3d.perception.synth.poses import Camera, camera_to_floor_rotation
from qsn3d.perception.synth.sensor import MAX_RANGE, MIN_RANGE, kinect_depth, pixel_rays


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


def raycast(
    meshes: Sequence[Mesh], camera: Camera, rng: np.random.Generator, noise: bool = True
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cast one ray per pixel into ``meshes`` (floor frame); returns camera points, mesh index and the
    cosine of each ray's incidence on the surface it hit."""
    scene, lookup = ray_scene(meshes)
    directions_camera = pixel_rays()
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
    if noise:
        depth = kinect_depth(np.where(hit, depth, np.inf), cos_incidence, rng)
    else:
        depth = np.where(hit & (depth >= MIN_RANGE) & (depth <= MAX_RANGE), depth, np.nan)
    points = directions_camera * depth[:, None]
    return points, mesh_index, cos_incidence
