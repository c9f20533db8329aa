"""``qsn3d render`` and server.render: picture sizes, what the SVG shows, label placement, bad input."""

from __future__ import annotations

import itertools
import json
import math
import re
import struct
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.text import Text
from qsn3d.kb import api
from qsn3d.server import render

ROOT = Path(__file__).resolve().parent.parent
LIVING_ROOM = json.loads((ROOT / "scenes" / "living-room.json").read_text())
SVG = "{http://www.w3.org/2000/svg}"
CATEGORIES = ["armChair", "officeChair", "stool", "rubbishBin", "white-table", "wooden-chair", "white-chair"]


def png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG file"
    return struct.unpack(">II", data[16:24])


def svg_groups(path: Path) -> dict[str, ET.Element]:
    tree = ET.parse(path)
    return {g.get("id"): g for g in tree.iter(f"{SVG}g") if g.get("id")}


def svg_texts(path: Path) -> list[str]:
    return ["".join(t.itertext()) for t in ET.parse(path).iter(f"{SVG}text")]


def path_points(group: ET.Element) -> np.ndarray:
    d = next(group.iter(f"{SVG}path")).get("d")
    numbers = [float(n) for n in re.findall(r"-?\d+(?:\.\d+)?", d)]
    return np.array(numbers).reshape(-1, 2)


def lors_angle(points: np.ndarray) -> float:
    """The LoRS angle atan2(z, -x) of a line drawn from the observer, from SVG coordinates (y down)."""
    (u0, v0), (u1, v1) = points[0], points[-1]
    return math.degrees(math.atan2(-(v1 - v0), -(u1 - u0)))


def boxes_overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def label_extent(text, renderer):
    extent = Text.get_window_extent(text, renderer)  # an annotation's own would include its leader line
    patch = text.get_bbox_patch()
    if patch is None:
        return extent
    patch_extent = patch.get_window_extent(renderer)
    return type(extent).union([extent, patch_extent])


def qsn3d(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "qsn3d.server.cli", *args], capture_output=True, text=True, cwd=ROOT,
                          timeout=180)


# --------------------------------------------------------------------------------------------
# Files
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("view", render.VIEWS)
def test_png_has_the_size_of_its_view(tmp_path: Path, view: str) -> None:
    out = render.render_scene(LIVING_ROOM, tmp_path / f"{view}.png", view=view)
    width, height = render.FIGURE_SIZES[view]
    assert png_size(out) == (round(width * render.DPI), round(height * render.DPI))


def test_svg_names_every_category_and_region(tmp_path: Path) -> None:
    out = render.render_scene(LIVING_ROOM, tmp_path / "both.svg")
    texts = " ".join(svg_texts(out))
    for obj in LIVING_ROOM["objects"]:
        assert obj["category"] in texts
    for label in ["left", "centre", "right", "foreground", "background"]:
        assert label in texts


@pytest.mark.parametrize(
    ("params", "angles"),
    [
        ({}, [80, 100]),
        ({"location_angles": [60, 120]}, [60, 120]),
        ({"location_labels": ["a", "b", "c", "d"], "location_angles": [45, 90, 135]}, [45, 90, 135]),
    ],
)
def test_sector_lines_are_drawn_at_the_lors_angles(tmp_path: Path, params: dict, angles: list[float]) -> None:
    out = render.render_scene(LIVING_ROOM, tmp_path / "top.svg", view="top", params=params)
    groups = svg_groups(out)
    drawn = sorted(key for key in groups if key.startswith("lors-bound-"))
    assert drawn == sorted(f"lors-bound-{a:g}" for a in angles)
    for angle in angles:
        points = path_points(groups[f"lors-bound-{angle:g}"])
        assert lors_angle(points) == pytest.approx(angle, abs=0.5)


def test_sector_lines_start_at_the_observer(tmp_path: Path) -> None:
    out = render.render_scene(LIVING_ROOM, tmp_path / "top.svg", view="top")
    groups = svg_groups(out)
    starts = [path_points(groups[f"lors-bound-{a}"])[0] for a in (80, 100)]
    np.testing.assert_allclose(starts[0], starts[1], atol=0.01)


def test_distance_lines_are_horizontal_and_follow_d_n(tmp_path: Path) -> None:
    scene = {**LIVING_ROOM, "params": {"distance_threshold": 3.0}}
    out = render.render_scene(scene, tmp_path / "top.svg", view="top")
    groups = svg_groups(out)
    assert [key for key in groups if key.startswith("drs-bound-")] == ["drs-bound-3"]
    points = path_points(groups["drs-bound-3"])
    assert points[0][1] == pytest.approx(points[-1][1])
    # 3 m lies above (smaller SVG y) where 2.5 m would be, and below the top of the axes.
    out_default = render.render_scene(LIVING_ROOM, tmp_path / "top-default.svg", view="top")
    default_points = path_points(svg_groups(out_default)["drs-bound-2.5"])
    assert points[0][1] < default_points[0][1]


def test_vague_boundaries_are_shaded_only_when_asked(tmp_path: Path) -> None:
    crisp = svg_groups(render.render_scene(LIVING_ROOM, tmp_path / "crisp.svg", view="top"))
    vague = svg_groups(render.render_scene(LIVING_ROOM, tmp_path / "vague.svg", view="top", vague=True))
    assert not [key for key in crisp if "vague" in key]
    assert {"lors-vague-80", "lors-vague-100", "drs-vague-2.5"} <= set(vague)


def test_close_object_links_are_the_knowledge_base_facts(tmp_path: Path) -> None:
    groups = svg_groups(render.render_scene(LIVING_ROOM, tmp_path / "top.svg", view="top"))
    drawn = {frozenset(key.removeprefix("close-").split("-")) for key in groups if key.startswith("close-")}
    facts = {frozenset(term[1:]) for term in api.fact_terms(LIVING_ROOM) if term[0] == "close_object"}
    assert facts and drawn == facts


def test_object_labels_show_the_derived_location_and_distance(tmp_path: Path) -> None:
    groups = svg_groups(render.render_scene(LIVING_ROOM, tmp_path / "top.svg", view="top"))
    lines = ["".join(t.itertext()) for t in groups["object-label-armchair"].iter(f"{SVG}text")]
    # armchair at (-1.1, 3.2): left of 80°, beyond d_n = 2.5 m.
    assert lines == ["armChair", "left, background"]


def test_camera_view_of_a_cloud_labels_clusters_with_confidence(tmp_path: Path) -> None:
    scene = {"id": "two", "objects": [
        {"id": "s", "category": "stool", "centre": [0.0, 0.7, 2.0], "size": [0.4, 0.5, 0.4], "facing": None,
         "confidence": 0.88},
        {"id": "c", "category": "officeChair", "centre": [-0.8, 0.5, 3.0], "size": [0.6, 1.0, 0.6],
         "facing": [0, 0, -1]},
    ]}
    rng = np.random.default_rng(0)
    stool = rng.normal([0.0, 0.5, 2.0], 0.1, size=(500, 3))
    chair = rng.normal([-0.8, 0.3, 3.0], 0.15, size=(500, 3))
    floor = np.column_stack([rng.uniform(-2, 2, 2000), np.full(2000, 1.0), rng.uniform(1, 4, 2000)])
    points = np.vstack([stool, chair, floor, [[np.nan, np.nan, np.nan]]])
    labels = np.concatenate([np.zeros(500), np.ones(500), np.full(2000, -1), [-3]]).astype(int)
    out = render.render_scene(scene, tmp_path / "camera.svg", view="camera", cloud={"points": points, "labels": labels})
    texts = svg_texts(out)
    assert "stool 0.88" in texts and "officeChair" in texts
    assert any(e.get("id") == "cloud" for e in ET.parse(out).iter(f"{SVG}image"))
    # In the image, the stool's pixels have the first object's colour, the floor's are grey.
    image = render.cloud_image(points, labels, render.object_colours(2))
    u, v = np.rint(render.project(stool)).astype(int).T
    assert np.allclose(image[v, u, :3], render.object_colours(2)[0])
    u, v = np.rint(render.project(floor)).astype(int).T
    inside = (u >= 0) & (u < 640) & (v >= 0) & (v < 480)
    assert inside.sum() > 500
    seen = image[v[inside], u[inside], :3]
    assert np.mean(np.all(np.isclose(seen, render.FLOOR_GREY), axis=1)) > 0.8  # some hidden behind objects
    with pytest.raises(ValueError, match="labels"):
        render.render_scene(scene, tmp_path / "bad.png", view="camera", cloud={"points": points, "labels": labels[:5]})


def test_camera_view_without_a_cloud_projects_each_box(tmp_path: Path) -> None:
    groups = svg_groups(render.render_scene(LIVING_ROOM, tmp_path / "camera.svg", view="camera"))
    for obj in LIVING_ROOM["objects"]:
        assert f"box-{obj['id']}" in groups
        assert f"object-label-{obj['id']}" in groups


def test_projection_uses_the_kinect_intrinsics() -> None:
    uv = render.project(np.array([[0.0, 0.0, 2.0], [1.0, -0.5, 2.0]]))
    np.testing.assert_allclose(uv, [[319.5, 239.5], [319.5 + 525 / 2, 239.5 - 525 / 4]])


def test_an_empty_scene_still_shows_the_reference_system(tmp_path: Path) -> None:
    out = render.render_scene({"id": "empty", "objects": []}, tmp_path / "empty.svg")
    assert {"lors-bound-80", "lors-bound-100", "drs-bound-2.5"} <= set(svg_groups(out))


def test_parameters_come_from_the_knowledge_base() -> None:
    values = render.knowledge_base_parameters(LIVING_ROOM)
    assert values["location_angles"] == [80.0, 100.0] and values["distance_bounds"] == [2.5]
    assert values["location_labels"] == ["left", "centre", "right"]
    scene = {**LIVING_ROOM, "params": {"distance_threshold": 3.0, "close_distance": 1.0}}
    assert render.knowledge_base_parameters(scene)["distance_bounds"] == [3.0]
    # The caller's overrides win over the scene's own, as for the facts.
    overridden = render.knowledge_base_parameters(scene, {"close_distance": 1.5})
    assert overridden["close_distance"] == 1.5 and overridden["distance_bounds"] == [3.0]
    with pytest.raises(ValueError):
        render.knowledge_base_parameters(LIVING_ROOM, {"location_angles": [60.0]})


def test_bad_arguments_of_the_api_are_value_errors(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"\.png or \.svg"):
        render.render_scene(LIVING_ROOM, tmp_path / "x.jpg")
    with pytest.raises(ValueError, match="view"):
        render.render_scene(LIVING_ROOM, tmp_path / "x.png", view="side")
    with pytest.raises(OSError):
        render.render_scene(LIVING_ROOM, tmp_path / "missing" / "x.png")
    with pytest.raises(ValueError):
        render.render_scene({"objects": [{"id": "a"}]}, tmp_path / "x.png")


# --------------------------------------------------------------------------------------------
# Label placement
# --------------------------------------------------------------------------------------------

label_text = st.text(alphabet="abcdefghijklmnopqrstuvwxyzABC-_ 0123456789", min_size=1, max_size=22)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), n=st.integers(1, 8))
def test_placed_labels_never_overlap(data: st.DataObject, n: int) -> None:
    # Anchors drawn from a few spots as well as anywhere, so that coincident anchors are common.
    spots = [(0.0, 0.0), (1.0, 1.0), (-2.0, 3.0)]
    anchor = st.one_of(st.sampled_from(spots), st.tuples(st.floats(-3, 3), st.floats(-1, 5)))
    anchors = data.draw(st.lists(anchor, min_size=n, max_size=n))
    texts = data.draw(st.lists(label_text, min_size=n, max_size=n))
    two_lines = data.draw(st.booleans())
    if two_lines:
        texts = [f"{t}\nleft, background" for t in texts]
    figure = Figure(figsize=(8, 6), dpi=100)
    FigureCanvasAgg(figure)
    ax = figure.add_subplot()
    ax.set_xlim(-3.5, 3.5)
    ax.set_ylim(-1.5, 5.5)
    figure.canvas.draw()
    labels = render.place_labels(ax, anchors, texts)
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    extents = [label_extent(label, renderer) for label in labels]
    for a, b in itertools.combinations(extents, 2):
        assert not boxes_overlap(a, b)


object_strategy = st.fixed_dictionaries({
    "category": st.sampled_from(CATEGORIES),
    "x": st.floats(-3, 3),
    "z": st.floats(0.3, 6),
    "size": st.tuples(st.floats(0.2, 1.5), st.floats(0.2, 1.5), st.floats(0.2, 1.5)),
    "yaw": st.one_of(st.none(), st.floats(-180, 180)),
})


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(objects=st.lists(object_strategy, min_size=1, max_size=8), view=st.sampled_from(["top", "camera", "both"]))
def test_object_labels_of_a_picture_do_not_overlap(objects: list[dict], view: str) -> None:
    scene = {"id": "random", "objects": [
        {"id": f"o{i}", "category": o["category"], "centre": [o["x"], 0.6, o["z"]], "size": list(o["size"]),
         "facing": None if o["yaw"] is None else [math.sin(math.radians(o["yaw"])), 0.0,
                                                   -math.cos(math.radians(o["yaw"]))]}
        for i, o in enumerate(objects)]}
    figure = render.scene_figure(scene, view=view)
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    labels = [t for ax in figure.axes for t in ax.texts if (t.get_gid() or "").startswith("object-label-")]
    regions = [t for ax in figure.axes for t in ax.texts if (t.get_gid() or "").startswith("region-")]
    if view != "camera":
        assert len([t for t in labels if t.axes is figure.axes[0]]) == len(objects)
    extents = [(t.axes, label_extent(t, renderer)) for t in labels]
    for (ax_a, a), (ax_b, b) in itertools.combinations(extents, 2):
        assert ax_a is not ax_b or not boxes_overlap(a, b)
    for t in regions:
        region = t.get_window_extent(renderer)
        for ax, extent in extents:
            assert ax is not t.axes or not boxes_overlap(region, extent)


# --------------------------------------------------------------------------------------------
# The command line
# --------------------------------------------------------------------------------------------


def test_cli_writes_the_picture(tmp_path: Path) -> None:
    out = tmp_path / "top.png"
    result = qsn3d("render", str(ROOT / "scenes" / "living-room.json"), "-o", str(out), "--view", "top",
                   "--set", "location_angles=70,110", "--vague")
    assert result.returncode == 0, result.stderr
    assert png_size(out) == (1000, 800)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["-o", "{tmp}/x.jpg"], ".png or .svg"),
        (["-o", "{tmp}/missing/x.png"], "no such directory"),
        (["-o", "{tmp}/x.png", "--set", "location_angles=60"], "invalid parameters"),
        (["-o", "{tmp}/x.png", "--set", "colour=red"], "unknown parameter"),
        (["-o", "{tmp}/x.png", "--view", "side"], "invalid choice"),
    ],
)
def test_cli_refuses_bad_input_with_one_line(tmp_path: Path, args: list[str], message: str) -> None:
    result = qsn3d("render", str(ROOT / "scenes" / "living-room.json"), *[a.format(tmp=tmp_path) for a in args])
    assert result.returncode == 2
    assert len(result.stderr.strip().splitlines()) == 1 and message in result.stderr
    assert not list(tmp_path.glob("x.*"))


@pytest.mark.parametrize("content", ['{"objects": [{"id": "a"}]}', "not json", None])
def test_cli_refuses_bad_scenes_with_one_line(tmp_path: Path, content: str | None) -> None:
    scene = tmp_path / ("scene.json" if content is not None else "cloud.pcd")
    scene.write_text(content or "# .PCD v0.7\n")
    result = qsn3d("render", str(scene), "-o", str(tmp_path / "x.png"))
    assert result.returncode == 2
    assert len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x.png").exists()
