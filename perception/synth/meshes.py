"""Mesh parts of the synthetic furniture, built in an object's local frame: origin on the floor at the
footprint centre, +y up, +z the object's front, x = y × z."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import open3d as o3d

Mesh = o3d.geometry.TriangleMesh


def box(size: Sequence[float], centre: Sequence[float], tilt_x_deg: float = 0.0) -> Mesh:
    """An axis-aligned box of ``size`` (x, y, z) centred at ``centre``, optionally tilted about x
    around its bottom edge (negative tilt leans the top backwards, towards −z)."""
    mesh = Mesh.create_box(*size)
    mesh.translate(-0.5 * np.asarray(size, dtype=float))
    if tilt_x_deg:
        pivot = np.array([0.0, -0.5 * size[1], 0.0])
        rotation = mesh.get_rotation_matrix_from_xyz((math.radians(tilt_x_deg), 0.0, 0.0))
        mesh.rotate(rotation, center=pivot)
    mesh.translate(np.asarray(centre, dtype=float))
    return mesh


def cylinder(radius: float, height: float, base: Sequence[float], resolution: int = 24) -> Mesh:
    """A closed vertical cylinder standing on ``base`` (x, y, z of the bottom centre)."""
    mesh = Mesh.create_cylinder(radius=radius, height=height, resolution=resolution, split=1)
    mesh.rotate(mesh.get_rotation_matrix_from_xyz((-math.pi / 2, 0.0, 0.0)), center=(0.0, 0.0, 0.0))
    mesh.translate(np.asarray(base, dtype=float) + np.array([0.0, height / 2, 0.0]))
    return mesh


def frustum_wall(radius_bottom: float, radius_top: float, height: float, resolution: int = 48) -> Mesh:
    """The open lateral surface of a vertical truncated cone standing on the origin (no caps)."""
    angles = np.linspace(0.0, 2 * np.pi, resolution, endpoint=False)
    ring = np.stack([np.cos(angles), np.zeros_like(angles), np.sin(angles)], axis=1)
    vertices = np.concatenate([ring * radius_bottom, ring * radius_top + [0.0, height, 0.0]])
    i = np.arange(resolution)
    j = (i + 1) % resolution
    triangles = np.concatenate([np.stack([i, j, i + resolution], 1), np.stack([j, j + resolution, i + resolution], 1)])
    return Mesh(o3d.utility.Vector3dVector(vertices), o3d.utility.Vector3iVector(triangles))


def disc(radius: float, y: float, resolution: int = 48) -> Mesh:
    angles = np.linspace(0.0, 2 * np.pi, resolution, endpoint=False)
    vertices = np.concatenate(
        [[[0.0, y, 0.0]], np.stack([radius * np.cos(angles), np.full(resolution, y), radius * np.sin(angles)], 1)]
    )
    i = np.arange(resolution)
    triangles = np.stack([np.zeros(resolution, dtype=int), 1 + (i + 1) % resolution, 1 + i], 1)
    return Mesh(o3d.utility.Vector3dVector(vertices), o3d.utility.Vector3iVector(triangles))


def combine(parts: Sequence[Mesh]) -> Mesh:
    mesh = Mesh()
    for part in parts:
        mesh += part
    return mesh


def legs(half_x: float, half_z: float, top: float, thickness: float, round_legs: bool) -> list[Mesh]:
    """Four vertical legs from the floor to ``top`` at (±half_x, ±half_z)."""
    parts = []
    for sx in (-1, 1):
        for sz in (-1, 1):
            if round_legs:
                parts.append(cylinder(thickness / 2, top, (sx * half_x, 0.0, sz * half_z), resolution=12))
            else:
                parts.append(box((thickness, top, thickness), (sx * half_x, top / 2, sz * half_z)))
    return parts


def open_box(width: float, depth: float, height: float, wall: float) -> list[Mesh]:
    """Four thin walls and a bottom of a box open at the top, standing on the origin (a square bin)."""
    return [
        box((width, wall, depth), (0.0, wall / 2, 0.0)),
        *[box((width, height, wall), (0.0, height / 2, side * (depth - wall) / 2)) for side in (-1, 1)],
        *[box((wall, height, depth - 2 * wall), (side * (width - wall) / 2, height / 2, 0.0)) for side in (-1, 1)],
    ]


def castors(radius: float, count: int, start_angle: float, wheel: float = 0.025) -> list[Mesh]:
    """``count`` small wheels on the floor, evenly spaced on a circle of ``radius`` (an office chair's star,
    a drawer pedestal's corners), each a short cylinder standing on the floor."""
    parts = []
    for k in range(count):
        angle = start_angle + 2 * math.pi * k / count
        parts.append(cylinder(wheel, 2 * wheel, (radius * math.sin(angle), 0.0, radius * math.cos(angle)),
                              resolution=10))
    return parts


def centred(mesh: Mesh) -> Mesh:
    """``mesh`` moved along x and z so that its footprint's bounding box is centred on the origin (a model
    built from one corner, or asymmetric like a corner sofa, still has its origin at the footprint centre)."""
    vertices = np.asarray(mesh.vertices)
    low, high = vertices.min(axis=0), vertices.max(axis=0)
    mesh.translate((-(low[0] + high[0]) / 2, 0.0, -(low[2] + high[2]) / 2))
    return mesh
