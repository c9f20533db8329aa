"""Random rooms with known ground truth, and matching perceived objects to it.

Evaluation (:mod:`server.evaluation`) and the scene views of training
(:func:`perception.training.render_scene_views`) both render random rooms of 2-5 pieces of furniture
(:func:`random_layout`, then :func:`perception.synth.render_scene`) and pair what perception found with
what is there (:func:`match`: Hungarian assignment on the floor distance of centres). The two never share
an instance: furniture instances for training are drawn with seeds below ``TRAINING_SEED_LIMIT`` (2**31),
for evaluation at or above it.

:func:`random_room` renders the rooms of the bundled model's training beyond the paper's (the furniture of
ordinary rooms too, sizes from a bed to a bin, big pieces often square to the walls or against them);
evaluation keeps :func:`random_layout`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

__all__ = ["TRAINING_SEED_LIMIT", "match", "random_layout", "random_room"]

TRAINING_SEED_LIMIT = 2**31


def random_layout(rng: np.random.Generator, min_objects: int = 2, max_objects: int = 5,
                  instance_seeds: tuple[int, int] = (TRAINING_SEED_LIMIT, 2**32)) -> dict[str, Any]:
    """A random room layout: 2-5 objects at least 1 m apart, 1.4-3.9 m ahead, within the field of view;
    furniture instances drawn with seeds in ``instance_seeds`` (evaluation: at or above 2**31)."""
    from qsn3d.perception import synth  # open3d: only when a room is rendered

    count = int(rng.integers(min_objects, max_objects + 1))
    objects: list[dict[str, Any]] = []
    attempts = 0
    while len(objects) < count and attempts < 500:
        attempts += 1
        z = rng.uniform(1.4, 3.9)
        x = rng.uniform(-1.0, 1.0) * min(1.5, 0.45 * z)  # inside the 58-degree field of view
        if any(math.hypot(x - o["x"], z - o["z"]) < 1.0 for o in objects):
            continue
        objects.append({"category": str(rng.choice(synth.CATEGORIES)), "x": round(float(x), 3),
                        "z": round(float(z), 3), "yaw_deg": round(float(rng.uniform(-180.0, 180.0)), 1),
                        "seed": int(rng.integers(*instance_seeds))})
    camera = {"height": round(float(rng.uniform(0.8, 1.3)), 3), "pitch_deg": round(float(rng.uniform(8.0, 25.0)), 1),
              "roll_deg": round(float(rng.uniform(-3.0, 3.0)), 1)}
    return {"camera": camera, "walls": True, "objects": objects}


def _footprint(x: float, z: float, yaw_deg: float, half: tuple[float, float]) -> np.ndarray:
    """(4, 2) floor (x, z) corners of a footprint of half-extents ``half`` (across, along the front)
    centred at (x, z) and turned by ``yaw_deg`` (the layouts' yaw: 0 faces the observer)."""
    yaw = math.radians(yaw_deg)
    front = np.array([math.sin(yaw), -math.cos(yaw)])
    side = np.array([-front[1], front[0]])
    signs = np.array([[-1, -1], [-1, 1], [1, 1], [1, -1]], dtype=float)
    return np.array([x, z]) + signs[:, :1] * half[0] * side + signs[:, 1:] * half[1] * front


def _apart(a: np.ndarray, b: np.ndarray, gap: float) -> bool:
    """Whether two convex footprints are at least ``gap`` apart along some edge normal (separating axes)."""
    for shape in (a, b):
        for k in range(len(shape)):
            edge = shape[(k + 1) % len(shape)] - shape[k]
            normal = np.array([-edge[1], edge[0]]) / max(1e-9, float(np.hypot(*edge)))
            pa, pb = a @ normal, b @ normal
            if pa.min() - pb.max() >= gap or pb.min() - pa.max() >= gap:
                return True
    return False


# Pieces that usually stand square to a room's walls, and often against one.
_ALONG_WALLS = ("sofa", "bed", "cabinet", "desk", "diningTable")


def random_room(rng: np.random.Generator, categories: Sequence[str], *, variety: bool = True,
                camera: Mapping[str, float] | None = None, min_objects: int = 2, max_objects: int = 5,
                instance_seeds: tuple[int, int] = (0, TRAINING_SEED_LIMIT)) -> dict[str, Any]:
    """A random room for training: 2-5 pieces of ``categories`` (instances with ``variety``, seeds in
    ``instance_seeds``: training's, below 2**31) whose footprints keep 0.15 m apart, 1.2-4.5 m ahead and in
    view; sofas, beds, cabinets, desks and dining tables mostly square to the walls, some against the back
    wall; walls behind and beside the furniture (0.05-1.2 m behind the farthest piece).  ``camera``: the
    layout's camera (e.g. a sensor profile's hand-held one), else one as :func:`random_layout` draws."""
    from qsn3d.perception import synth  # open3d: only when a room is rendered

    count = int(rng.integers(min_objects, max_objects + 1))
    objects: list[dict[str, Any]] = []
    shapes: list[np.ndarray] = []
    attempts = 0
    while len(objects) < count and attempts < 200:
        attempts += 1
        category = str(rng.choice(list(categories)))
        seed = int(rng.integers(*instance_seeds))
        vertices = np.asarray(synth.furniture_mesh(category, seed, variety).vertices)
        half = (float(np.ptp(vertices[:, 0])) / 2, float(np.ptp(vertices[:, 2])) / 2)
        square = category in _ALONG_WALLS and rng.random() < 0.7
        yaw = float(rng.choice([0.0, 90.0, -90.0, 180.0]) + rng.uniform(-8.0, 8.0)) if square \
            else float(rng.uniform(-180.0, 180.0))
        z = float(rng.uniform(1.2, 4.5))
        x = float(rng.uniform(-1.0, 1.0) * min(1.8, 0.45 * z))
        shape = _footprint(x, z, yaw, half)
        if not all(_apart(shape, other, 0.15) for other in shapes):
            continue
        objects.append({"category": category, "x": round(x, 3), "z": round(z, 3), "yaw_deg": round(yaw, 1),
                        "seed": seed, "variety": variety})
        shapes.append(shape)
    if camera is None:
        camera = {"height": round(float(rng.uniform(0.8, 1.3)), 3),
                  "pitch_deg": round(float(rng.uniform(8.0, 25.0)), 1),
                  "roll_deg": round(float(rng.uniform(-3.0, 3.0)), 1)}
    corners = np.vstack(shapes) if shapes else np.zeros((1, 2))
    back = float(corners[:, 1].max()) + float(rng.uniform(0.05, 1.2))
    if objects and rng.random() < 0.4:  # the farthest big piece against the back wall
        far = max(range(len(objects)), key=lambda i: float(shapes[i][:, 1].max()))
        if objects[far]["category"] in _ALONG_WALLS:
            back = float(shapes[far][:, 1].max()) + 0.02
    walls = [{"side": "back", "distance": round(max(2.5, back), 3)}]
    for side, sign in (("left", -1.0), ("right", 1.0)):
        if rng.random() < 0.6:
            reach = float((sign * corners[:, 0]).max())
            walls.append({"side": side, "distance": round(max(1.2, reach + float(rng.uniform(0.05, 1.5))), 3)})
    return {"camera": dict(camera), "walls": walls, "objects": objects}


def match(truth: Sequence[dict[str, Any]], perceived: Sequence[dict[str, Any]], limit: float) -> list[tuple[int, int]]:
    """Pairs ``(truth index, perceived index)``, one to one, of objects whose floor centres (x, z) are at
    most ``limit`` apart, the assignment minimising the total distance."""
    from scipy.optimize import linear_sum_assignment

    if not truth or not perceived:
        return []
    true_xz = np.array([[o["centre"][0], o["centre"][2]] for o in truth])
    seen_xz = np.array([[o["centre"][0], o["centre"][2]] for o in perceived])
    distances = np.linalg.norm(true_xz[:, None, :] - seen_xz[None, :, :], axis=2)
    rows, columns = linear_sum_assignment(np.where(distances <= limit, distances, 1e6))
    return [(int(r), int(c)) for r, c in zip(rows, columns, strict=True) if distances[r, c] <= limit]
