"""The seven categories of the paper (Section 6) and the furniture of ordinary rooms (sofa, dining chair,
dining table, coffee table, desk, cabinet, bed), each a family of shapes drawn from a random generator.

Each model builds one instance's mesh in the object's local frame (:mod:`.meshes`); its seed chooses the
dimensions and proportions, so two stools with different seeds are different stools.  The paper's seven
build what they always built unless ``variety`` is asked for (training): then an instance may also be one of
the model's variants (a wing-back armchair, a bar stool, a square bin...).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from qsn3d.perception.synth.meshes import (
    Mesh,
    box,
    castors,
    centred,
    combine,
    cylinder,
    disc,
    frustum_wall,
    legs,
    open_box,
)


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


# --- more shape variety for the paper's seven (``variety=True``: training only) --------------------------
#
# The paper's seven models above stay what they are: ``qsn3d evaluate`` renders its rooms with them, and its
# figures stay comparable with the paper's.  With ``variety`` (training views and rooms of the bundled model),
# an instance is drawn from the model or one of these variants: real rooms hold wing-back armchairs, office
# chairs with arms and high backs, bar stools and footstools, square bins.


def _star_base(rng: np.random.Generator, parts: list[Mesh]) -> float:
    """An office chair's five-star base on castors, added to ``parts``; returns the height of its hub."""
    arm_length = rng.uniform(0.28, 0.36)
    wheel = rng.uniform(0.02, 0.035)
    base_y = 2 * wheel + rng.uniform(0.01, 0.04)
    star_angle = rng.uniform(0.0, 2 * np.pi / 5)
    for k in range(5):
        angle = star_angle + 2 * np.pi * k / 5
        arm = box((0.05, 0.04, arm_length), (0.0, base_y, arm_length / 2))
        arm.rotate(arm.get_rotation_matrix_from_xyz((0.0, angle, 0.0)), center=(0.0, 0.0, 0.0))
        parts.append(arm)
    parts += castors(arm_length - 0.02, 5, star_angle, wheel)
    return base_y


def office_chair_varied(rng: np.random.Generator) -> Mesh:
    """An office chair with castors, its back low, medium or high (with a headrest), its seat at any desk
    height, with or without armrests, padded thin or thick."""
    parts: list[Mesh] = []
    base_y = _star_base(rng, parts)
    seat_width, seat_depth = rng.uniform(0.44, 0.58), rng.uniform(0.42, 0.52)
    seat_thickness = rng.uniform(0.05, 0.12)
    seat_top = rng.uniform(0.4, 0.56)
    back_width = seat_width * rng.uniform(0.8, 1.05)
    back_height = float(rng.choice([rng.uniform(0.3, 0.45), rng.uniform(0.45, 0.6), rng.uniform(0.6, 0.85)]))
    back_thickness = rng.uniform(0.04, 0.12)
    back_bottom = seat_top + rng.uniform(0.0, 0.12)
    back_z = -seat_depth / 2 + back_thickness / 2 - rng.uniform(0.0, 0.05)
    parts.append(cylinder(rng.uniform(0.025, 0.04), seat_top - seat_thickness - base_y, (0, base_y, 0)))
    parts.append(box((seat_width, seat_thickness, seat_depth), (0.0, seat_top - seat_thickness / 2, 0.0)))
    parts.append(box((0.06, back_bottom - seat_top + seat_thickness + 0.04, 0.03),
                     (0.0, (back_bottom + seat_top - seat_thickness) / 2 + 0.02, back_z - back_thickness / 2 - 0.01)))
    recline = rng.uniform(0.0, 15.0)
    head = rng.uniform(0.1, 0.16) if back_height > 0.6 and rng.random() < 0.5 else 0.0  # a headrest
    back_height = min(back_height, 1.3 - back_bottom - head - 0.03)  # office chairs stay under 1.3 m
    parts.append(box((back_width, back_height, back_thickness), (0.0, back_bottom + back_height / 2, back_z),
                     tilt_x_deg=-recline))
    if head:
        top = back_bottom + back_height * math.cos(math.radians(recline))
        lean = back_height * math.sin(math.radians(recline))
        parts.append(box((back_width * 0.6, head, back_thickness), (0.0, top + 0.03 + head / 2, back_z - lean)))
    if rng.random() < 0.6:  # armrests on posts from under the seat
        pad_y = seat_top + rng.uniform(0.18, 0.26)
        pad_length = rng.uniform(0.22, 0.32)
        x = seat_width / 2 + rng.uniform(0.0, 0.04)
        for side in (-1, 1):
            parts.append(box((0.03, pad_y - seat_top + seat_thickness, 0.05),
                             (side * x, (pad_y + seat_top - seat_thickness) / 2, -0.05)))
            parts.append(box((0.07, 0.03, pad_length), (side * x, pad_y, -0.03)))
    return combine(parts)


def wing_back_arm_chair(rng: np.random.Generator) -> Mesh:
    """A wing-back armchair: a tall back with wings at head height, rolled arms, and legs."""
    width, depth = rng.uniform(0.72, 0.9), rng.uniform(0.75, 0.9)
    seat_top = rng.uniform(0.42, 0.5)
    back_top = rng.uniform(1.0, 1.2)
    arm_top = seat_top + rng.uniform(0.18, 0.25)
    arm_width = rng.uniform(0.08, 0.14)
    back_thickness = rng.uniform(0.12, 0.2)
    leg_top = rng.uniform(0.1, 0.2)
    base_top = seat_top - rng.uniform(0.1, 0.15)
    wing_depth = rng.uniform(0.2, 0.35)
    parts = [
        box((width, base_top - leg_top, depth), (0.0, (base_top + leg_top) / 2, 0.0)),
        box((width - 2 * arm_width, seat_top - base_top, depth - back_thickness),
            (0.0, (seat_top + base_top) / 2, back_thickness / 2)),
        box((width, back_top - base_top, back_thickness),
            (0.0, (back_top + base_top) / 2, -(depth - back_thickness) / 2), tilt_x_deg=-rng.uniform(0.0, 8.0)),
    ]
    for side in (-1, 1):
        parts.append(box((arm_width, arm_top - base_top, depth * rng.uniform(0.85, 1.0)),
                         (side * (width - arm_width) / 2, (arm_top + base_top) / 2, 0.0)))
        parts.append(box((arm_width * 0.7, back_top - arm_top - 0.05, wing_depth),
                         (side * (width - arm_width * 0.7) / 2, (back_top + arm_top - 0.05) / 2,
                          -depth / 2 + back_thickness + wing_depth / 2)))
    inset = rng.uniform(0.03, 0.06)
    parts += legs(width / 2 - inset, depth / 2 - inset, leg_top, rng.uniform(0.035, 0.05), rng.random() < 0.5)
    return combine(parts)


def stool_varied(rng: np.random.Generator) -> Mesh:
    """A low footstool, a kitchen stool or a bar stool (0.25-0.85 m): four or three legs, or one column on
    a round foot, with a footrest ring when tall."""
    seat_top = float(rng.choice([rng.uniform(0.25, 0.45), rng.uniform(0.45, 0.65), rng.uniform(0.65, 0.85)]))
    seat_thickness = rng.uniform(0.025, 0.08)
    half = rng.uniform(0.14, 0.24)
    leg = rng.uniform(0.025, 0.045)
    parts: list[Mesh] = [cylinder(half, seat_thickness, (0.0, seat_top - seat_thickness, 0.0), resolution=36)
                         if rng.random() < 0.6 else
                         box((2 * half, seat_thickness, 2 * half), (0.0, seat_top - seat_thickness / 2, 0.0))]
    under = seat_top - seat_thickness
    kind = rng.random()
    if kind < 0.25 and seat_top > 0.5:  # one column on a round foot
        parts.append(cylinder(rng.uniform(0.025, 0.04), under - 0.02, (0.0, 0.02, 0.0)))
        parts.append(cylinder(rng.uniform(0.18, 0.25), 0.02, (0.0, 0.0, 0.0), resolution=36))
        if seat_top > 0.65:
            ring = rng.uniform(0.14, 0.2)
            parts.append(frustum_wall(ring, ring, 0.02))
            parts[-1].translate((0.0, rng.uniform(0.25, 0.35), 0.0))
        return combine(parts)
    count = 3 if kind < 0.45 else 4
    spread = half * rng.uniform(0.75, 1.05)  # the feet splay out under a bar stool
    start = rng.uniform(0.0, 2 * np.pi)
    for k in range(count):
        angle = start + 2 * np.pi * k / count
        foot = spread * np.array([math.sin(angle), 0.0, math.cos(angle)])
        top_offset = (half - leg) * 0.7 * np.array([math.sin(angle), 0.0, math.cos(angle)])
        # a vertical leg from the mid-point, tilted towards the foot: approximate with a straight box
        length = float(np.linalg.norm(np.array([foot[0] - top_offset[0], under, foot[2] - top_offset[2]])))
        piece = box((leg, length, leg), (0.0, length / 2, 0.0))
        tilt = math.atan2(float(np.hypot(foot[0] - top_offset[0], foot[2] - top_offset[2])), under)
        piece.rotate(piece.get_rotation_matrix_from_xyz((tilt, 0.0, 0.0)), center=(0.0, 0.0, 0.0))
        piece.rotate(piece.get_rotation_matrix_from_xyz((0.0, angle + math.pi, 0.0)), center=(0.0, 0.0, 0.0))
        piece.translate(foot)
        parts.append(piece)
    if seat_top > 0.6 and rng.random() < 0.7:  # a footrest
        ring_y = rng.uniform(0.22, 0.35)
        radius = spread * (1 - ring_y / under) + (half - leg) * 0.7 * ring_y / under
        parts.append(frustum_wall(radius, radius, 0.025, resolution=24))
        parts[-1].translate((0.0, ring_y, 0.0))
    return combine(parts)


def rubbish_bin_varied(rng: np.random.Generator) -> Mesh:
    """A round, square or oblong bin, 0.25-0.7 m tall, open or with a lid."""
    height = float(rng.choice([rng.uniform(0.25, 0.4), rng.uniform(0.4, 0.7)]))
    lid = rng.random() < 0.3
    if rng.random() < 0.5:
        radius_bottom = rng.uniform(0.1, 0.2)
        radius_top = radius_bottom * rng.uniform(1.0, 1.2)
        parts = [frustum_wall(radius_bottom, radius_top, height), disc(radius_bottom, 0.01)]
        if lid:
            parts.append(cylinder(radius_top * 1.02, 0.03, (0.0, height, 0.0), resolution=36))
        return combine(parts)
    width = rng.uniform(0.2, 0.4)
    depth = width * rng.uniform(0.6, 1.0)
    parts = open_box(width, depth, height, rng.uniform(0.008, 0.015))
    if lid:
        parts.append(box((width + 0.01, 0.03, depth + 0.01), (0.0, height + 0.015, 0.0)))
    return combine(parts)


# --- the furniture of ordinary rooms, beyond the paper's seven --------------------------------------------


def _cushioned_section(width: float, depth: float, base_top: float, seat_top: float, leg_top: float,
                       seats: int, rng: np.random.Generator) -> list[Mesh]:
    """A sofa's base from ``leg_top`` to ``base_top`` and ``seats`` seat cushions on it, centred on x = 0,
    spanning z in ±depth/2."""
    parts = [box((width, base_top - leg_top, depth), (0.0, (base_top + leg_top) / 2, 0.0))]
    gap = rng.uniform(0.0, 0.015)
    cushion = (width - gap * (seats - 1)) / seats
    for k in range(seats):
        x = -width / 2 + cushion / 2 + k * (cushion + gap)
        parts.append(box((cushion, seat_top - base_top, depth - 0.02), (x, (seat_top + base_top) / 2, 0.0)))
    return parts


def sofa(rng: np.random.Generator) -> Mesh:
    """A two- or three-seat sofa, or a corner sofa (an L, its second part reaching forward): a low seat of
    cushions on a base, a back with back cushions, arms, on short legs or a plinth."""
    kind = rng.random()
    seats = 2 if kind < 0.35 else 3
    seat_width = rng.uniform(0.52, 0.68)
    arm_width = rng.uniform(0.08, 0.25)
    depth = rng.uniform(0.8, 1.0)
    seat_top = rng.uniform(0.38, 0.47)
    base_top = seat_top - rng.uniform(0.1, 0.18)
    leg_top = 0.0 if rng.random() < 0.4 else rng.uniform(0.04, 0.15)
    back_top = rng.uniform(0.72, 0.95)
    back_thickness = rng.uniform(0.15, 0.25)
    arm_top = min(back_top, seat_top + rng.uniform(0.12, 0.3))
    inner = seats * seat_width
    width = inner + 2 * arm_width
    front_depth = depth - back_thickness
    parts = _cushioned_section(inner, front_depth, base_top, seat_top, leg_top, seats, rng)
    for part in parts:
        part.translate((0.0, 0.0, back_thickness / 2))
    parts.append(box((width, back_top - leg_top, back_thickness),
                     (0.0, (back_top + leg_top) / 2, -(depth - back_thickness) / 2)))
    # back cushions leaning on the back
    cushion_thickness = rng.uniform(0.1, 0.18)
    for k in range(seats):
        x = -inner / 2 + seat_width * (k + 0.5)
        parts.append(box((seat_width - 0.01, back_top - seat_top - rng.uniform(0.0, 0.06), cushion_thickness),
                         (x, (back_top + seat_top) / 2, -depth / 2 + back_thickness + cushion_thickness / 2),
                         tilt_x_deg=-rng.uniform(5.0, 15.0)))
    corner = kind >= 0.7
    corner_side = 1 if rng.random() < 0.5 else -1
    if corner:  # the seat goes on where the arm would be, into the second part of the L
        parts.append(box((arm_width, seat_top - leg_top, front_depth),
                         (corner_side * (width - arm_width) / 2, (seat_top + leg_top) / 2, back_thickness / 2)))
    for side in (-1, 1):
        if corner and side == corner_side:
            continue
        parts.append(box((arm_width, arm_top - leg_top, depth), (side * (width - arm_width) / 2,
                                                                 (arm_top + leg_top) / 2, 0.0)))
    if corner:  # the second part of the L, reaching forward on one side
        reach = rng.uniform(0.6, 1.2)
        chaise_width = rng.uniform(0.75, 1.0)
        outer_x = corner_side * width / 2
        centre_x = outer_x - corner_side * chaise_width / 2
        z_front = depth / 2 + reach
        section = _cushioned_section(chaise_width, reach, base_top, seat_top, leg_top, 1, rng)
        for part in section:
            part.translate((centre_x, 0.0, depth / 2 + reach / 2))
        parts += section
        if rng.random() < 0.5:  # a back along its outer side: a corner sofa
            parts.append(box((back_thickness, back_top - leg_top, reach + front_depth),
                             (outer_x - corner_side * back_thickness / 2, (back_top + leg_top) / 2,
                              (z_front - depth / 2 + back_thickness) / 2)))
        else:  # a chaise longue: an arm at its end, or none
            if rng.random() < 0.5:
                parts.append(box((chaise_width, arm_top - leg_top, arm_width),
                                 (centre_x, (arm_top + leg_top) / 2, z_front - arm_width / 2)))
    if leg_top > 0:
        vertices = np.vstack([np.asarray(p.vertices) for p in parts])
        low, high = vertices.min(axis=0), vertices.max(axis=0)
        leg = rng.uniform(0.03, 0.05)
        for x in (low[0] + 0.05, high[0] - 0.05):
            for z in (low[2] + 0.05, high[2] - 0.05):
                parts.append(box((leg, leg_top, leg), (x, leg_top / 2, z)))
    return centred(combine(parts))


def dining_chair(rng: np.random.Generator) -> Mesh:
    """A dining chair: ladder-back, slatted, upholstered, or cantilever (a tubular frame on floor runners
    and no back legs)."""
    kind = int(rng.integers(4))
    width, depth = rng.uniform(0.42, 0.52), rng.uniform(0.44, 0.56)
    seat_top = rng.uniform(0.44, 0.5)
    back_top = rng.uniform(0.82, 1.08)
    half_z = depth / 2
    if kind == 3:  # cantilever: runners on the floor, front uprights, seat and back, nothing under the back
        tube = rng.uniform(0.02, 0.03)
        half_x = width / 2 - tube / 2
        seat_thickness = rng.uniform(0.03, 0.08)
        parts = []
        for sx in (-1, 1):
            parts.append(box((tube, tube, depth * rng.uniform(0.8, 1.0)), (sx * half_x, tube / 2, 0.0)))
            parts.append(box((tube, seat_top - seat_thickness, tube),
                             (sx * half_x, (seat_top - seat_thickness) / 2, half_z - tube / 2)))
        parts.append(box((2 * half_x, tube, tube), (0.0, tube / 2, -depth * 0.4)))
        parts.append(box((width, seat_thickness, depth), (0.0, seat_top - seat_thickness / 2, 0.0)))
        back_height = back_top - seat_top
        if rng.random() < 0.5:  # a solid shell back
            parts.append(box((width * rng.uniform(0.9, 1.0), back_height * rng.uniform(0.5, 0.8), 0.025),
                             (0.0, back_top - back_height * 0.35, -half_z + 0.02), tilt_x_deg=-rng.uniform(5, 15)))
        else:  # tubes up the back and a back panel
            for sx in (-1, 1):
                parts.append(box((tube, back_height, tube), (sx * half_x, seat_top + back_height / 2, -half_z),
                                 tilt_x_deg=-rng.uniform(3, 10)))
            panel = rng.uniform(0.15, 0.35)
            parts.append(box((2 * half_x, panel, 0.02), (0.0, back_top - panel / 2 - 0.02, -half_z - 0.02)))
        return combine(parts)
    leg = rng.uniform(0.03, 0.05)
    half_x, leg_z = width / 2 - leg / 2, half_z - leg / 2
    seat_thickness = rng.uniform(0.06, 0.12) if kind == 2 else rng.uniform(0.03, 0.06)
    seat_bottom = seat_top - seat_thickness
    parts = [box((width, seat_thickness, depth), (0.0, seat_top - seat_thickness / 2, 0.0))]
    for sx in (-1, 1):
        parts.append(box((leg, seat_bottom, leg), (sx * half_x, seat_bottom / 2, leg_z)))
        parts.append(box((leg, back_top if kind != 2 else seat_bottom, leg),
                         (sx * half_x, (back_top if kind != 2 else seat_bottom) / 2, -leg_z)))
    span = 2 * half_x - leg
    if kind == 0:  # ladder back: wide horizontal rails
        rails = int(rng.integers(2, 5))
        rail = rng.uniform(0.05, 0.1)
        for y in np.linspace(seat_top + rng.uniform(0.15, 0.25), back_top - rail / 2, rails):
            parts.append(box((span, rail, 0.02), (0.0, y, -leg_z)))
    elif kind == 1:  # slatted: a top rail and vertical slats down to a low rail
        top_rail = rng.uniform(0.06, 0.12)
        parts.append(box((span, top_rail, 0.025), (0.0, back_top - top_rail / 2, -leg_z)))
        low = seat_top + rng.uniform(0.03, 0.1)
        parts.append(box((span, 0.03, 0.02), (0.0, low, -leg_z)))
        slats = int(rng.integers(3, 9))
        slat_width = rng.uniform(0.015, 0.04)
        height = back_top - top_rail - low
        for x in np.linspace(-span / 2 + slat_width, span / 2 - slat_width, slats):
            parts.append(box((slat_width, height, 0.015), (x, low + height / 2, -leg_z)))
    else:  # upholstered: a padded back from the seat up, on the back legs
        back_thickness = rng.uniform(0.05, 0.1)
        parts.append(box((width, back_top - seat_bottom, back_thickness),
                         (0.0, (back_top + seat_bottom) / 2, -half_z + back_thickness / 2),
                         tilt_x_deg=-rng.uniform(2.0, 10.0)))
        if rng.random() < 0.3:  # a skirt down the seat's sides
            skirt = rng.uniform(0.1, 0.3)
            for side in (-1, 1):
                parts.append(box((0.02, skirt, depth), (side * (width / 2 + 0.01), seat_bottom - skirt / 2, 0.0)))
            parts.append(box((width, skirt, 0.02), (0.0, seat_bottom - skirt / 2, half_z + 0.01)))
    if rng.random() < 0.5:  # stretchers
        y = rng.uniform(0.1, 0.25)
        for sx in (-1, 1):
            parts.append(box((0.02, 0.02, 2 * leg_z), (sx * half_x, y, 0.0)))
    return combine(parts)


def _table(rng: np.random.Generator, size: tuple[float, float], top: float, *, round_top: bool = False,
           apron: bool = False, shelf: bool = False, solid_sides: bool = False) -> list[Mesh]:
    """A table top of ``size`` (x, z) at height ``top`` on four legs (or two solid end panels)."""
    width, depth = size
    thickness = rng.uniform(0.02, 0.05)
    leg = rng.uniform(0.04, 0.08)
    under = top - thickness
    parts = [cylinder(width / 2, thickness, (0.0, under, 0.0), resolution=48) if round_top
             else box((width, thickness, depth), (0.0, top - thickness / 2, 0.0))]
    inset = (0.3 if round_top else 0.5) * rng.uniform(0.05, 0.2) + leg / 2
    half_x = (width / 2 * (0.7 if round_top else 1.0)) - inset
    half_z = (depth / 2 * (0.7 if round_top else 1.0)) - inset
    if solid_sides:
        for side in (-1, 1):
            parts.append(box((rng.uniform(0.02, 0.05), under, 2 * half_z + leg), (side * half_x, under / 2, 0.0)))
    else:
        parts += legs(half_x, half_z, under, leg, rng.random() < 0.3)
    if apron:
        height = rng.uniform(0.06, 0.12)
        y = under - height / 2
        for side in (-1, 1):
            parts.append(box((2 * half_x, height, 0.02), (0.0, y, side * half_z)))
            parts.append(box((0.02, height, 2 * half_z), (side * half_x, y, 0.0)))
    if shelf:
        y = rng.uniform(0.08, 0.2)
        parts.append(box((2 * half_x + leg, 0.02, 2 * half_z + leg), (0.0, y, 0.0)))
    return parts


def dining_table(rng: np.random.Generator) -> Mesh:
    """A dining table 0.72-0.78 m high: oblong (1.2-2.2 m), square or round, on four legs, with an apron or
    none, or on two trestle ends."""
    top = rng.uniform(0.72, 0.78)
    shape = rng.random()
    if shape < 0.2:
        diameter = rng.uniform(0.9, 1.3)
        return combine(_table(rng, (diameter, diameter), top, round_top=True, apron=False))
    if shape < 0.35:
        side = rng.uniform(0.8, 1.1)
        size = (side, side)
    else:
        size = (rng.uniform(1.2, 2.2), rng.uniform(0.75, 1.05))
    return combine(_table(rng, size, top, apron=rng.random() < 0.6, solid_sides=rng.random() < 0.2))


def coffee_table(rng: np.random.Generator) -> Mesh:
    """A low table, 0.3-0.5 m: oblong, square or round, on legs or solid ends, often with a shelf."""
    top = rng.uniform(0.3, 0.5)
    shape = rng.random()
    if shape < 0.2:
        diameter = rng.uniform(0.6, 1.0)
        return combine(_table(rng, (diameter, diameter), top, round_top=True))
    if shape < 0.4:
        side = rng.uniform(0.6, 0.9)
        size = (side, side)
    else:
        size = (rng.uniform(0.8, 1.4), rng.uniform(0.45, 0.75))
    return combine(_table(rng, size, top, shelf=rng.random() < 0.4, solid_sides=rng.random() < 0.3))


def _drawer_fronts(width: float, height: float, bottom: float, front_z: float, count: int, x: float,
                   rng: np.random.Generator, doors: bool = False) -> list[Mesh]:
    """``count`` drawer fronts (or doors side by side) with handles on a carcass front at ``front_z``."""
    parts = []
    gap = 0.006
    handle = rng.random() < 0.7
    for k in range(count):
        if doors:
            w, h = (width - gap * (count + 1)) / count, height - 2 * gap
            cx, cy = x - width / 2 + gap + w / 2 + k * (w + gap), bottom + height / 2
        else:
            w, h = width - 2 * gap, (height - gap * (count + 1)) / count
            cx, cy = x, bottom + gap + h / 2 + k * (h + gap)
        parts.append(box((w, h, 0.018), (cx, cy, front_z + 0.009)))
        if handle:
            size = (0.02, min(0.12, h * 0.5), 0.02) if doors else (min(0.14, w * 0.4), 0.02, 0.02)
            hx = cx + (w / 2 - 0.05) * (1 if k % 2 else -1) if doors else cx
            parts.append(box(size, (hx, cy + (0.0 if doors else h * 0.25), front_z + 0.028)))
    return parts


def _pedestal(rng: np.random.Generator, width: float, height: float, depth: float, x: float = 0.0,
              wheels: bool = False) -> list[Mesh]:
    """A drawer pedestal: a carcass with three or four drawers, standing at ``x``, on castors or not."""
    bottom = rng.uniform(0.04, 0.07) if wheels else 0.0
    parts = [box((width, height - bottom, depth - 0.02), (x, (height + bottom) / 2, -0.01))]
    parts += _drawer_fronts(width, height - bottom - 0.02, bottom + 0.01, depth / 2 - 0.02,
                            int(rng.integers(3, 5)), x, rng)
    if wheels:
        for sx in (-1, 1):
            for sz in (-1, 1):
                parts.append(cylinder(bottom / 2, bottom, (x + sx * (width / 2 - 0.04), 0.0, sz * (depth / 2 - 0.05)),
                                      resolution=10))
    return parts


def desk(rng: np.random.Generator) -> Mesh:
    """A desk 0.7-0.78 m high with a drawer pedestal under one end (fixed, or loose on castors) and legs or a
    side panel at the other, sometimes a modesty panel at the back."""
    width, depth = rng.uniform(1.1, 1.8), rng.uniform(0.6, 0.85)
    top = rng.uniform(0.7, 0.78)
    thickness = rng.uniform(0.025, 0.04)
    under = top - thickness
    parts = [box((width, thickness, depth), (0.0, top - thickness / 2, 0.0))]
    side = 1 if rng.random() < 0.5 else -1
    pedestal_width = rng.uniform(0.38, 0.46)
    loose = rng.random() < 0.3
    if loose:
        height = under - rng.uniform(0.05, 0.15)
        parts += _pedestal(rng, pedestal_width, height, depth * 0.85,
                           side * (width / 2 - pedestal_width / 2 - 0.1), wheels=True)
        ends = (-1, 1)
    else:
        parts += _pedestal(rng, pedestal_width, under, depth, side * (width / 2 - pedestal_width / 2))
        ends = (-side,)
    panel_sides = rng.random() < 0.5
    leg = rng.uniform(0.04, 0.06)
    for end in ends:
        x = end * (width / 2 - 0.03)
        if panel_sides:
            parts.append(box((0.025, under, depth - 0.04), (x, under / 2, 0.0)))
        else:
            for sz in (-1, 1):
                parts.append(box((leg, under, leg), (x, under / 2, sz * (depth / 2 - 0.04))))
    if rng.random() < 0.5:  # a modesty panel at the back
        panel = rng.uniform(0.25, 0.45)
        parts.append(box((width - 0.1, panel, 0.02), (0.0, under - panel / 2, -depth / 2 + 0.04)))
    return combine(parts)


def cabinet(rng: np.random.Generator) -> Mesh:
    """A chest of drawers (0.7-1.3 m high), a sideboard (long, low, doors and drawers) or a drawer pedestal
    on castors: a carcass on a plinth or legs, its front of drawers and doors."""
    kind = rng.random()
    if kind < 0.25:
        return combine(_pedestal(rng, rng.uniform(0.38, 0.46), rng.uniform(0.52, 0.7), rng.uniform(0.48, 0.6),
                                 wheels=rng.random() < 0.7))
    if kind < 0.65:  # chest of drawers
        width, height, depth = rng.uniform(0.55, 1.1), rng.uniform(0.7, 1.3), rng.uniform(0.38, 0.52)
    else:  # sideboard
        width, height, depth = rng.uniform(1.2, 2.1), rng.uniform(0.65, 0.95), rng.uniform(0.38, 0.5)
    leg_top = 0.0 if rng.random() < 0.5 else rng.uniform(0.08, 0.22)
    plinth = rng.uniform(0.0, 0.08) if leg_top == 0.0 else 0.0
    body_bottom = max(leg_top, plinth)
    parts = [box((width, height - body_bottom, depth), (0.0, (height + body_bottom) / 2, 0.0))]
    if plinth:
        parts.append(box((width - 0.04, plinth, depth - 0.04), (0.0, plinth / 2, -0.01)))
    if leg_top:
        parts += legs(width / 2 - 0.04, depth / 2 - 0.04, leg_top, rng.uniform(0.03, 0.05), rng.random() < 0.5)
    front_height = height - body_bottom - 0.02
    if kind < 0.65:
        parts += _drawer_fronts(width - 0.02, front_height, body_bottom + 0.01, depth / 2,
                                int(rng.integers(3, 7)), 0.0, rng)
    else:
        drawers = rng.uniform(0.12, 0.2) if rng.random() < 0.6 else 0.0
        doors = int(rng.integers(2, 5))
        parts += _drawer_fronts(width - 0.02, front_height - drawers, body_bottom + 0.01, depth / 2, doors, 0.0,
                                rng, doors=True)
        if drawers:
            for k in range(doors):
                w = (width - 0.02) / doors
                parts += _drawer_fronts(w, drawers, height - drawers - 0.01, depth / 2, 1,
                                        -width / 2 + 0.01 + w * (k + 0.5), rng)
    return combine(parts)


def bed(rng: np.random.Generator) -> Mesh:
    """A single or double bed: a frame on legs or down to the floor, a mattress and a cover, pillows by a
    headboard (at the back), and a footboard or none."""
    width = float(rng.choice([rng.uniform(0.9, 1.2), rng.uniform(1.35, 1.85)]))
    length = rng.uniform(1.95, 2.15)
    frame_top = rng.uniform(0.22, 0.4)
    mattress = rng.uniform(0.15, 0.28)
    leg_top = 0.0 if rng.random() < 0.5 else rng.uniform(0.08, 0.2)
    board = rng.uniform(0.03, 0.1)
    parts = [box((width, frame_top - leg_top, length), (0.0, (frame_top + leg_top) / 2, 0.0))]
    if leg_top:
        parts += legs(width / 2 - 0.05, length / 2 - 0.05, leg_top, 0.05, False)
    top = frame_top + mattress
    parts.append(box((width - 0.04, mattress, length - board - 0.02), (0.0, frame_top + mattress / 2, board / 2)))
    cover = rng.uniform(0.0, 0.25)  # a cover hanging over the sides
    if cover:
        for side in (-1, 1):
            parts.append(box((0.02, cover, length * 0.75), (side * (width / 2 + 0.01), top - cover / 2, length * 0.1)))
        parts.append(box((width + 0.04, 0.03, length * 0.75), (0.0, top + 0.015, length * 0.1)))
    headboard = rng.uniform(0.75, 1.3)
    parts.append(box((width + rng.uniform(0.0, 0.1), headboard, board), (0.0, headboard / 2, -length / 2 + board / 2)))
    pillows = 1 if width < 1.3 else 2
    for k in range(pillows):
        x = 0.0 if pillows == 1 else (k - 0.5) * width / 2
        parts.append(box((width / pillows * 0.8, rng.uniform(0.08, 0.15), 0.4),
                         (x, top + 0.05, -length / 2 + board + 0.25)))
    if rng.random() < 0.5:  # a footboard
        foot = rng.uniform(top + 0.02, top + 0.3)
        parts.append(box((width, foot, board), (0.0, foot / 2, length / 2 - board / 2)))
    return centred(combine(parts))


@dataclass(frozen=True)
class FurnitureModel:
    """One category's procedural model."""

    build: Callable[[np.random.Generator], Mesh]  # one instance's mesh, its dimensions drawn from the generator
    has_front: bool  # whether the shape has a front (the ground truth's ``facing``), see FURNITURE
    variants: tuple[Callable[[np.random.Generator], Mesh], ...] = ()  # other shapes, with ``variety`` only


# Whether a model has a front is a fact of its shape: a chair's seat lies before its back, while a stool, a
# bin and a round table look the same from every side.  The synthesiser needs it only for the ground truth's
# ``facing``.  The knowledge base states the same of the categories (``oriented`` in kb/categories.pl), but
# perception is the layer below the knowledge base and does not read it, so the models carry it as their data.
# A sofa and a bed have a front as a chair has (a seat or a mattress before a back or a headboard: the
# geometry stage finds it so); a desk and a cabinet have none that it can find (a desk's top over a pedestal,
# a cabinet's top behind its front), and are treated like tables.
FURNITURE: dict[str, FurnitureModel] = {
    "armChair": FurnitureModel(arm_chair, has_front=True, variants=(wing_back_arm_chair,)),
    "officeChair": FurnitureModel(office_chair, has_front=True, variants=(office_chair_varied, office_chair_varied)),
    "stool": FurnitureModel(stool, has_front=False, variants=(stool_varied,)),
    "rubbishBin": FurnitureModel(rubbish_bin, has_front=False, variants=(rubbish_bin_varied,)),
    "wooden-chair": FurnitureModel(wooden_chair, has_front=True),
    "white-chair": FurnitureModel(white_chair, has_front=True),
    "white-table": FurnitureModel(white_table, has_front=False),
    "sofa": FurnitureModel(sofa, has_front=True),
    "diningChair": FurnitureModel(dining_chair, has_front=True),
    "diningTable": FurnitureModel(dining_table, has_front=False),
    "coffeeTable": FurnitureModel(coffee_table, has_front=False),
    "desk": FurnitureModel(desk, has_front=False),
    "cabinet": FurnitureModel(cabinet, has_front=False),
    "bed": FurnitureModel(bed, has_front=True),
}
# The paper's seven: the rooms of ``qsn3d evaluate`` and the default training views draw from these.
CATEGORIES: tuple[str, ...] = tuple(FURNITURE)[:7]
# The furniture of ordinary rooms beyond the paper's (the bundled model is trained on all of them).
ROOM_CATEGORIES: tuple[str, ...] = tuple(FURNITURE)[7:]
ALL_CATEGORIES: tuple[str, ...] = tuple(FURNITURE)


def furniture_mesh(category: str, seed: int, variety: bool = False) -> Mesh:
    """The mesh of one piece of furniture in its local frame (origin on the floor, +y up, front +z).  With
    ``variety``, the instance may be one of the model's variants (chosen with the same seed)."""
    if category not in FURNITURE:
        raise ValueError(f"unknown category {category!r}; expected one of {', '.join(ALL_CATEGORIES)}")
    model = FURNITURE[category]
    rng = np.random.default_rng(seed)
    if variety and model.variants:
        return (model.build, *model.variants)[int(rng.integers(len(model.variants) + 1))](rng)
    return model.build(rng)
