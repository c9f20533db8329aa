"""Ground truth of layouts, without rendering, in the scene format of perceived objects; and scenes back
to layouts."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from qsn3d.perception.synth.furniture import FURNITURE, furniture_mesh
from qsn3d.perception.synth.meshes import Mesh
from qsn3d.perception.synth.poses import DEFAULT_CAMERA, Camera, facing_from_yaw, object_to_floor, yaw_from_facing
from qsn3d.perception.synth.sensor import CX, CY, FX, FY, HEIGHT, MAX_RANGE, MIN_RANGE, WIDTH


def ground_truth(
    category: str, mesh_local: Mesh, x: float, z: float, yaw_deg: float, camera_height: float, index: int
) -> dict[str, Any]:
    """Scene-format ground truth of one object placed on the floor."""
    vertices = np.asarray(mesh_local.vertices)
    low, high = vertices.min(axis=0), vertices.max(axis=0)
    centre_local = np.append((low + high) / 2, 1.0)
    centre = object_to_floor(x, z, yaw_deg, camera_height) @ centre_local
    facing = facing_from_yaw(yaw_deg) if FURNITURE[category].has_front else None
    return {
        "id": f"object_{index}",
        "category": category,
        "confidence": 1.0,
        "centre": [round(float(c), 4) for c in centre[:3]],
        "size": [round(float(high[0] - low[0]), 4), round(float(high[1]), 4), round(float(high[2] - low[2]), 4)],
        "facing": None if facing is None else [round(float(f), 6) for f in facing],
    }


def layout_truth(layout: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The ground truth of a layout without rendering it."""
    camera = Camera.from_layout(layout.get("camera"))
    return [
        ground_truth(
            item["category"],
            furniture_mesh(item["category"], int(item.get("seed", index)), bool(item.get("variety", False))),
            float(item["x"]),
            float(item["z"]),
            float(item.get("yaw_deg", 0.0)),
            camera.height,
            index,
        )
        for index, item in enumerate(layout.get("objects", []))
    ]


def box_corners(truth: Mapping[str, Any]) -> np.ndarray:
    """(8,3) corners, in the floor frame, of a ground-truth object's oriented bounding box."""
    width, height, depth = truth["size"]
    facing = truth["facing"]
    yaw = 0.0 if facing is None else yaw_from_facing(facing)
    centre = np.asarray(truth["centre"], dtype=float)
    front = facing_from_yaw(yaw)
    side = np.cross([0.0, -1.0, 0.0], front)
    signs = np.array([[sx, sy, sz] for sx in (-0.5, 0.5) for sy in (-0.5, 0.5) for sz in (-0.5, 0.5)])
    return centre + signs[:, :1] * width * side + signs[:, 1:2] * height * np.array([0.0, 1.0, 0.0]) + signs[
        :, 2:
    ] * depth * front


def in_view(truth: Mapping[str, Any], camera: Camera, margin: int = 5) -> bool:
    """Whether a ground-truth object's whole bounding box is inside the image, within sensor range."""
    corners = box_corners(truth) @ camera.camera_to_floor[:3, :3]  # floor → camera (rotation inverse)
    if (corners[:, 2] < MIN_RANGE).any() or (np.linalg.norm(corners, axis=1) > MAX_RANGE).any():
        return False
    u = FX * corners[:, 0] / corners[:, 2] + CX
    v = FY * corners[:, 1] / corners[:, 2] + CY
    return bool(((u >= margin) & (u < WIDTH - margin) & (v >= margin) & (v < HEIGHT - margin)).all())


def layout_from_scene(
    scene: Mapping[str, Any], camera: Mapping[str, float] | None = None, walls: Any = False
) -> dict[str, Any]:
    """A layout that re-creates a scene-format scene (``{"objects": [...]}`` or a bare list).

    Object centres give the footprint position (x, z); ``facing`` gives the yaw (``None``: yaw 0);
    each object's seed is its index.  The camera comes from ``camera``, else the scene's
    ``"camera"`` entry, else the default camera (1 m high, pitched 15° down).
    """
    objects = scene if isinstance(scene, Sequence) else scene.get("objects", [])
    if camera is None and isinstance(scene, Mapping):
        camera = scene.get("camera")
    layout_objects = []
    for index, item in enumerate(objects):
        category = item["category"]
        if category not in FURNITURE:
            raise ValueError(f"object {item.get('id', index)!r} has unknown category {category!r}")
        centre = item["centre"]
        facing = item.get("facing")
        yaw = 0.0 if facing is None else yaw_from_facing(facing)
        layout_objects.append(
            {"category": category, "x": float(centre[0]), "z": float(centre[2]), "yaw_deg": yaw, "seed": index}
        )
    return {"camera": {**DEFAULT_CAMERA, **(camera or {})}, "walls": walls, "objects": layout_objects}
