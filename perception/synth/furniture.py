"""The seven categories of the paper (Section 6), each a family of shapes drawn from a random generator.

Each model builds one instance's mesh in the object's local frame (:mod:`.meshes`); its seed chooses the
dimensions and proportions, so two stools with different seeds are different stools.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from qsn3d.perception.synth.meshes import Mesh, box, combine, cylinder, disc, frustum_wall, legs


def arm_chair(rng: np.random.Generator) -> Mesh:
    """Seat cushion, back, two armrests, and either four short legs or a solid base."""
    width, depth = rng.uniform(0.65, 0.9), rng.uniform(0.65, 0.85)
    seat_top = rng.uniform(0.38, 0.46)
    back_top = rng.uniform(0.8, 1.0)
    arm_top = seat_top + rng.uniform(0.15, 0.25)
    arm_width = rng.uniform(0.08, 0.15)
    back_thickness = rng.uniform(0.12, 0.2)
    base_top = seat_top - rng.uniform(0.1, 0.16)  # the cushion lies on the base
    solid_base = rng.random() < 0.5
    leg_top = 0.0 if solid_base else rng.uniform(0.08, 0.15)
    parts = [
        box((width, base_top - leg_top, depth), (0.0, (base_top + leg_top) / 2, 0.0)),
        box(
            (width - 2 * arm_width, seat_top - base_top, depth - back_thickness),
            (0.0, (seat_top + base_top) / 2, back_thickness / 2),
        ),
        box(
            (width, back_top - base_top, back_thickness),
            (0.0, (back_top + base_top) / 2, -(depth - back_thickness) / 2),
            tilt_x_deg=-rng.uniform(0.0, 10.0),
        ),
    ]
    for side in (-1, 1):
        parts.append(
            box(
                (arm_width, arm_top - base_top, depth),
                (side * (width - arm_width) / 2, (arm_top + base_top) / 2, 0.0),
            )
        )
    if not solid_base:
        inset = rng.uniform(0.03, 0.08)
        parts += legs(width / 2 - inset, depth / 2 - inset, leg_top, rng.uniform(0.04, 0.06), False)
    return combine(parts)


def office_chair(rng: np.random.Generator) -> Mesh:
    """Five-star base on castors, gas column, seat and a back on a support bar."""
    arm_length = rng.uniform(0.28, 0.35)
    base_y = rng.uniform(0.06, 0.09)
    seat_width, seat_depth = rng.uniform(0.44, 0.52), rng.uniform(0.42, 0.5)
    seat_thickness = rng.uniform(0.06, 0.09)
    seat_top = rng.uniform(0.42, 0.52)
    back_width, back_height = rng.uniform(0.38, 0.48), rng.uniform(0.4, 0.6)
    back_thickness = rng.uniform(0.04, 0.07)
    back_bottom = seat_top + rng.uniform(0.05, 0.12)
    back_z = -seat_depth / 2 + back_thickness / 2 - rng.uniform(0.0, 0.04)
    star_angle = rng.uniform(0.0, 2 * np.pi / 5)
    parts = []
    for k in range(5):
        angle = star_angle + 2 * np.pi * k / 5
        arm = box((0.05, 0.04, arm_length), (0.0, base_y, arm_length / 2))
        arm.rotate(arm.get_rotation_matrix_from_xyz((0.0, angle, 0.0)), center=(0.0, 0.0, 0.0))
        parts.append(arm)
        tip = arm_length * np.array([math.sin(angle), 0.0, math.cos(angle)])
        parts.append(cylinder(0.025, base_y - 0.02, tip, resolution=12))
    column_bottom = base_y
    parts.append(
        cylinder(rng.uniform(0.025, 0.035), seat_top - seat_thickness - column_bottom, (0, column_bottom, 0))
    )
    parts.append(box((seat_width, seat_thickness, seat_depth), (0.0, seat_top - seat_thickness / 2, 0.0)))
    parts.append(
        box(
            (0.06, back_bottom - seat_top + seat_thickness + 0.04, 0.02),
            (0.0, (back_bottom + seat_top - seat_thickness) / 2 + 0.02, back_z - back_thickness / 2 - 0.01),
        )
    )
    parts.append(
        box(
            (back_width, back_height, back_thickness),
            (0.0, back_bottom + back_height / 2, back_z),
            tilt_x_deg=-rng.uniform(0.0, 12.0),
        )
    )
    return combine(parts)


def stool(rng: np.random.Generator) -> Mesh:
    """Four legs and a round or square seat, no back; sometimes a ring of rungs."""
    seat_top = rng.uniform(0.45, 0.75)
    seat_thickness = rng.uniform(0.025, 0.05)
    round_seat = rng.random() < 0.5
    half = rng.uniform(0.15, 0.2) if round_seat else rng.uniform(0.14, 0.19)  # radius or half side
    leg = rng.uniform(0.025, 0.04)
    leg_offset = (half - leg) * (0.7 if round_seat else 0.9)
    parts: list[Mesh] = []
    if round_seat:
        parts.append(cylinder(half, seat_thickness, (0.0, seat_top - seat_thickness, 0.0), resolution=36))
    else:
        parts.append(box((2 * half, seat_thickness, 2 * half), (0.0, seat_top - seat_thickness / 2, 0.0)))
    parts += legs(leg_offset, leg_offset, seat_top - seat_thickness, leg, rng.random() < 0.5)
    if rng.random() < 0.5:
        rung_y = rng.uniform(0.15, 0.3)
        for axis in range(2):
            for side in (-1, 1):
                size = (2 * leg_offset, 0.02, 0.02) if axis == 0 else (0.02, 0.02, 2 * leg_offset)
                centre = (0.0, rung_y, side * leg_offset) if axis == 0 else (side * leg_offset, rung_y, 0.0)
                parts.append(box(size, centre))
    return combine(parts)


def rubbish_bin(rng: np.random.Generator) -> Mesh:
    """An open cylinder (possibly slightly tapered): a wall without a top, and a bottom."""
    radius_bottom = rng.uniform(0.11, 0.18)
    radius_top = radius_bottom * rng.uniform(1.0, 1.25)
    height = rng.uniform(0.3, 0.5)
    return combine([frustum_wall(radius_bottom, radius_top, height), disc(radius_bottom, 0.01)])


def wooden_chair(rng: np.random.Generator) -> Mesh:
    """Four legs, a seat, and a back of slats between the rear legs' upward posts."""
    width, depth = rng.uniform(0.4, 0.48), rng.uniform(0.4, 0.46)
    seat_top = rng.uniform(0.43, 0.48)
    seat_thickness = rng.uniform(0.02, 0.035)
    leg = rng.uniform(0.03, 0.045)
    back_top = rng.uniform(0.82, 1.0)
    half_x, half_z = width / 2 - leg / 2, depth / 2 - leg / 2
    seat_bottom = seat_top - seat_thickness
    parts = [box((width, seat_thickness, depth), (0.0, seat_top - seat_thickness / 2, 0.0))]
    for sx in (-1, 1):
        parts.append(box((leg, seat_bottom, leg), (sx * half_x, seat_bottom / 2, half_z)))
        parts.append(box((leg, back_top, leg), (sx * half_x, back_top / 2, -half_z)))
    slat_thickness = rng.uniform(0.015, 0.02)
    span = 2 * half_x - leg
    if rng.random() < 0.7:  # horizontal slats (ladder back)
        n_slats = int(rng.integers(2, 6))
        slat_height = rng.uniform(0.04, 0.08)
        lowest = seat_top + rng.uniform(0.12, 0.2)
        for y in np.linspace(lowest, back_top - slat_height / 2, n_slats):
            parts.append(box((span, slat_height, slat_thickness), (0.0, y, -half_z)))
    else:  # vertical spindles between a low rail and a top rail
        rail_height = rng.uniform(0.05, 0.08)
        parts.append(box((span, rail_height, slat_thickness), (0.0, back_top - rail_height / 2, -half_z)))
        parts.append(box((span, 0.03, slat_thickness), (0.0, seat_top + 0.06, -half_z)))
        n_spindles = int(rng.integers(3, 7))
        spindle_width = rng.uniform(0.02, 0.05)
        spindle_height = back_top - rail_height - seat_top - 0.06
        for x in np.linspace(-span / 2 + spindle_width, span / 2 - spindle_width, n_spindles):
            parts.append(
                box(
                    (spindle_width, spindle_height, slat_thickness),
                    (x, seat_top + 0.06 + spindle_height / 2, -half_z),
                )
            )
    if rng.random() < 0.6:  # stretchers between the legs
        y = rng.uniform(0.1, 0.2)
        for sx in (-1, 1):
            parts.append(box((0.02, 0.02, 2 * half_z), (sx * half_x, y, 0.0)))
    return combine(parts)


def white_chair(rng: np.random.Generator) -> Mesh:
    """A plastic chair: four slightly splayed legs, a thin seat and a solid reclined back."""
    width, depth = rng.uniform(0.42, 0.5), rng.uniform(0.4, 0.48)
    seat_top = rng.uniform(0.42, 0.47)
    seat_thickness = rng.uniform(0.02, 0.03)
    back_height = rng.uniform(0.35, 0.45)
    back_thickness = rng.uniform(0.02, 0.03)
    recline = rng.uniform(5.0, 15.0)
    leg = rng.uniform(0.03, 0.045)
    seat_bottom = seat_top - seat_thickness
    parts = [box((width, seat_thickness, depth), (0.0, seat_top - seat_thickness / 2, 0.0))]
    splay = rng.uniform(0.0, 6.0)
    for sx in (-1, 1):
        for sz in (-1, 1):
            leg_mesh = box((leg, seat_bottom, leg), (0.0, seat_bottom / 2, 0.0))
            tilt = np.radians([sz * splay, 0.0, -sx * splay])
            leg_mesh.rotate(leg_mesh.get_rotation_matrix_from_xyz(tilt), center=(0.0, seat_bottom, 0.0))
            leg_mesh.translate((sx * (width / 2 - leg), 0.0, sz * (depth / 2 - leg)))
            parts.append(leg_mesh)
    parts.append(
        box(
            (width * rng.uniform(0.9, 1.0), back_height, back_thickness),
            (0.0, seat_top + rng.uniform(0.0, 0.05) + back_height / 2, -(depth - back_thickness) / 2),
            tilt_x_deg=-recline,
        )
    )
    return combine(parts)


def white_table(rng: np.random.Generator) -> Mesh:
    """A round top on one central leg with a disc or cross-shaped base."""
    radius = rng.uniform(0.3, 0.5)
    top_thickness = rng.uniform(0.02, 0.04)
    top = rng.uniform(0.7, 0.76)
    leg_radius = rng.uniform(0.03, 0.05)
    base_thickness = rng.uniform(0.02, 0.04)
    parts = [
        cylinder(radius, top_thickness, (0.0, top - top_thickness, 0.0), resolution=48),
        cylinder(leg_radius, top - top_thickness - base_thickness, (0.0, base_thickness, 0.0)),
    ]
    if rng.random() < 0.6:
        parts.append(cylinder(rng.uniform(0.2, 0.3), base_thickness, (0.0, 0.0, 0.0), resolution=36))
    else:
        foot = rng.uniform(0.22, 0.32)
        parts.append(box((2 * foot, base_thickness, 0.05), (0.0, base_thickness / 2, 0.0)))
        parts.append(box((0.05, base_thickness, 2 * foot), (0.0, base_thickness / 2, 0.0)))
    return combine(parts)


@dataclass(frozen=True)
class FurnitureModel:
    """One category's procedural model."""

    build: Callable[[np.random.Generator], Mesh]  # one instance's mesh, its dimensions drawn from the generator
    has_front: bool  # whether the shape has a front (the ground truth's ``facing``), see FURNITURE


# Whether a model has a front is a fact of its shape: a chair's seat lies before its back, while a stool, a
# bin and a round table look the same from every side.  The synthesiser needs it only for the ground truth's
# ``facing``.  The knowledge base states the same of the categories (``oriented`` in kb/categories.pl), but
# perception is the layer below the knowledge base and does not read it, so the models carry it as their data.
FURNITURE: dict[str, FurnitureModel] = {
    "armChair": FurnitureModel(arm_chair, has_front=True),
    "officeChair": FurnitureModel(office_chair, has_front=True),
    "stool": FurnitureModel(stool, has_front=False),
    "rubbishBin": FurnitureModel(rubbish_bin, has_front=False),
    "wooden-chair": FurnitureModel(wooden_chair, has_front=True),
    "white-chair": FurnitureModel(white_chair, has_front=True),
    "white-table": FurnitureModel(white_table, has_front=False),
}
CATEGORIES: tuple[str, ...] = tuple(FURNITURE)


def furniture_mesh(category: str, seed: int) -> Mesh:
    """The mesh of one piece of furniture in its local frame (origin on the floor, +y up, front +z)."""
    if category not in FURNITURE:
        raise ValueError(f"unknown category {category!r}; expected one of {', '.join(CATEGORIES)}")
    return FURNITURE[category].build(np.random.default_rng(seed))
