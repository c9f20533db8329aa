"""Pictures of a scene: the paper's top view (Figs. 6 and 7) and the camera's view.

``render_scene(scene, path)`` writes a PNG or SVG; ``scene_figure`` returns the matplotlib figure
for callers that want to draw more on it. Every qualitative element of the picture comes from the
knowledge base: the parameter values (sector bounds, d_n, vagueness) from ``kb/params.pl`` and the
facts (locations, distances, close objects) from :func:`kb.api.derive`, so that the picture and
``qsn3d facts`` never disagree.

Top view: the floor from above, x to the right and z up the page, the observer at the origin. The
LoRS bounds are rays from the observer at the angles ``location_angles`` (θ = atan2(z, −x), 0° on
the observer's left); the DRS bounds d_n are lines of constant depth z (section 4.2). Each object is
its footprint (width × depth, turned to its facing) with an arrow for its front; close objects are
linked.

Camera view: a Kinect v1 image (640×480, fx = fy = 525). With a ``cloud`` (``{"points": (N, 3)
camera frame, "labels": (N,) cluster index, -1 floor, other negatives for anything else}``; cluster i
is the scene's object i) the points are projected and coloured by cluster; without one, each
object's box is projected from a camera at the observer frame's origin looking along +z, and so, in
grey and dashed, is the box of each cluster perception set aside (the scene's ``rejected``: clutter,
unsure, a wall piece, a size no likely category has), which is no object and has no facts.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # no screen: pictures go to files

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch, Polygon, Wedge  # noqa: E402
from matplotlib.text import Text  # noqa: E402
from matplotlib.transforms import Bbox  # noqa: E402
from qsn3d.kb import api, prolog  # noqa: E402
from qsn3d.kb.scene_format import validate_params, validate_scene  # noqa: E402
from qsn3d.perception.camera import KINECT_V1  # noqa: E402

VIEWS = ("top", "camera", "both")
FORMATS = (".png", ".svg")
DPI = 100
# Figure sizes in inches; at DPI these are the pictures' sizes in pixels.
FIGURE_SIZES = {"top": (10.0, 8.0), "camera": (10.0, 6.0), "both": (18.0, 7.6)}

# The paper's RGB-D camera (perception/camera.py holds its intrinsics).
IMAGE_WIDTH, IMAGE_HEIGHT = KINECT_V1.width, KINECT_V1.height
FX, FY, CX, CY = KINECT_V1.fx, KINECT_V1.fy, KINECT_V1.cx, KINECT_V1.cy
NEAR = 0.1  # metres: box edges nearer than this to the camera plane are clipped

RENDER_PARAMETERS = (
    "location_labels",
    "location_angles",
    "distance_labels",
    "distance_bounds",
    "location_vagueness",
    "distance_vagueness",
    "close_distance",
)
# The overrides travel as [Name, Value] pairs of strings and numbers; Prolog wants Name=Value atoms.
_PARAMETER_GOAL = (
    "findall(_N=_V, (member([_N0, _V], Overrides), atom_string(_N, _N0)), _Ps), "
    "qsn3d_params:check_params(_Ps), "
    "findall([_Name, _Value], (member(_Name0, Names), atom_string(_Name, _Name0), "
    "qsn3d_params:param(_Ps, _Name, _Value)), Values)"
)

FLOOR_GREY = (0.72, 0.72, 0.72)
OTHER_GREY = (0.88, 0.88, 0.88)
REJECTED_GREY = (0.62, 0.62, 0.62)  # the boxes of clusters set aside (no objects)
REGION_COLOUR = "0.35"
BOUND_COLOUR = "0.15"
VAGUE_COLOUR = (1.0, 0.65, 0.0, 0.22)
LINK_COLOUR = "tab:purple"
LABEL_PAD_PX = 4.0  # gap kept between two labels, display pixels


# --------------------------------------------------------------------------------------------
# What the knowledge base says
# --------------------------------------------------------------------------------------------


def knowledge_base_parameters(scene: dict[str, Any], params: dict[str, Any] | None = None) -> dict[str, Any]:
    """The values of the parameters a picture needs, as kb/params.pl gives them for ``scene``.

    ``params`` overrides the scene's own ``params``, which override the defaults (as in
    :func:`kb.api.derive`).
    """
    overrides = validate_params(params or {})
    own = validate_params(scene.get("params"))
    # The same precedence as qsn3d_model:override_params/3: the caller's first, then the scene's.
    pairs = [[name, value] for name, value in overrides.items()]
    pairs += [[name, value] for name, value in own.items() if name not in overrides]
    try:
        answer = prolog.query_once(_PARAMETER_GOAL, Overrides=pairs, Names=list(RENDER_PARAMETERS))
    except prolog.PrologError as error:
        raise ValueError(f"invalid parameters: {error}") from None
    if answer is None:
        raise ValueError("the knowledge base has no value for a parameter of the picture")
    values = {name: value for name, value in answer["Values"]}
    values["location_labels"] = [str(label) for label in values["location_labels"]]
    values["distance_labels"] = [str(label) for label in values["distance_labels"]]
    values["location_angles"] = [float(a) for a in values["location_angles"]]
    values["distance_bounds"] = [float(b) for b in values["distance_bounds"]]
    for name in ("location_vagueness", "distance_vagueness", "close_distance"):
        values[name] = float(values[name])
    return values


def _facts_by_object(terms: list[list[Any]]) -> dict[str, dict[str, Any]]:
    """location, distance and orientation of each object, from the [predicate, args...] terms."""
    facts: dict[str, dict[str, Any]] = {}
    for term in terms:
        predicate, args = term[0], term[1:]
        if predicate == "location_wrt_observer":
            facts.setdefault(str(args[0]), {})["location"] = str(args[1])
        elif predicate == "distance_wrt_observer":
            facts.setdefault(str(args[0]), {})["distance"] = str(args[1])
        elif predicate == "is_oriented":
            facts.setdefault(str(args[1]), {})["orientation"] = str(args[2])
    return facts


def _close_pairs(terms: list[list[Any]]) -> list[tuple[str, str]]:
    """Each close_object pair once (the relation is symmetric), in the order of the facts."""
    pairs: list[tuple[str, str]] = []
    seen: set[frozenset[str]] = set()
    for term in terms:
        if term[0] == "close_object":
            key = frozenset((str(term[1]), str(term[2])))
            if key not in seen:
                seen.add(key)
                pairs.append((str(term[1]), str(term[2])))
    return pairs


# --------------------------------------------------------------------------------------------
# Label placement
# --------------------------------------------------------------------------------------------


def _text_extent(text: Text, renderer: Any) -> Bbox:
    """The display box of a label, its background patch included (an annotation's leader line not)."""
    extent = Text.get_window_extent(text, renderer)
    patch = text.get_bbox_patch()
    if patch is not None:
        text.update_bbox_position_size(renderer)
        extent = Bbox.union([extent, patch.get_window_extent(renderer)])
    return extent


def _overlaps(box: np.ndarray, others: np.ndarray, pad: float) -> bool:
    """Whether box (x0, y0, x1, y1) comes within ``pad`` of any row of ``others``."""
    if len(others) == 0:
        return False
    return bool(np.any(
        (box[0] < others[:, 2] + pad) & (others[:, 0] < box[2] + pad)
        & (box[1] < others[:, 3] + pad) & (others[:, 1] < box[3] + pad)
    ))


def place_labels(
    ax: Any,
    anchors: Sequence[Sequence[float]],
    texts: Sequence[str],
    *,
    obstacles: Sequence[Text] = (),
    avoid: Sequence[Any] = (),
    offset_px: float = 14.0,
    gids: Sequence[str | None] | None = None,
    **text_kwargs: Any,
) -> list[Text]:
    """Labels ``texts`` for the points ``anchors`` (data coordinates) whose boxes do not overlap.

    Each label goes just above its anchor when that place is free; otherwise it is nudged to the
    nearest free place on rings of growing radius around the anchor (inside the axes when there is
    one), with a leader line back to the anchor. ``obstacles`` are texts already on the axes that
    labels must not cover; ``avoid`` are artists (footprints, arrows) that they cover only when
    there is no free place near the anchor. The axes' limits and position must be final: placement works in display
    coordinates.
    """
    figure = ax.figure
    renderer = figure.canvas.get_renderer()
    placed: list[np.ndarray] = [np.asarray(_text_extent(t, renderer).extents) for t in obstacles]
    covered = np.array([artist.get_window_extent(renderer).extents for artist in avoid]).reshape(-1, 4)
    axes_box = ax.get_window_extent(renderer).extents
    to_display = ax.transData.transform
    to_data = ax.transData.inverted().transform
    style = {"ha": "center", "va": "center", "fontsize": 9, "zorder": 6,
             "bbox": {"boxstyle": "round,pad=0.25", "facecolor": "white", "edgecolor": "0.6", "alpha": 0.9}}
    style.update(text_kwargs)
    labels: list[Text] = []
    for index, (anchor, string) in enumerate(zip(anchors, texts, strict=True)):
        anchor_px = to_display(np.asarray(anchor, dtype=float))
        label = ax.annotate(string, xy=tuple(anchor), xytext=tuple(anchor), textcoords="data",
                            annotation_clip=False,
                            arrowprops={"arrowstyle": "-", "color": "0.45", "lw": 0.8, "shrinkA": 0, "shrinkB": 2},
                            **style)
        if gids is not None and gids[index]:
            label.set_gid(gids[index])
        label.draw(renderer)  # lays out the text so that its extent is known
        extent = _text_extent(label, renderer).extents
        half = np.array([(extent[2] - extent[0]) / 2, (extent[3] - extent[1]) / 2])
        preferred = anchor_px + (0.0, offset_px + half[1])
        centre = _free_place(anchor_px, preferred, half, np.array(placed).reshape(-1, 4), covered, axes_box)
        label.xyann = tuple(to_data(centre))
        # A leader line only for a label nudged away from its anchor.
        label.arrow_patch.set_visible(bool(np.hypot(*(centre - preferred)) > 1.0))
        label.draw(renderer)
        placed.append(np.asarray(_text_extent(label, renderer).extents))
        labels.append(label)
    return labels


def _free_place(anchor: np.ndarray, preferred: np.ndarray, half: np.ndarray, placed: np.ndarray,
                covered: np.ndarray, axes_box: np.ndarray) -> np.ndarray:
    """The centre of a box of half-size ``half`` that overlaps no box of ``placed`` (display pixels).

    ``preferred`` if it is free, else the nearest free place on rings around ``anchor``: first one
    inside ``axes_box`` that also misses ``covered`` (within a few rings), then one inside the axes,
    then any.
    """
    step = max(2 * half[1], 12.0)
    candidates = [preferred]
    for ring in range(1, 60):
        radius = ring * step
        for k in range(16):
            angle = math.pi / 2 + 2 * math.pi * k / 16
            candidates.append(anchor + radius * np.array([1.6 * math.cos(angle), math.sin(angle)]))
    near = 1 + 16 * 6  # the preferred place and six rings
    inside_free: np.ndarray | None = None
    outside_free: np.ndarray | None = None
    for number, centre in enumerate(candidates):
        box = np.concatenate([centre - half, centre + half])
        if _overlaps(box, placed, LABEL_PAD_PX):
            continue
        inside = (box[0] >= axes_box[0] and box[1] >= axes_box[1]
                  and box[2] <= axes_box[2] and box[3] <= axes_box[3])
        if inside and number < near and not _overlaps(box, covered, 0.0):
            return centre
        if inside and inside_free is None:
            inside_free = centre
        if outside_free is None:
            outside_free = centre
        if number >= near and inside_free is not None:
            return inside_free
    if inside_free is not None:
        return inside_free
    if outside_free is not None:
        return outside_free
    # Everything near is taken: stack above the highest box, which nothing can overlap.
    top = placed[:, 3].max() if len(placed) else anchor[1]
    return np.array([anchor[0], top + LABEL_PAD_PX + half[1] + 1.0])


# --------------------------------------------------------------------------------------------
# Geometry
# --------------------------------------------------------------------------------------------


def _object_axes(obj: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """Unit (right, front) vectors of an object's footprint in the x-z plane."""
    facing = obj.get("facing")
    if facing is None:
        return np.array([1.0, 0.0]), np.array([0.0, 1.0])
    front = np.array([facing[0], facing[2]], dtype=float)
    front /= np.linalg.norm(front)
    return np.array([front[1], -front[0]]), front


def footprint(obj: dict[str, Any]) -> np.ndarray:
    """(4, 2) corners (x, z) of an object's footprint: size[0] across, size[2] along its front."""
    right, front = _object_axes(obj)
    centre = np.array([obj["centre"][0], obj["centre"][2]], dtype=float)
    half_width, half_depth = obj["size"][0] / 2, obj["size"][2] / 2
    signs = np.array([(-1, -1), (1, -1), (1, 1), (-1, 1)], dtype=float)
    return centre + signs[:, :1] * half_width * right + signs[:, 1:] * half_depth * front


def box_corners(obj: dict[str, Any]) -> np.ndarray:
    """(8, 3) corners of an object's box in the observer frame; corners 0-3 bottom, 4-7 top."""
    corners_xz = footprint(obj)
    y, half_height = obj["centre"][1], obj["size"][1] / 2
    bottom = np.column_stack([corners_xz[:, 0], np.full(4, y + half_height), corners_xz[:, 1]])
    top = np.column_stack([corners_xz[:, 0], np.full(4, y - half_height), corners_xz[:, 1]])
    return np.vstack([bottom, top])


# Corners 2, 3 (bottom) and 7, 6 (top) are on the side along the object's front (see footprint).
FRONT_FACE = [2, 3, 7, 6]
BOX_EDGES = [(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4), (0, 4), (1, 5), (2, 6), (3, 7)]


def project(points: np.ndarray) -> np.ndarray:
    """(N, 2) pixel coordinates (u, v) of camera-frame points (N, 3) with z > 0 (pinhole, Kinect v1)."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    return np.column_stack([FX * points[:, 0] / points[:, 2] + CX, FY * points[:, 1] / points[:, 2] + CY])


def _clipped_segment(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The part of segment a-b in front of the camera (z >= NEAR), or None."""
    if a[2] < NEAR and b[2] < NEAR:
        return None
    if a[2] < NEAR or b[2] < NEAR:
        t = (NEAR - a[2]) / (b[2] - a[2])
        cut = a + t * (b - a)
        return (cut, b) if a[2] < NEAR else (a, cut)
    return a, b


def _ray_end(angle_deg: float, limits: tuple[float, float, float, float]) -> np.ndarray:
    """Where the ray from the observer at LoRS angle ``angle_deg`` leaves the box (x0, x1, z0, z1)."""
    x0, x1, _, z1 = limits
    direction = np.array([-math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))])
    lengths = [z1 / direction[1]] if direction[1] > 1e-9 else []
    if direction[0] > 1e-9:
        lengths.append(x1 / direction[0])
    elif direction[0] < -1e-9:
        lengths.append(x0 / direction[0])
    return direction * min(lengths)


# --------------------------------------------------------------------------------------------
# Drawing
# --------------------------------------------------------------------------------------------


def object_colours(count: int) -> list[tuple[float, float, float]]:
    """One colour per object (and per cluster of the same index), the same in both views."""
    palette = plt.get_cmap("tab10").colors
    return [tuple(palette[i % len(palette)]) for i in range(count)]


def _display_names(objects: list[dict[str, Any]]) -> list[str]:
    """Category names, with the object id where a category occurs more than once."""
    counts: dict[str, int] = {}
    for obj in objects:
        counts[obj["category"]] = counts.get(obj["category"], 0) + 1
    return [obj["category"] if counts[obj["category"]] == 1 else f"{obj['category']} ({obj['id']})"
            for obj in objects]


def _top_view_limits(objects: list[dict[str, Any]], values: dict[str, Any]) -> tuple[float, float, float, float]:
    """(x0, x1, z0, z1): every footprint, the observer and the last d_n line, with a margin."""
    xs, zs = [-1.5, 1.5], [-0.4, max(values["distance_bounds"], default=0.0) + 1.0, 3.5]
    for obj in objects:
        corners = footprint(obj)
        xs += [corners[:, 0].min(), corners[:, 0].max()]
        zs += [corners[:, 1].min(), corners[:, 1].max()]
    margin = 0.6
    x0, x1 = min(xs) - margin, max(xs) + margin
    half = max(-x0, x1)  # symmetric about the observer, as in Fig. 6
    return -half, half, min(zs) - 0.2, max(zs) + margin


def draw_top_view(ax: Any, scene: dict[str, Any], values: dict[str, Any], terms: list[list[Any]],
                  vague: bool = False) -> PendingLabels:
    """The floor from above with the LoRS/DRS regions, the objects and their close links."""
    objects = scene["objects"]
    colours = object_colours(len(objects))
    x0, x1, z0, z1 = _top_view_limits(objects, values)
    ax.set_xlim(x0, x1)
    ax.set_ylim(z0, z1)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m), to the observer's right")
    ax.set_ylabel("z (m), depth ahead of the observer")
    ax.set_title(f"Top view of {scene['id']}: LoRS and DRS (Figs. 6 and 7)")
    ax.grid(True, color="0.92", lw=0.6, zorder=0)
    ax.set_axisbelow(True)

    angles = values["location_angles"]
    bounds = values["distance_bounds"]
    radius = math.hypot(max(-x0, x1), z1) * 1.05
    if vague and values["location_vagueness"] > 0:
        half = values["location_vagueness"] / 2
        for angle in angles:
            # Wedge angles are counter-clockwise from +x; the LoRS angle is from -x.
            wedge = Wedge((0, 0), radius, 180 - angle - half, 180 - angle + half, facecolor=VAGUE_COLOUR,
                          edgecolor="none", zorder=1)
            wedge.set_gid(f"lors-vague-{angle:g}")
            ax.add_patch(wedge)
    if vague and values["distance_vagueness"] > 0:
        half = values["distance_vagueness"] / 2
        for bound in bounds:
            band = ax.axhspan(max(bound - half, 0.0), bound + half, facecolor=VAGUE_COLOUR, edgecolor="none",
                              zorder=1)
            band.set_gid(f"drs-vague-{bound:g}")
    for angle in angles:
        end = _ray_end(angle, (x0, x1, z0, z1))
        (line,) = ax.plot([0, end[0]], [0, end[1]], ls=":", lw=1.8, color=BOUND_COLOUR, zorder=2)
        line.set_gid(f"lors-bound-{angle:g}")
    fixed_texts: list[Text] = []  # labels of the reference system, which object labels must not cover
    for bound in bounds:
        line = ax.axhline(bound, ls="--", lw=1.6, color=BOUND_COLOUR, zorder=2)
        line.set_gid(f"drs-bound-{bound:g}")
        fixed_texts.append(ax.text(x1 - 0.05, bound + 0.04, f"$d_n$ = {bound:g} m", ha="right", va="bottom",
                                   fontsize=8, color=BOUND_COLOUR, zorder=3))
    fixed_texts += _region_labels(ax, values, (x0, x1, z0, z1))

    names = _display_names(objects)
    facts = _facts_by_object(terms)
    centres = {obj["id"]: (obj["centre"][0], obj["centre"][2]) for obj in objects}
    for a, b in _close_pairs(terms):
        (link,) = ax.plot(*zip(centres[a], centres[b], strict=True), ls="-.", lw=1.3, color=LINK_COLOUR,
                          alpha=0.8, zorder=3)
        link.set_gid(f"close-{a}-{b}")
    avoid: list[Any] = []
    for obj, colour in zip(objects, colours, strict=True):
        polygon = Polygon(footprint(obj), closed=True, facecolor=(*colour, 0.45), edgecolor=colour, lw=1.8,
                          zorder=4)
        polygon.set_gid(f"footprint-{obj['id']}")
        ax.add_patch(polygon)
        avoid.append(polygon)
        if obj.get("facing") is not None:
            _, front = _object_axes(obj)
            length = max(0.35, obj["size"][2] / 2 + 0.25)
            arrow = ax.annotate("", xy=tuple(np.array(centres[obj["id"]]) + length * front), xytext=centres[obj["id"]],
                        arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 2.0, "mutation_scale": 14},
                        zorder=5)
            avoid.append(arrow.arrow_patch)
        else:
            ax.plot(*centres[obj["id"]], marker="o", ms=3, color=colour, zorder=5)
    (observer,) = ax.plot([0], [0], marker="^", ms=12, color="black", zorder=5)
    avoid.append(observer)
    fixed_texts.append(ax.text(0, -0.12, "observer", ha="center", va="top", fontsize=8, zorder=5))

    texts = []
    for obj, name in zip(objects, names, strict=True):
        fact = facts.get(obj["id"], {})
        qualitative = ", ".join(v for v in (fact.get("location"), fact.get("distance")) if v)
        texts.append(f"{name}\n{qualitative}" if qualitative else name)
    anchors = [(obj["centre"][0], float(footprint(obj)[:, 1].max())) for obj in objects]
    handles = [
        Line2D([], [], ls=":", lw=1.8, color=BOUND_COLOUR, label="LoRS bound (" + ", ".join(
            f"{a:g}°" for a in angles) + ")"),
        Line2D([], [], ls="--", lw=1.6, color=BOUND_COLOUR, label="DRS bound $d_n$ (" + ", ".join(
            f"{b:g} m" for b in bounds) + ")"),
        Line2D([], [], ls="-.", lw=1.3, color=LINK_COLOUR, label=f"close_object (≤ {values['close_distance']:g} m)"),
        Line2D([], [], marker=r"$\rightarrow$", ms=14, ls="none", color="0.2", label="front of an oriented object"),
        Line2D([], [], marker="^", ms=9, ls="none", color="black", label="observer (camera)"),
    ]
    if vague:
        handles.append(Patch(facecolor=VAGUE_COLOUR, label=f"vague boundary (±{values['location_vagueness'] / 2:g}°, "
                                                           f"±{values['distance_vagueness'] / 2:g} m)"))
    handles += [Patch(facecolor=(*c, 0.45), edgecolor=c, label=n) for c, n in zip(colours, names, strict=True)]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False,
              title="legend", title_fontsize=9, alignment="left")
    return PendingLabels(ax, anchors, texts, [f"object-label-{obj['id']}" for obj in objects], fixed_texts, avoid)


def _top_edge_x(angle_deg: float, z: float) -> float:
    """x where the ray at LoRS angle ``angle_deg`` reaches depth z (±inf along the x axis)."""
    if angle_deg <= 0.0:
        return -math.inf
    if angle_deg >= 180.0:
        return math.inf
    return -z / math.tan(math.radians(angle_deg))


def _region_labels(ax: Any, values: dict[str, Any], limits: tuple[float, float, float, float]) -> list[Text]:
    """The names of the LoRS sectors along the far edge and of the DRS bands beside the d_n lines."""
    x0, x1, z0, z1 = limits
    edges = [0.0, *values["location_angles"], 180.0]
    texts = []
    inset = 0.03 * (z1 - z0)
    top, left, right = z1 - inset, x0 + 0.25, x1 - 0.25
    for label, low, high in zip(values["location_labels"], edges, edges[1:], strict=False):
        # Where the sector meets the far edge, the middle of that stretch; a sector that leaves
        # the view through a side instead is labelled where its middle ray leaves.
        stretch = np.clip([_top_edge_x(low, top), _top_edge_x(high, top)], left, right)
        if stretch[1] - stretch[0] >= 0.5:
            position = ((stretch[0] + stretch[1]) / 2, top)
        else:
            position = tuple(_ray_end((low + high) / 2, (left, right, z0, top)))
        text = ax.text(*position, label, ha="center", va="top", fontsize=11, style="italic",
                       color=REGION_COLOUR, zorder=3, fontweight="bold")
        text.set_gid(f"region-location-{label}")
        texts.append(text)
    # Each DRS band is named beside the d_n line that bounds it: the nearest band just below the
    # first line, every other band just above its lower line (as in Fig. 6).
    bounds = values["distance_bounds"]
    for index, label in enumerate(values["distance_labels"]):
        if index == 0:
            if not bounds:
                continue
            z, va = bounds[0] - 0.04, "top"
        else:
            z, va = bounds[index - 1] + 0.04, "bottom"
        if not z0 < z < z1:
            continue
        text = ax.text(x0 + 0.08, z, label, ha="left", va=va, fontsize=11, style="italic",
                       color=REGION_COLOUR, zorder=3, fontweight="bold")
        text.set_gid(f"region-distance-{label}")
        texts.append(text)
    return texts


@dataclass
class PendingLabels:
    """Labels to place once the figure's layout is final (see :func:`place_labels`)."""

    ax: Any
    anchors: list[tuple[float, float]]
    texts: list[str]
    gids: list[str]
    obstacles: list[Text] = field(default_factory=list)
    avoid: list[Any] = field(default_factory=list)

    def place(self) -> list[Text]:
        return place_labels(self.ax, self.anchors, self.texts, obstacles=self.obstacles, avoid=self.avoid,
                            gids=self.gids)


def cloud_image(points: np.ndarray, labels: np.ndarray, colours: list[tuple[float, float, float]]) -> np.ndarray:
    """A (480, 640, 4) RGBA image of the cloud: the nearest point wins each pixel."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    labels = np.asarray(labels).reshape(-1)
    keep = np.isfinite(points).all(axis=1) & (points[:, 2] > NEAR)
    points, labels = points[keep], labels[keep]
    pixels = np.rint(project(points)).astype(np.int64)
    inside = (pixels[:, 0] >= 0) & (pixels[:, 0] < IMAGE_WIDTH) & (pixels[:, 1] >= 0) & (pixels[:, 1] < IMAGE_HEIGHT)
    points, labels, pixels = points[inside], labels[inside], pixels[inside]
    palette = np.array([*colours, FLOOR_GREY, OTHER_GREY], dtype=float).reshape(-1, 3)  # objects, floor, other
    index = np.where(labels >= 0, labels, np.where(labels == -1, len(colours), len(colours) + 1))
    index = np.where(index >= len(colours) + 2, len(colours) + 1, index)
    unmatched = (labels >= len(colours))  # a cluster with no object in the scene
    index = np.where(unmatched, len(colours) + 1, index)
    order = np.argsort(-points[:, 2])  # far first, so that near points overwrite them
    image = np.zeros((IMAGE_HEIGHT, IMAGE_WIDTH, 4))
    image[pixels[order, 1], pixels[order, 0], :3] = palette[index[order]]
    image[pixels[order, 1], pixels[order, 0], 3] = 1.0
    return image


def draw_camera_view(ax: Any, scene: dict[str, Any], cloud: dict[str, Any] | None = None) -> PendingLabels:
    """The Kinect's image: the cloud coloured by cluster, or each object's box projected."""
    objects = scene["objects"]
    colours = object_colours(len(objects))
    names = _display_names(objects)
    ax.set_xlim(-0.5, IMAGE_WIDTH - 0.5)
    ax.set_ylim(IMAGE_HEIGHT - 0.5, -0.5)  # image rows go down
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("u (pixels)")
    ax.set_ylabel("v (pixels)")
    ax.set_facecolor("white")
    anchors: list[tuple[float, float]] = []
    label_objects: list[int] = []
    handles: list[Any] = []
    if cloud is not None:
        points = np.asarray(cloud["points"], dtype=float).reshape(-1, 3)
        labels = np.asarray(cloud["labels"]).reshape(-1)
        if len(points) != len(labels):
            raise ValueError(f"the cloud has {len(points)} points but {len(labels)} labels")
        ax.set_title(f"Camera view of {scene['id']}: point cloud by cluster (Kinect v1, 640×480)")
        image = ax.imshow(cloud_image(points, labels, colours), interpolation="nearest", zorder=1,
                          extent=(-0.5, IMAGE_WIDTH - 0.5, IMAGE_HEIGHT - 0.5, -0.5))
        image.set_gid("cloud")
        finite = np.isfinite(points).all(axis=1) & (points[:, 2] > NEAR)
        for index in range(len(objects)):
            mine = finite & (labels == index)
            if not mine.any():
                continue
            pixels = project(points[mine])
            u = float(np.clip(np.median(pixels[:, 0]), 0, IMAGE_WIDTH - 1))
            v = float(np.clip(np.percentile(pixels[:, 1], 5), 0, IMAGE_HEIGHT - 1))
            anchors.append((u, v))
            label_objects.append(index)
        handles += [Patch(facecolor=FLOOR_GREY, label="floor"), Patch(facecolor=OTHER_GREY, label="other points")]
    else:
        ax.set_title(f"Camera view of {scene['id']}: object boxes (Kinect v1, 640×480)")
        _draw_floor_grid(ax, objects)
        for index, (obj, colour) in enumerate(zip(objects, colours, strict=True)):
            corners = box_corners(obj)
            drawn = []
            for a, b in BOX_EDGES:
                segment = _clipped_segment(corners[a], corners[b])
                if segment is None:
                    continue
                uv = project(np.array(segment))
                drawn.append(uv)
                (edge,) = ax.plot(uv[:, 0], uv[:, 1], color=colour, lw=1.8, zorder=3, solid_capstyle="round")
                edge.set_gid(f"box-{obj['id']}")
            if obj.get("facing") is not None and (corners[FRONT_FACE, 2] > NEAR).all():
                face = Polygon(project(corners[FRONT_FACE]), closed=True, facecolor=(*colour, 0.3), edgecolor="none",
                               zorder=2)
                face.set_gid(f"front-{obj['id']}")
                ax.add_patch(face)
            if drawn:
                uv = np.vstack(drawn)
                anchors.append((float(np.clip(np.mean(uv[:, 0]), 0, IMAGE_WIDTH - 1)),
                                float(np.clip(uv[:, 1].min(), 0, IMAGE_HEIGHT - 1))))
                label_objects.append(index)
        rejected = scene.get("rejected") or []
        for index, cluster in enumerate(rejected):  # set aside: greyed, under the objects
            corners = box_corners({"centre": cluster["centre"], "size": cluster["size"], "facing": None})
            for a, b in BOX_EDGES:
                segment = _clipped_segment(corners[a], corners[b])
                if segment is not None:
                    uv = project(np.array(segment))
                    (edge,) = ax.plot(uv[:, 0], uv[:, 1], color=REJECTED_GREY, lw=1.2, ls=(0, (3, 2)), zorder=2.5)
                    edge.set_gid(f"rejected-{index}")
        handles += [Line2D([], [], color=FLOOR_GREY, lw=1, label="floor grid (1 m)"),
                    Patch(facecolor="0.6", alpha=0.25, label="front face of an oriented object")]
        if rejected:
            handles.append(Line2D([], [], color=REJECTED_GREY, lw=1.2, ls=(0, (3, 2)),
                                  label=f"set aside, no object ({len(rejected)})"))
    handles = [Patch(facecolor=c, label=n) for c, n in zip(colours, names, strict=True)] + handles
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False,
              title="legend", title_fontsize=9, alignment="left")
    texts = []
    for index in label_objects:
        obj = objects[index]
        confidence = obj.get("confidence")
        texts.append(names[index] if confidence is None else f"{names[index]} {confidence:.2f}")
    return PendingLabels(ax, anchors, texts, [f"object-label-{objects[i]['id']}" for i in label_objects])


def _draw_floor_grid(ax: Any, objects: list[dict[str, Any]]) -> None:
    """A 1 m grid on the floor, which lies under the objects' boxes (y down)."""
    if not objects:
        return
    floor_y = max(obj["centre"][1] + obj["size"][1] / 2 for obj in objects)
    if floor_y <= 0:
        return  # the floor is not below the camera: nothing sensible to draw
    xs = np.arange(-4.0, 4.01, 1.0)
    zs = np.arange(1.0, 8.01, 1.0)
    for x in xs:
        uv = project(np.column_stack([np.full(2, x), np.full(2, floor_y), [zs[0], zs[-1]]]))
        ax.plot(uv[:, 0], uv[:, 1], color=FLOOR_GREY, lw=0.8, zorder=1)
    for z in zs:
        uv = project(np.array([[xs[0], floor_y, z], [xs[-1], floor_y, z]]))
        ax.plot(uv[:, 0], uv[:, 1], color=FLOOR_GREY, lw=0.8, zorder=1)


def scene_figure(scene: dict[str, Any], view: str = "both", params: dict[str, Any] | None = None,
                 cloud: dict[str, Any] | None = None, vague: bool = False) -> Figure:
    """The picture of ``scene`` as a matplotlib figure (``view``: "top", "camera" or "both")."""
    if view not in VIEWS:
        raise ValueError(f"view must be one of {', '.join(VIEWS)}, got {view!r}")
    checked = validate_scene(scene)
    if cloud is not None and not (isinstance(cloud, dict) and "points" in cloud and "labels" in cloud):
        raise ValueError("cloud must be a dict with 'points' (N, 3) and 'labels' (N,)")
    derived = api.derive(checked, params)
    values = knowledge_base_parameters(checked, params)
    figure = Figure(figsize=FIGURE_SIZES[view], dpi=DPI, layout="constrained")
    FigureCanvasAgg(figure)  # a canvas of its own: no pyplot state shared between pictures
    if view == "both":
        top_ax, camera_ax = figure.subplots(1, 2, width_ratios=[1.0, 1.15])
    else:
        top_ax = camera_ax = figure.add_subplot()
    pending: list[PendingLabels] = []
    if view in ("top", "both"):
        pending.append(draw_top_view(top_ax, checked, values, derived["terms"], vague))
    if view in ("camera", "both"):
        pending.append(draw_camera_view(camera_ax, checked, cloud))
    # Labels are placed in display coordinates, so the layout must be final first.
    # Constrained layout settles in two passes with fixed-aspect axes (the first moves the ticks).
    figure.canvas.draw()
    figure.canvas.draw()
    figure.set_layout_engine("none")
    for labels in pending:
        labels.place()
    return figure


def render_scene(scene: dict[str, Any], path: str | os.PathLike[str], view: str = "both",
                 params: dict[str, Any] | None = None, cloud: dict[str, Any] | None = None,
                 vague: bool = False) -> Path:
    """Write the picture of ``scene`` to ``path`` (.png or .svg); returns the path.

    ``params`` overrides the knowledge base's parameters as ``qsn3d facts --set`` does; ``cloud``
    (optional) is ``{"points": (N, 3) camera frame, "labels": (N,)}`` with cluster i for the
    scene's object i, -1 for the floor and other negative values for anything else; ``vague``
    shades the vague boundaries of the graded locations and distances.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise ValueError(f"the picture must be a .png or .svg file, got {str(path)!r}")
    if not path.parent.is_dir():
        raise OSError(f"{path}: no such directory {str(path.parent)!r}")
    figure = scene_figure(scene, view, params, cloud, vague)
    with matplotlib.rc_context({"svg.fonttype": "none", "svg.hashsalt": "qsn3d"}):
        figure.savefig(path, format=suffix[1:], dpi=DPI, facecolor="white", metadata=_metadata(suffix))
    return path


def _metadata(suffix: str) -> dict[str, Any]:
    # No dates or versions in the file, so that a picture regenerated from the same scene is the same file.
    if suffix == ".svg":
        return {"Date": None, "Creator": "qsn3d"}
    return {"Software": "qsn3d"}
