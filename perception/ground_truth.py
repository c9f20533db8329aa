"""Random rooms with known ground truth, and matching perceived objects to it.

Evaluation (:mod:`server.evaluation`) and the scene views of training
(:func:`perception.training.render_scene_views`) both render random rooms of 2-5 pieces of furniture
(:func:`random_layout`, then :func:`perception.synth.render_scene`) and pair what perception found with
what is there (:func:`match`: Hungarian assignment on the floor distance of centres). The two never share
an instance: furniture instances for training are drawn with seeds below ``TRAINING_SEED_LIMIT`` (2**31),
for evaluation at or above it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["TRAINING_SEED_LIMIT", "match", "random_layout"]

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
