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
direction for the four chair categories, the dining chair, the sofa and the bed, and ``None`` for stools,
bins, tables, desks and cabinets (each furniture model says whether it has a front:
:data:`.furniture.FURNITURE`).  An object with ``"variety": true`` may be one of its model's variants
(:func:`furniture_mesh`; training only).

An object may carry ``"colour": [r, g, b]`` (0-255); otherwise its colour is drawn, with its seed, from
its category's family (:data:`.colour.COLOUR_FAMILIES`: the white chair and the white table are white, the
wooden chair is wood, most stools are wood, the rest any colour).

Entry points: :func:`render_layout` (points and ground truth), :func:`render_scene` (also the
per-pixel labels: object index, ``LABEL_FLOOR``, ``LABEL_WALL`` or ``LABEL_NONE``, the registered colour
image, and a noiseless option), :func:`object_visibility` (how much of each object is not hidden by
others), :func:`render_training_views` (segmented-cluster-like single-object views),
:func:`layout_from_scene`, :func:`layout_truth` (ground truth without rendering), :func:`random_view`
and :func:`in_view`.

Modules, in the order of the data's path: :mod:`.meshes` (mesh parts), :mod:`.furniture` (the
procedural models: the paper's seven, ``CATEGORIES``, the furniture of ordinary rooms, ``ROOM_CATEGORIES``,
and both, ``ALL_CATEGORIES``), :mod:`.colour` (albedo and the colour image), :mod:`.poses` (object and
camera poses), :mod:`.sensor` (the Kinect v1's pixels and depth noise; the opt-in realistic profiles,
``render_scene(..., sensor="realistic")``), :mod:`.clutter` (things on the floor that are not furniture,
``LABEL_CLUTTER``), :mod:`.raycast` (one ray per pixel),
:mod:`.truth` (ground truth and layouts from scenes), :mod:`.scene` (a layout rendered as one frame) and
:mod:`.views` (training views).  Everything above is importable from this package.
"""

from __future__ import annotations

from qsn3d.perception.synth.colour import AMBIENT, COLOUR_FAMILIES, COLOUR_NOISE, object_colour
from qsn3d.perception.synth.furniture import (
    ALL_CATEGORIES,
    CATEGORIES,
    FURNITURE,
    ROOM_CATEGORIES,
    FurnitureModel,
    furniture_mesh,
)
from qsn3d.perception.synth.meshes import Mesh
from qsn3d.perception.synth.poses import (
    DEFAULT_CAMERA,
    Camera,
    camera_to_floor_rotation,
    facing_from_yaw,
    object_to_floor,
    yaw_from_facing,
)
from qsn3d.perception.synth.scene import (
    DEFAULT_WALLS,
    LABEL_CLUTTER,
    LABEL_FLOOR,
    LABEL_NONE,
    LABEL_WALL,
    WALL_HEIGHT,
    RenderedScene,
    object_visibility,
    render_layout,
    render_scene,
)
from qsn3d.perception.synth.sensor import (
    AXIAL_SIGMA_PER_Z2,
    CX,
    CY,
    DISPARITY_FOCAL_BASELINE,
    DISPARITY_STEP,
    DROPOUT_RATE,
    FX,
    FY,
    GRAZING_END_DEG,
    GRAZING_START_DEG,
    HEIGHT,
    MAX_RANGE,
    MIN_RANGE,
    PROFILES,
    WIDTH,
    SensorProfile,
    depth_statistics,
    pixel_rays,
    sensor_profile,
)
from qsn3d.perception.synth.truth import box_corners, ground_truth, in_view, layout_from_scene, layout_truth
from qsn3d.perception.synth.views import TrainingView, random_view, render_training_views

__all__ = [
    "ALL_CATEGORIES",
    "AMBIENT",
    "AXIAL_SIGMA_PER_Z2",
    "CATEGORIES",
    "COLOUR_FAMILIES",
    "COLOUR_NOISE",
    "CX",
    "CY",
    "DEFAULT_CAMERA",
    "DEFAULT_WALLS",
    "DISPARITY_FOCAL_BASELINE",
    "DISPARITY_STEP",
    "DROPOUT_RATE",
    "FURNITURE",
    "FX",
    "FY",
    "GRAZING_END_DEG",
    "GRAZING_START_DEG",
    "HEIGHT",
    "LABEL_CLUTTER",
    "LABEL_FLOOR",
    "LABEL_NONE",
    "LABEL_WALL",
    "MAX_RANGE",
    "MIN_RANGE",
    "PROFILES",
    "ROOM_CATEGORIES",
    "WALL_HEIGHT",
    "WIDTH",
    "Camera",
    "FurnitureModel",
    "Mesh",
    "RenderedScene",
    "SensorProfile",
    "TrainingView",
    "box_corners",
    "camera_to_floor_rotation",
    "depth_statistics",
    "facing_from_yaw",
    "furniture_mesh",
    "ground_truth",
    "in_view",
    "layout_from_scene",
    "layout_truth",
    "object_colour",
    "object_to_floor",
    "object_visibility",
    "pixel_rays",
    "random_view",
    "render_layout",
    "render_scene",
    "render_training_views",
    "sensor_profile",
    "yaw_from_facing",
]
