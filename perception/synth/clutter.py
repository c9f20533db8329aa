"""Clutter on the floor: things real rooms hold that are not furniture (bags, boxes, a backpack, a person's
legs), as simple meshes in an object's local frame (origin on the floor, +y up, +z front, :mod:`.meshes`).

A layout may list them (``"clutter": [{"kind": "backpack", "x": 0.4, "z": 1.9, "yaw_deg": 20, "seed": 3}]``),
and a realistic sensor profile (:mod:`.sensor`) scatters a few of them in each room it renders
(:func:`scatter_clutter`, away from the furniture).  They are never furniture: :func:`perception.synth.render_scene`
labels their pixels ``LABEL_CLUTTER`` and lists them in ``RenderedScene.clutter``, not in its ``objects``, so
the clusters they make are matched to no object (they become ``clutter`` training clusters).
"""

from __future__ import annotations

import colorsys
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from qsn3d.perception.synth.meshes import Mesh, box, combine, cylinder
from qsn3d.perception.synth.poses import object_to_floor


def bag(rng: np.random.Generator) -> Mesh:
    """A shopping or sports bag: a soft body (a wide box with a narrower top) and a handle."""
    width, height, depth = rng.uniform(0.3, 0.6), rng.uniform(0.2, 0.4), rng.uniform(0.15, 0.3)
    top = rng.uniform(0.04, 0.08)
    parts = [
        box((width, height - top, depth), (0.0, (height - top) / 2, 0.0)),
        box((width * 0.85, top, depth * 0.7), (0.0, height - top / 2, 0.0)),
        box((width * 0.5, rng.uniform(0.08, 0.15), 0.02), (0.0, height + 0.05, 0.0)),
    ]
    return combine(parts)


def cardboard_box(rng: np.random.Generator) -> Mesh:
    """One box, or two stacked, sometimes with an open flap."""
    width, height, depth = rng.uniform(0.25, 0.6), rng.uniform(0.15, 0.45), rng.uniform(0.2, 0.45)
    parts = [box((width, height, depth), (0.0, height / 2, 0.0))]
    if rng.random() < 0.35:
        upper = rng.uniform(0.5, 0.9)
        size = (width * upper, height * rng.uniform(0.5, 1.0), depth * upper)
        parts.append(box(size, (rng.uniform(-0.05, 0.05), height + size[1] / 2, rng.uniform(-0.05, 0.05))))
    elif rng.random() < 0.5:
        parts.append(box((width, 0.01, depth / 2), (0.0, height + depth / 4 * 0.7, depth / 2 + 0.02),
                         tilt_x_deg=rng.uniform(20.0, 60.0)))
    return combine(parts)


def backpack(rng: np.random.Generator) -> Mesh:
    """A backpack standing on the floor: body, front pocket, top flap, leaning back a little."""
    width, height, depth = rng.uniform(0.28, 0.36), rng.uniform(0.38, 0.5), rng.uniform(0.15, 0.24)
    lean = -rng.uniform(0.0, 15.0)
    pocket_h = height * rng.uniform(0.35, 0.55)
    parts = [
        box((width, height, depth), (0.0, height / 2, 0.0), tilt_x_deg=lean),
        box((width * 0.8, pocket_h, 0.06), (0.0, pocket_h / 2 + 0.03, depth / 2 + 0.03), tilt_x_deg=lean),
        box((width * 0.9, 0.06, depth * 0.9), (0.0, height, -0.01), tilt_x_deg=lean),
    ]
    return combine(parts)


def person_legs(rng: np.random.Generator) -> Mesh:
    """A person standing: two legs (with shoes) up to the hips, sometimes the torso too."""
    hip = rng.uniform(0.8, 0.95)
    stance = rng.uniform(0.16, 0.3)
    radius = rng.uniform(0.06, 0.08)
    parts = []
    for side in (-1, 1):
        x = side * stance / 2 + rng.uniform(-0.03, 0.03)
        z = rng.uniform(-0.12, 0.12)
        parts.append(cylinder(radius, hip - 0.06, (x, 0.06, z), resolution=12))
        parts.append(box((0.1, 0.08, 0.27), (x, 0.04, z + 0.04)))
    parts.append(box((stance + 2 * radius, 0.2, 0.22), (0.0, hip - 0.05, 0.0)))
    if rng.random() < 0.3:
        shoulder = hip + rng.uniform(0.55, 0.7)
        torso = (rng.uniform(0.36, 0.46), shoulder - hip - 0.05, 0.24)
        parts.append(box(torso, (0.0, (hip + shoulder) / 2 + 0.02, 0.0)))
    return combine(parts)


CLUTTER_KINDS: dict[str, Callable[[np.random.Generator], Mesh]] = {
    "bag": bag,
    "box": cardboard_box,
    "backpack": backpack,
    "legs": person_legs,
}

# Albedo (HSV ranges) per kind: cardboard is brown, backpacks mostly dark, the rest any colour.
_CLUTTER_COLOURS: dict[str, tuple[tuple[float, float], ...]] = {
    "bag": ((0.0, 360.0), (0.0, 0.8), (0.1, 0.95)),
    "box": ((25.0, 40.0), (0.35, 0.6), (0.45, 0.75)),
    "backpack": ((0.0, 360.0), (0.0, 0.7), (0.04, 0.5)),
    "legs": ((0.0, 360.0), (0.0, 0.6), (0.05, 0.8)),
}


def clutter_mesh(kind: str, seed: int) -> Mesh:
    """One instance of a clutter kind in its local frame; ``seed`` chooses its dimensions."""
    if kind not in CLUTTER_KINDS:
        raise ValueError(f"unknown clutter kind {kind!r}; expected one of {', '.join(CLUTTER_KINDS)}")
    return CLUTTER_KINDS[kind](np.random.default_rng([int(seed), 0xC1A7]))


def clutter_colour(kind: str, seed: int) -> np.ndarray:
    """(1, 3) albedo in [0, 1] of one clutter instance (the same seed, the same colour)."""
    rng = np.random.default_rng([int(seed), 0xC1A70])
    hue, saturation, value = _CLUTTER_COLOURS[kind]
    rgb = colorsys.hsv_to_rgb(rng.uniform(*hue) % 360.0 / 360.0, rng.uniform(*saturation), rng.uniform(*value))
    return np.array(rgb)[None, :]


def scatter_clutter(
    rng: np.random.Generator,
    count: int,
    furniture: Sequence[Mapping[str, Any]],
    *,
    half_fov_tan: float = 0.45,
    distance: tuple[float, float] = (1.3, 4.0),
) -> list[dict[str, Any]]:
    """``count`` clutter specs on the floor within the field of view (``|x| < half_fov_tan · z``), each at
    least 0.35 m clear of every piece of furniture's footprint (``furniture``: ground truth in the scene
    format) and 0.5 m from each other; fewer when there is no room (bounded attempts)."""
    placed: list[dict[str, Any]] = []
    kinds = list(CLUTTER_KINDS)
    attempts = 0
    while len(placed) < count and attempts < 40 * max(count, 1):
        attempts += 1
        z = float(rng.uniform(*distance))
        x = float(rng.uniform(-1.0, 1.0) * half_fov_tan * z)
        kind = kinds[int(rng.integers(len(kinds)))]
        yaw = float(rng.uniform(-180.0, 180.0))
        seed = int(rng.integers(2**31))
        clear = all(
            math.hypot(x - o["centre"][0], z - o["centre"][2]) > 0.5 * math.hypot(o["size"][0], o["size"][2]) + 0.35
            for o in furniture
        ) and all(math.hypot(x - c["x"], z - c["z"]) > 0.5 for c in placed)
        if clear:
            placed.append({"kind": kind, "x": round(x, 3), "z": round(z, 3), "yaw_deg": round(yaw, 1), "seed": seed})
    return placed


def placed_clutter(specs: Sequence[Mapping[str, Any]], camera_height: float) -> tuple[list[Mesh], list[dict[str, Any]]]:
    """Clutter meshes placed in the observer floor frame, and their ground truth (scene format, category
    ``"clutter"`` with the ``kind``; ids ``clutter_K``)."""
    meshes, truth = [], []
    for index, spec in enumerate(specs):
        kind = spec["kind"]
        local = clutter_mesh(kind, int(spec.get("seed", index)))
        transform = object_to_floor(float(spec["x"]), float(spec["z"]), float(spec.get("yaw_deg", 0.0)), camera_height)
        vertices = np.asarray(local.vertices)
        low, high = vertices.min(axis=0), vertices.max(axis=0)
        centre = transform @ np.append((low + high) / 2, 1.0)
        truth.append({
            "id": f"clutter_{index}",
            "category": "clutter",
            "kind": kind,
            "centre": [round(float(c), 4) for c in centre[:3]],
            "size": [round(float(high[0] - low[0]), 4), round(float(high[1]), 4), round(float(high[2] - low[2]), 4)],
            "facing": None,
        })
        placed = Mesh(local)
        placed.transform(transform)
        meshes.append(placed)
    return meshes, truth
