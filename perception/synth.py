"""Synthetic Kinect v1 data: procedural furniture in a room, ray-cast from an RGB-D camera.

There is no Kinect here, so the perception pipeline (paper, Section 4.1) is developed and tested on
rendered scenes whose ground truth is known exactly.

Frames
------
*Camera frame* (what a Kinect delivers, and what :func:`render_layout` returns): metres, x right,
y down, z forward along the optical axis, origin at the optical centre.

*Observer floor frame* (the frame of ground truth, layouts and perceived objects): origin at the
camera's optical centre, axes levelled with the floor.  y is the floor normal pointing *down*, so the
floor is the plane ``y = camera height`` and a point h metres above the floor has ``y = height - h``;
z is the camera's optical axis projected onto the floor (forward); ``x = y × z`` points to the right.
Camera pitch and roll therefore never change left/right or foreground/background.

Layouts
-------
A layout is JSON-like data::

    {"camera": {"height": 1.0, "pitch_deg": 15, "roll_deg": 0},
     "walls": true,
     "objects": [{"category": "stool", "x": 0.1, "z": 1.8, "yaw_deg": 0, "seed": 3}]}

``pitch_deg`` > 0 tilts the camera down; ``roll_deg`` > 0 turns the camera's x axis downwards (the
image turns clockwise as seen from behind the camera).  ``x``, ``z`` place the centre of an object's
footprint on the floor.  ``yaw_deg`` is the direction the object's front faces: 0 faces the observer
(front = −z), positive yaw turns the front towards +x (the observer's right), so the facing vector is
``(sin yaw, 0, −cos yaw)``; 180 faces away from the observer.  ``seed`` chooses the object's
dimensions and proportions, so two stools with different seeds are different stools.  ``walls`` is
``false``, ``true`` (a back wall at z = 4.2 m and a left wall at x = −2.2 m) or a list of
``{"side": "back" | "left" | "right", "distance": metres}``.

Ground truth uses the scene format of perceived objects: ``centre`` is the centre of the object's
oriented bounding box, ``size`` is ``[width, height, depth]`` with width across and depth along the
object's own front direction (``height`` from the floor to its top), and ``facing`` is the front
direction for the four chair categories and ``None`` for stools, bins and tables.

An object may carry ``"colour": [r, g, b]`` (0-255); otherwise its colour is drawn, with its seed, from
its category's family (:data:`COLOUR_FAMILIES`: the white chair and the white table are white, the
wooden chair is wood, most stools are wood, the rest any colour).

Entry points: :func:`render_layout` (points and ground truth), :func:`render_scene` (also the
per-pixel labels: object index, ``LABEL_FLOOR``, ``LABEL_WALL`` or ``LABEL_NONE``, the registered colour
image, and a noiseless option), :func:`object_visibility` (how much of each object is not hidden by
others), :func:`render_training_views` (segmented-cluster-like single-object views),
:func:`layout_from_scene`, :func:`layout_truth` (ground truth without rendering), :func:`random_view`
and :func:`in_view`.

Sensor model (Kinect v1)
------------------------
640×480, fx = fy = 525, cx = 319.5, cy = 239.5.  Depth noise is Gaussian in disparity with an axial
standard deviation of 1.425e-3·z² m (Khoshelham and Elberink, 2012), then quantised to 1/8 pixel of
disparity (baseline × focal length = 0.075 m × 580 px, a step of about 2.9e-3·z² m).  Returns are
missing (NaN) nearer than 0.5 m, beyond 4.5 m and at grazing incidence (dropped with a probability
rising from 0 at 70° to 1 at 85°), plus 0.5 % random dropouts.  The colour image is registered to the
depth image (one colour per pixel): each surface's albedo lit by ambient light (35 %) and a light at the
camera (Lambert), an exposure per frame (±15 %) and Gaussian noise (σ = 0.02).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import open3d as o3d
from qsn3d.perception.camera import KINECT_V1

CATEGORIES: tuple[str, ...] = (
    "armChair",
    "officeChair",
    "stool",
    "rubbishBin",
    "wooden-chair",
    "white-chair",
    "white-table",
)
ORIENTED_CATEGORIES: frozenset[str] = frozenset({"armChair", "officeChair", "wooden-chair", "white-chair"})

WIDTH, HEIGHT = KINECT_V1.width, KINECT_V1.height
FX, FY, CX, CY = KINECT_V1.fx, KINECT_V1.fy, KINECT_V1.cx, KINECT_V1.cy
MIN_RANGE, MAX_RANGE = 0.5, 4.5
AXIAL_SIGMA_PER_Z2 = 1.425e-3  # m / m², Khoshelham and Elberink (2012)
DISPARITY_FOCAL_BASELINE = 580.0 * 0.075  # px·m, IR camera focal length × projector baseline
DISPARITY_STEP = 1.0 / 8.0  # px, Kinect v1 sub-pixel disparity resolution
GRAZING_START_DEG, GRAZING_END_DEG = 70.0, 85.0
DROPOUT_RATE = 0.005

DEFAULT_CAMERA: dict[str, float] = {"height": 1.0, "pitch_deg": 15.0, "roll_deg": 0.0}
DEFAULT_WALLS: tuple[dict[str, Any], ...] = (
    {"side": "back", "distance": 4.2},
    {"side": "left", "distance": 2.2},
)
WALL_HEIGHT = 2.6

# Labels of the per-pixel ``labels`` array besides object indices.
LABEL_FLOOR, LABEL_WALL, LABEL_NONE = -1, -2, -3


# --------------------------------------------------------------------------------------------
# Mesh parts, built in an object's local frame: origin on the floor at the footprint centre,
# +y up, +z the object's front, x = y × z.
# --------------------------------------------------------------------------------------------

Mesh = o3d.geometry.TriangleMesh


def _box(size: Sequence[float], centre: Sequence[float], tilt_x_deg: float = 0.0) -> Mesh:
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


def _cylinder(radius: float, height: float, base: Sequence[float], resolution: int = 24) -> Mesh:
    """A closed vertical cylinder standing on ``base`` (x, y, z of the bottom centre)."""
    mesh = Mesh.create_cylinder(radius=radius, height=height, resolution=resolution, split=1)
    mesh.rotate(mesh.get_rotation_matrix_from_xyz((-math.pi / 2, 0.0, 0.0)), center=(0.0, 0.0, 0.0))
    mesh.translate(np.asarray(base, dtype=float) + np.array([0.0, height / 2, 0.0]))
    return mesh


def _frustum_wall(radius_bottom: float, radius_top: float, height: float, resolution: int = 48) -> Mesh:
    """The open lateral surface of a vertical truncated cone standing on the origin (no caps)."""
    angles = np.linspace(0.0, 2 * np.pi, resolution, endpoint=False)
    ring = np.stack([np.cos(angles), np.zeros_like(angles), np.sin(angles)], axis=1)
    vertices = np.concatenate([ring * radius_bottom, ring * radius_top + [0.0, height, 0.0]])
    i = np.arange(resolution)
    j = (i + 1) % resolution
    triangles = np.concatenate([np.stack([i, j, i + resolution], 1), np.stack([j, j + resolution, i + resolution], 1)])
    return Mesh(o3d.utility.Vector3dVector(vertices), o3d.utility.Vector3iVector(triangles))


def _disc(radius: float, y: float, resolution: int = 48) -> Mesh:
    angles = np.linspace(0.0, 2 * np.pi, resolution, endpoint=False)
    vertices = np.concatenate(
        [[[0.0, y, 0.0]], np.stack([radius * np.cos(angles), np.full(resolution, y), radius * np.sin(angles)], 1)]
    )
    i = np.arange(resolution)
    triangles = np.stack([np.zeros(resolution, dtype=int), 1 + (i + 1) % resolution, 1 + i], 1)
    return Mesh(o3d.utility.Vector3dVector(vertices), o3d.utility.Vector3iVector(triangles))


def _combine(parts: Sequence[Mesh]) -> Mesh:
    mesh = Mesh()
    for part in parts:
        mesh += part
    return mesh


def _legs(
    rng: np.random.Generator, half_x: float, half_z: float, top: float, thickness: float, round_legs: bool
) -> list[Mesh]:
    """Four vertical legs from the floor to ``top`` at (±half_x, ±half_z)."""
    parts = []
    for sx in (-1, 1):
        for sz in (-1, 1):
            if round_legs:
                parts.append(_cylinder(thickness / 2, top, (sx * half_x, 0.0, sz * half_z), resolution=12))
            else:
                parts.append(_box((thickness, top, thickness), (sx * half_x, top / 2, sz * half_z)))
    return parts


# --------------------------------------------------------------------------------------------
# The seven categories of the paper (Section 6), each a family of shapes drawn from ``rng``.
# --------------------------------------------------------------------------------------------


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
        _box((width, base_top - leg_top, depth), (0.0, (base_top + leg_top) / 2, 0.0)),
        _box(
            (width - 2 * arm_width, seat_top - base_top, depth - back_thickness),
            (0.0, (seat_top + base_top) / 2, back_thickness / 2),
        ),
        _box(
            (width, back_top - base_top, back_thickness),
            (0.0, (back_top + base_top) / 2, -(depth - back_thickness) / 2),
            tilt_x_deg=-rng.uniform(0.0, 10.0),
        ),
    ]
    for side in (-1, 1):
        parts.append(
            _box(
                (arm_width, arm_top - base_top, depth),
                (side * (width - arm_width) / 2, (arm_top + base_top) / 2, 0.0),
            )
        )
    if not solid_base:
        inset = rng.uniform(0.03, 0.08)
        parts += _legs(rng, width / 2 - inset, depth / 2 - inset, leg_top, rng.uniform(0.04, 0.06), False)
    return _combine(parts)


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
        arm = _box((0.05, 0.04, arm_length), (0.0, base_y, arm_length / 2))
        arm.rotate(arm.get_rotation_matrix_from_xyz((0.0, angle, 0.0)), center=(0.0, 0.0, 0.0))
        parts.append(arm)
        tip = arm_length * np.array([math.sin(angle), 0.0, math.cos(angle)])
        parts.append(_cylinder(0.025, base_y - 0.02, tip, resolution=12))
    column_bottom = base_y
    parts.append(
        _cylinder(rng.uniform(0.025, 0.035), seat_top - seat_thickness - column_bottom, (0, column_bottom, 0))
    )
    parts.append(_box((seat_width, seat_thickness, seat_depth), (0.0, seat_top - seat_thickness / 2, 0.0)))
    parts.append(
        _box(
            (0.06, back_bottom - seat_top + seat_thickness + 0.04, 0.02),
            (0.0, (back_bottom + seat_top - seat_thickness) / 2 + 0.02, back_z - back_thickness / 2 - 0.01),
        )
    )
    parts.append(
        _box(
            (back_width, back_height, back_thickness),
            (0.0, back_bottom + back_height / 2, back_z),
            tilt_x_deg=-rng.uniform(0.0, 12.0),
        )
    )
    return _combine(parts)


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
        parts.append(_cylinder(half, seat_thickness, (0.0, seat_top - seat_thickness, 0.0), resolution=36))
    else:
        parts.append(_box((2 * half, seat_thickness, 2 * half), (0.0, seat_top - seat_thickness / 2, 0.0)))
    parts += _legs(rng, leg_offset, leg_offset, seat_top - seat_thickness, leg, rng.random() < 0.5)
    if rng.random() < 0.5:
        rung_y = rng.uniform(0.15, 0.3)
        for axis in range(2):
            for side in (-1, 1):
                size = (2 * leg_offset, 0.02, 0.02) if axis == 0 else (0.02, 0.02, 2 * leg_offset)
                centre = (0.0, rung_y, side * leg_offset) if axis == 0 else (side * leg_offset, rung_y, 0.0)
                parts.append(_box(size, centre))
    return _combine(parts)


def rubbish_bin(rng: np.random.Generator) -> Mesh:
    """An open cylinder (possibly slightly tapered): a wall without a top, and a bottom."""
    radius_bottom = rng.uniform(0.11, 0.18)
    radius_top = radius_bottom * rng.uniform(1.0, 1.25)
    height = rng.uniform(0.3, 0.5)
    return _combine([_frustum_wall(radius_bottom, radius_top, height), _disc(radius_bottom, 0.01)])


def wooden_chair(rng: np.random.Generator) -> Mesh:
    """Four legs, a seat, and a back of slats between the rear legs' upward posts."""
    width, depth = rng.uniform(0.4, 0.48), rng.uniform(0.4, 0.46)
    seat_top = rng.uniform(0.43, 0.48)
    seat_thickness = rng.uniform(0.02, 0.035)
    leg = rng.uniform(0.03, 0.045)
    back_top = rng.uniform(0.82, 1.0)
    half_x, half_z = width / 2 - leg / 2, depth / 2 - leg / 2
    seat_bottom = seat_top - seat_thickness
    parts = [_box((width, seat_thickness, depth), (0.0, seat_top - seat_thickness / 2, 0.0))]
    for sx in (-1, 1):
        parts.append(_box((leg, seat_bottom, leg), (sx * half_x, seat_bottom / 2, half_z)))
        parts.append(_box((leg, back_top, leg), (sx * half_x, back_top / 2, -half_z)))
    slat_thickness = rng.uniform(0.015, 0.02)
    span = 2 * half_x - leg
    if rng.random() < 0.7:  # horizontal slats (ladder back)
        n_slats = int(rng.integers(2, 6))
        slat_height = rng.uniform(0.04, 0.08)
        lowest = seat_top + rng.uniform(0.12, 0.2)
        for y in np.linspace(lowest, back_top - slat_height / 2, n_slats):
            parts.append(_box((span, slat_height, slat_thickness), (0.0, y, -half_z)))
    else:  # vertical spindles between a low rail and a top rail
        rail_height = rng.uniform(0.05, 0.08)
        parts.append(_box((span, rail_height, slat_thickness), (0.0, back_top - rail_height / 2, -half_z)))
        parts.append(_box((span, 0.03, slat_thickness), (0.0, seat_top + 0.06, -half_z)))
        n_spindles = int(rng.integers(3, 7))
        spindle_width = rng.uniform(0.02, 0.05)
        spindle_height = back_top - rail_height - seat_top - 0.06
        for x in np.linspace(-span / 2 + spindle_width, span / 2 - spindle_width, n_spindles):
            parts.append(
                _box(
                    (spindle_width, spindle_height, slat_thickness),
                    (x, seat_top + 0.06 + spindle_height / 2, -half_z),
                )
            )
    if rng.random() < 0.6:  # stretchers between the legs
        y = rng.uniform(0.1, 0.2)
        for sx in (-1, 1):
            parts.append(_box((0.02, 0.02, 2 * half_z), (sx * half_x, y, 0.0)))
    return _combine(parts)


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
    parts = [_box((width, seat_thickness, depth), (0.0, seat_top - seat_thickness / 2, 0.0))]
    splay = rng.uniform(0.0, 6.0)
    for sx in (-1, 1):
        for sz in (-1, 1):
            leg_mesh = _box((leg, seat_bottom, leg), (0.0, seat_bottom / 2, 0.0))
            tilt = np.radians([sz * splay, 0.0, -sx * splay])
            leg_mesh.rotate(leg_mesh.get_rotation_matrix_from_xyz(tilt), center=(0.0, seat_bottom, 0.0))
            leg_mesh.translate((sx * (width / 2 - leg), 0.0, sz * (depth / 2 - leg)))
            parts.append(leg_mesh)
    parts.append(
        _box(
            (width * rng.uniform(0.9, 1.0), back_height, back_thickness),
            (0.0, seat_top + rng.uniform(0.0, 0.05) + back_height / 2, -(depth - back_thickness) / 2),
            tilt_x_deg=-recline,
        )
    )
    return _combine(parts)


def white_table(rng: np.random.Generator) -> Mesh:
    """A round top on one central leg with a disc or cross-shaped base."""
    radius = rng.uniform(0.3, 0.5)
    top_thickness = rng.uniform(0.02, 0.04)
    top = rng.uniform(0.7, 0.76)
    leg_radius = rng.uniform(0.03, 0.05)
    base_thickness = rng.uniform(0.02, 0.04)
    parts = [
        _cylinder(radius, top_thickness, (0.0, top - top_thickness, 0.0), resolution=48),
        _cylinder(leg_radius, top - top_thickness - base_thickness, (0.0, base_thickness, 0.0)),
    ]
    if rng.random() < 0.6:
        parts.append(_cylinder(rng.uniform(0.2, 0.3), base_thickness, (0.0, 0.0, 0.0), resolution=36))
    else:
        foot = rng.uniform(0.22, 0.32)
        parts.append(_box((2 * foot, base_thickness, 0.05), (0.0, base_thickness / 2, 0.0)))
        parts.append(_box((0.05, base_thickness, 2 * foot), (0.0, base_thickness / 2, 0.0)))
    return _combine(parts)


FURNITURE: dict[str, Callable[[np.random.Generator], Mesh]] = {
    "armChair": arm_chair,
    "officeChair": office_chair,
    "stool": stool,
    "rubbishBin": rubbish_bin,
    "wooden-chair": wooden_chair,
    "white-chair": white_chair,
    "white-table": white_table,
}


def furniture_mesh(category: str, seed: int) -> Mesh:
    """The mesh of one piece of furniture in its local frame (origin on the floor, +y up, front +z)."""
    if category not in FURNITURE:
        raise ValueError(f"unknown category {category!r}; expected one of {', '.join(CATEGORIES)}")
    return FURNITURE[category](np.random.default_rng(seed))


# --------------------------------------------------------------------------------------------
# Colour (the RGB half of the RGB-D camera)
# --------------------------------------------------------------------------------------------

# Albedo families, as HSV ranges (hue in degrees, saturation, value).  The paper names two categories by
# their material: a white chair and a white table are white (a little warm or cold, never saturated), a
# wooden chair is wood (light beech to dark walnut); the paper's stool is "a wooden beech stool", so most
# stools are wood too.  Armchairs, office chairs and bins come in any colour: colour alone never tells
# them apart, nor a wooden chair from a stool, nor a white chair from a white table.
WHITE = ((0.0, 360.0), (0.0, 0.08), (0.82, 1.0))
WOOD = ((18.0, 42.0), (0.3, 0.75), (0.25, 0.8))
ANY = ((0.0, 360.0), (0.0, 0.85), (0.08, 0.95))
COLOUR_FAMILIES: dict[str, tuple[tuple[tuple[float, float], ...], ...]] = {
    "white-chair": (WHITE,),
    "white-table": (WHITE,),
    "wooden-chair": (WOOD,),
    "stool": (WOOD, WOOD, ANY),  # two in three wood
    "armChair": (ANY,),
    "officeChair": (ANY,),
    "rubbishBin": (ANY,),
}
AMBIENT = 0.35  # share of the light that does not depend on the surface's incidence
COLOUR_NOISE = 0.02  # standard deviation of the colour camera's noise, in [0, 1] units


def _hsv_to_rgb(hue_deg: float, saturation: float, value: float) -> np.ndarray:
    import colorsys

    return np.array(colorsys.hsv_to_rgb((hue_deg % 360.0) / 360.0, saturation, value))


def object_colour(category: str, seed: int, given: Sequence[float] | None = None) -> np.ndarray:
    """(1, 3) albedo in [0, 1] of one piece of furniture: ``given`` (a layout's ``"colour": [r, g, b]``,
    0-255) or drawn from its category's families with the instance's seed (the same instance always has
    the same colour)."""
    if given is not None:
        try:
            rgb = np.asarray(given, dtype=float)
        except (TypeError, ValueError):
            rgb = np.full(0, np.nan)
        if rgb.shape != (3,) or not np.isfinite(rgb).all() or (rgb < 0).any() or (rgb > 255).any():
            raise ValueError(f"an object's colour is [r, g, b] with values 0-255, got {given!r}")
        return (rgb / 255.0)[None, :]
    rng = np.random.default_rng([int(seed), 0xC0102])
    families = COLOUR_FAMILIES[category]
    hue, saturation, value = families[int(rng.integers(len(families)))]
    return _hsv_to_rgb(rng.uniform(*hue), rng.uniform(*saturation), rng.uniform(*value))[None, :]


def _room_colours(n_walls: int, seed: int) -> np.ndarray:
    """(1 + n_walls, 3): a floor (greys, wood, tiles) and walls (light, barely saturated) per frame."""
    rng = np.random.default_rng([int(seed), 0x500F])
    floor = _hsv_to_rgb(rng.uniform(0.0, 360.0), rng.uniform(0.0, 0.4), rng.uniform(0.2, 0.8))
    wall = _hsv_to_rgb(rng.uniform(0.0, 360.0), rng.uniform(0.0, 0.15), rng.uniform(0.7, 0.95))
    return np.vstack([floor, *([wall] * n_walls)])


def _shaded(albedo: np.ndarray, mesh_index: np.ndarray, cos_incidence: np.ndarray, rng: np.random.Generator,
            noise: bool) -> np.ndarray:
    """(N, 3) uint8: each pixel's albedo lit by ambient light and a light at the camera (Lambert), with an
    exposure per frame and, with ``noise``, Gaussian sensor noise."""
    hit = mesh_index >= 0
    light = AMBIENT + (1.0 - AMBIENT) * np.clip(cos_incidence, 0.0, 1.0)
    exposure = rng.uniform(0.85, 1.15) if noise else 1.0
    colours = np.zeros((len(mesh_index), 3))
    colours[hit] = albedo[mesh_index[hit]] * (light[hit] * exposure)[:, None]
    if noise:
        colours[hit] += rng.normal(0.0, COLOUR_NOISE, size=(int(hit.sum()), 3))
    return np.round(np.clip(colours, 0.0, 1.0) * 255.0).astype(np.uint8)


# --------------------------------------------------------------------------------------------
# Poses
# --------------------------------------------------------------------------------------------


def facing_from_yaw(yaw_deg: float) -> np.ndarray:
    """Unit front direction in the floor frame: yaw 0 faces the observer (−z), +90 faces +x."""
    yaw = math.radians(yaw_deg)
    return np.array([math.sin(yaw), 0.0, -math.cos(yaw)])


def yaw_from_facing(facing: Sequence[float]) -> float:
    """Inverse of :func:`facing_from_yaw`, in degrees in (−180, 180]."""
    return math.degrees(math.atan2(facing[0], -facing[2]))


def object_to_floor(x: float, z: float, yaw_deg: float, camera_height: float) -> np.ndarray:
    """4×4 transform of an object's local frame (y up, front +z) into the observer floor frame."""
    up = np.array([0.0, -1.0, 0.0])
    front = facing_from_yaw(yaw_deg)
    transform = np.eye(4)
    transform[:3, :3] = np.stack([np.cross(up, front), up, front], axis=1)
    transform[:3, 3] = (x, camera_height, z)
    return transform


def camera_to_floor_rotation(pitch_deg: float, roll_deg: float) -> np.ndarray:
    """3×3 rotation taking camera coordinates to the observer floor frame (columns: camera axes)."""
    pitch, roll = math.radians(pitch_deg), math.radians(roll_deg)
    x_axis = np.array([1.0, 0.0, 0.0])
    y_axis = np.array([0.0, math.cos(pitch), -math.sin(pitch)])
    z_axis = np.array([0.0, math.sin(pitch), math.cos(pitch)])
    x_rolled = math.cos(roll) * x_axis + math.sin(roll) * y_axis
    y_rolled = -math.sin(roll) * x_axis + math.cos(roll) * y_axis
    return np.stack([x_rolled, y_rolled, z_axis], axis=1)


def pixel_rays() -> np.ndarray:
    """(480*640, 3) ray directions in camera coordinates with unit z (so a hit distance is a depth)."""
    v, u = np.mgrid[0:HEIGHT, 0:WIDTH]
    return np.stack([(u.ravel() - CX) / FX, (v.ravel() - CY) / FY, np.ones(u.size)], axis=1)


# --------------------------------------------------------------------------------------------
# Rendering
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Camera:
    height: float = 1.0
    pitch_deg: float = 15.0
    roll_deg: float = 0.0

    @classmethod
    def from_layout(cls, camera: Mapping[str, float] | None) -> Camera:
        merged = {**DEFAULT_CAMERA, **(camera or {})}
        return cls(float(merged["height"]), float(merged["pitch_deg"]), float(merged["roll_deg"]))

    @property
    def camera_to_floor(self) -> np.ndarray:
        transform = np.eye(4)
        transform[:3, :3] = camera_to_floor_rotation(self.pitch_deg, self.roll_deg)
        return transform


@dataclass(frozen=True)
class RenderedScene:
    """A rendered frame and everything known about it."""

    points: np.ndarray  # (480*640, 3) camera coordinates, NaN where the sensor has no return
    objects: list[dict[str, Any]]  # ground truth, scene format, observer floor frame
    labels: np.ndarray  # (480*640,) object index, or LABEL_FLOOR / LABEL_WALL / LABEL_NONE
    camera: Camera
    colours: np.ndarray | None = None  # (480*640, 3) uint8 RGB of the registered colour image, 0 where no return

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
            wall_meshes.append(_box((16.0, WALL_HEIGHT, 0.05), (0.0, wall_centre_y, distance + 0.025)))
        elif side in ("left", "right"):
            sign = -1.0 if side == "left" else 1.0
            wall_meshes.append(_box((0.05, WALL_HEIGHT, 20.0), (sign * (distance + 0.025), wall_centre_y, 0.0)))
            if side == "left":
                x_min = max(x_min, -distance)
            else:
                x_max = min(x_max, distance)
        else:
            raise ValueError(f"unknown wall side {side!r}; expected 'back', 'left' or 'right'")
    floor = _box((x_max - x_min, 0.02, z_max + 2.0), ((x_max + x_min) / 2, camera_height + 0.01, z_max / 2 - 1.0))
    return floor, wall_meshes


def _walls_of(layout: Mapping[str, Any]) -> list[Mapping[str, Any]]:
    walls = layout.get("walls", False)
    if walls is True:
        return list(DEFAULT_WALLS)
    if walls is False or walls is None:
        return []
    return list(walls)


def ground_truth(
    category: str, mesh_local: Mesh, x: float, z: float, yaw_deg: float, camera_height: float, index: int
) -> dict[str, Any]:
    """Scene-format ground truth of one object placed on the floor."""
    vertices = np.asarray(mesh_local.vertices)
    low, high = vertices.min(axis=0), vertices.max(axis=0)
    centre_local = np.append((low + high) / 2, 1.0)
    centre = object_to_floor(x, z, yaw_deg, camera_height) @ centre_local
    facing = facing_from_yaw(yaw_deg) if category in ORIENTED_CATEGORIES else None
    return {
        "id": f"object_{index}",
        "category": category,
        "confidence": 1.0,
        "centre": [round(float(c), 4) for c in centre[:3]],
        "size": [round(float(high[0] - low[0]), 4), round(float(high[1]), 4), round(float(high[2] - low[2]), 4)],
        "facing": None if facing is None else [round(float(f), 6) for f in facing],
    }


def _sensor_model(
    depth: np.ndarray, cos_incidence: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """Kinect v1 depth from true depth: noise in disparity, 1/8 px quantisation, missing returns."""
    disparity = DISPARITY_FOCAL_BASELINE / depth
    sigma_disparity = AXIAL_SIGMA_PER_Z2 * DISPARITY_FOCAL_BASELINE  # σ_z = z²/(f·b)·σ_d
    disparity = disparity + rng.normal(0.0, sigma_disparity, size=depth.shape)
    disparity = np.round(disparity / DISPARITY_STEP) * DISPARITY_STEP
    with np.errstate(divide="ignore", invalid="ignore"):
        measured = DISPARITY_FOCAL_BASELINE / disparity
    incidence = np.degrees(np.arccos(np.clip(cos_incidence, 0.0, 1.0)))
    drop_probability = np.clip((incidence - GRAZING_START_DEG) / (GRAZING_END_DEG - GRAZING_START_DEG), 0, 1)
    missing = (
        ~np.isfinite(measured)
        | (measured < MIN_RANGE)
        | (measured > MAX_RANGE)
        | (rng.random(depth.shape) < np.maximum(drop_probability, DROPOUT_RATE))
    )
    return np.where(missing, np.nan, measured)


def _ray_scene(meshes: Sequence[Mesh]) -> tuple[o3d.t.geometry.RaycastingScene, np.ndarray]:
    """A ray-casting scene of ``meshes``, and the table from Open3D's geometry ids to mesh indices (its
    last entry, -1, is where a missing hit's id is clipped to)."""
    scene = o3d.t.geometry.RaycastingScene()
    ids = [scene.add_triangles(o3d.t.geometry.TriangleMesh.from_legacy(mesh)) for mesh in meshes]
    lookup = np.full(max(ids) + 2, -1, dtype=np.int64)
    lookup[np.asarray(ids)] = np.arange(len(meshes))
    return scene, lookup


def _camera_rays(directions_camera: np.ndarray, camera: Camera) -> tuple[np.ndarray, o3d.core.Tensor]:
    """Camera-frame ray directions turned into the floor frame, and the rays (from the camera at the
    origin) as Open3D wants them."""
    rotation = camera_to_floor_rotation(camera.pitch_deg, camera.roll_deg)
    directions_floor = directions_camera @ np.ascontiguousarray(rotation.T)
    rays = np.concatenate([np.zeros_like(directions_floor), directions_floor], axis=1).astype(np.float32)
    return directions_floor, o3d.core.Tensor(rays)


def _raycast(
    meshes: Sequence[Mesh], camera: Camera, rng: np.random.Generator, noise: bool = True
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cast one ray per pixel into ``meshes`` (floor frame); returns camera points, mesh index and the
    cosine of each ray's incidence on the surface it hit."""
    scene, lookup = _ray_scene(meshes)
    directions_camera = pixel_rays()
    directions_floor, rays = _camera_rays(directions_camera, camera)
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
        depth = _sensor_model(np.where(hit, depth, np.inf), cos_incidence, rng)
    else:
        depth = np.where(hit & (depth >= MIN_RANGE) & (depth <= MAX_RANGE), depth, np.nan)
    points = directions_camera * depth[:, None]
    return points, mesh_index, cos_incidence


def _placed_objects(layout: Mapping[str, Any], camera: Camera) -> tuple[list[Mesh], list[dict[str, Any]]]:
    """The layout's furniture meshes in the floor frame, and their ground truth."""
    meshes: list[Mesh] = []
    objects = []
    for index, spec in enumerate(layout.get("objects", [])):
        category = spec["category"]
        x, z = float(spec["x"]), float(spec["z"])
        yaw = float(spec.get("yaw_deg", 0.0))
        local = furniture_mesh(category, int(spec.get("seed", index)))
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
    meshes, _ = _placed_objects(layout, camera)
    if not meshes:
        return []
    scene, lookup = _ray_scene(meshes)
    _, rays = _camera_rays(pixel_rays().reshape(HEIGHT, WIDTH, 3)[::step, ::step].reshape(-1, 3), camera)
    first = scene.cast_rays(rays)["geometry_ids"].numpy().astype(np.int64)
    seen = np.bincount(lookup[np.minimum(first, len(lookup) - 1)] + 1, minlength=len(meshes) + 1)[1:]
    crossings = scene.list_intersections(rays)
    pairs = np.unique(crossings["ray_ids"].numpy().astype(np.int64) * len(lookup)
                      + crossings["geometry_ids"].numpy().astype(np.int64))
    crossed = np.bincount(lookup[pairs % len(lookup)], minlength=len(meshes))
    return [round(float(a) / float(b), 4) if b else 0.0 for a, b in zip(seen, crossed, strict=True)]


def render_scene(layout: Mapping[str, Any], seed: int, noise: bool = True) -> RenderedScene:
    """Render a layout as one organised 640×480 Kinect frame, with ground truth and pixel labels."""
    camera = Camera.from_layout(layout.get("camera"))
    floor, walls = _floor_and_walls(camera.height, _walls_of(layout))
    meshes, objects = _placed_objects(layout, camera)
    points, mesh_index, cos_incidence = _raycast([*meshes, floor, *walls], camera, np.random.default_rng(seed), noise)
    n_objects = len(meshes)
    labels = np.where(
        mesh_index < 0,
        LABEL_NONE,
        np.where(mesh_index < n_objects, mesh_index, np.where(mesh_index == n_objects, LABEL_FLOOR, LABEL_WALL)),
    )
    labels = np.where(np.isfinite(points[:, 0]), labels, LABEL_NONE)
    albedo = np.vstack([
        *[object_colour(spec["category"], int(spec.get("seed", index)), spec.get("colour"))
          for index, spec in enumerate(layout.get("objects", []))],
        *_room_colours(len(walls), seed),
    ])
    colours = _shaded(albedo, mesh_index, cos_incidence, np.random.default_rng([seed, 0xC010]), noise)
    colours[labels == LABEL_NONE] = 0
    return RenderedScene(points=points, objects=objects, labels=labels, camera=camera, colours=colours)


def render_layout(layout: Mapping[str, Any], seed: int) -> tuple[np.ndarray, list[dict[str, Any]]]:
    """``(points, ground_truth_objects)``: an organised (480*640, 3) camera-frame cloud with NaN for
    missing returns, and the scene-format ground truth in the observer floor frame."""
    rendered = render_scene(layout, seed)
    return rendered.points, rendered.objects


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


# --------------------------------------------------------------------------------------------
# Training views (paper, Fig. 4): single objects from many viewpoints, cropped like a cluster
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TrainingView:
    points: np.ndarray  # (M, 3) camera coordinates of the object's visible points
    truth: dict[str, Any]  # scene-format ground truth in the observer floor frame
    camera: Camera
    distance: float  # horizontal distance from the camera to the object, metres
    azimuth_deg: float  # bearing of the object from the optical axis, positive to the right
    colours: np.ndarray | None = None  # (M, 3) uint8 RGB of those points


def random_view(
    category: str,
    rng: np.random.Generator,
    *,
    height: tuple[float, float] = (0.6, 1.6),
    pitch_deg: tuple[float, float] = (0.0, 40.0),
    roll_deg: tuple[float, float] = (-10.0, 10.0),
    distance: tuple[float, float] = (1.0, 4.0),
    azimuth_deg: tuple[float, float] = (-22.0, 22.0),
) -> tuple[dict[str, Any], float, float]:
    """``(layout, distance, azimuth)``: one object of ``category`` at a random horizontal distance and
    bearing (degrees, positive to the right) from a random camera, with a random yaw and instance."""
    camera = {
        "height": float(rng.uniform(*height)),
        "pitch_deg": float(rng.uniform(*pitch_deg)),
        "roll_deg": float(rng.uniform(*roll_deg)),
    }
    along = float(rng.uniform(*distance))
    bearing = float(rng.uniform(*azimuth_deg))
    item = {
        "category": category,
        "x": along * math.sin(math.radians(bearing)),
        "z": along * math.cos(math.radians(bearing)),
        "yaw_deg": float(rng.uniform(-180.0, 180.0)),
        "seed": int(rng.integers(2**31)),
    }
    return {"camera": camera, "objects": [item]}, along, bearing


def layout_truth(layout: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The ground truth of a layout without rendering it."""
    camera = Camera.from_layout(layout.get("camera"))
    return [
        ground_truth(
            item["category"],
            furniture_mesh(item["category"], int(item.get("seed", index))),
            float(item["x"]),
            float(item["z"]),
            float(item.get("yaw_deg", 0.0)),
            camera.height,
            index,
        )
        for index, item in enumerate(layout.get("objects", []))
    ]


def render_training_views(
    category: str,
    n: int,
    seed: int,
    *,
    voxel: float | None = 0.01,
    floor_margin: float = 0.02,
    min_points: int = 150,
) -> list[TrainingView]:
    """``n`` single-object views of ``category``: each a different instance (dimensions drawn anew),
    yaw, distance (1–4 m), bearing, camera height (0.6–1.6 m), pitch (0–40°) and roll (±10°).

    Each view keeps only the object's own returns more than ``floor_margin`` above the floor and is
    voxel-downsampled like the live pipeline, so it looks like a segmented cluster.
    """
    if category not in FURNITURE:
        raise ValueError(f"unknown category {category!r}; expected one of {', '.join(CATEGORIES)}")
    rng = np.random.default_rng(seed)
    views: list[TrainingView] = []
    attempts = 0
    while len(views) < n:
        attempts += 1
        if attempts > 20 * n + 20:
            raise RuntimeError(f"could not render {n} visible views of {category}")
        layout, distance, azimuth = random_view(category, rng)
        camera = Camera.from_layout(layout["camera"])
        rendered = render_scene(layout, int(rng.integers(2**31)))
        points = rendered.points[rendered.labels == 0]
        colours = rendered.colours[rendered.labels == 0]
        heights = camera.height - points @ camera.camera_to_floor[1, :3]
        points, colours = points[heights > floor_margin], colours[heights > floor_margin]
        if voxel:
            from qsn3d.perception.pipeline import voxel_grid

            points, _, one = voxel_grid(points, voxel)
            colours = colours[one]
        if len(points) < min_points:
            continue
        views.append(TrainingView(points, rendered.objects[0], camera, distance, azimuth, colours))
    return views


# --------------------------------------------------------------------------------------------
# Scenes back to layouts
# --------------------------------------------------------------------------------------------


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
