"""GET /scenes/{id}/render and the web page's files, in process (FastAPI's TestClient; no browser);
and ``qsn3d render`` on what the service stores: a stored id and a point cloud.

Every published-scene reconstruction (scenes/published/*.json) is stored and drawn: a PNG of the
size of its view, and an SVG whose texts name every object's category.
"""

from __future__ import annotations

import importlib.util
import json
import struct
import subprocess
import sys
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient
from qsn3d.server.app import create_app
from qsn3d.server.render import DPI, FIGURE_SIZES
from qsn3d.server.store import SceneStore

ROOT = Path(__file__).resolve().parent.parent
PUBLISHED = sorted((ROOT / "scenes" / "published").glob("*.json"))
LIVING_ROOM = json.loads((ROOT / "scenes" / "living-room.json").read_text())
SVG = "{http://www.w3.org/2000/svg}"


def png_size(data: bytes) -> tuple[int, int]:
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG file"
    return struct.unpack(">II", data[16:24])


def expected_size(view: str) -> tuple[int, int]:
    width, height = FIGURE_SIZES[view]
    return round(width * DPI), round(height * DPI)


def svg_texts(data: bytes) -> str:
    return "\n".join("".join(t.itertext()) for t in ET.fromstring(data).iter(f"{SVG}text"))


@pytest.fixture(scope="module")
def client(tmp_path_factory: pytest.TempPathFactory) -> Iterator[TestClient]:
    with TestClient(create_app(tmp_path_factory.mktemp("render-endpoints") / "data")) as http:
        yield http


@pytest.fixture(scope="module")
def living_room(client: TestClient) -> str:
    response = client.post("/scenes", json=LIVING_ROOM)
    assert response.status_code == 201, response.text
    return response.json()["id"]


def test_there_are_published_scenes() -> None:
    assert len(PUBLISHED) == 12


@pytest.mark.parametrize("path", PUBLISHED, ids=[p.stem for p in PUBLISHED])
def test_every_published_scene_is_drawn_as_png_and_svg(client: TestClient, path: Path) -> None:
    scene = json.loads(path.read_text())
    created = client.post("/scenes", json=scene)
    assert created.status_code == 201, created.text
    identifier = created.json()["id"]
    png = client.get(f"/scenes/{identifier}/render", params={"view": "both", "format": "png"})
    assert png.status_code == 200 and png.headers["content-type"] == "image/png"
    assert png_size(png.content) == expected_size("both")
    svg = client.get(f"/scenes/{identifier}/render", params={"view": "both", "format": "svg"})
    assert svg.status_code == 200 and svg.headers["content-type"].startswith("image/svg+xml")
    texts = svg_texts(svg.content)
    for obj in scene["objects"]:
        assert obj["category"] in texts, (path.name, obj["category"])
    assert f"Top view of {identifier}" in texts and f"Camera view of {identifier}" in texts


@pytest.mark.parametrize("view", ["top", "camera", "both"])
def test_each_view_has_its_size(client: TestClient, living_room: str, view: str) -> None:
    response = client.get(f"/scenes/{living_room}/render", params={"view": view})
    assert response.status_code == 200 and response.headers["content-type"] == "image/png"
    assert png_size(response.content) == expected_size(view)


def test_default_is_both_views_as_png(client: TestClient, living_room: str) -> None:
    response = client.get(f"/scenes/{living_room}/render")
    assert response.status_code == 200 and png_size(response.content) == expected_size("both")


def test_pictures_are_cached_and_revalidated(client: TestClient, living_room: str) -> None:
    url = f"/scenes/{living_room}/render?view=top&format=svg"
    first, second = client.get(url), client.get(url)
    assert first.content == second.content and first.headers["etag"] == second.headers["etag"]
    not_modified = client.get(url, headers={"if-none-match": first.headers["etag"]})
    assert not_modified.status_code == 304 and not_modified.content == b""


def test_a_scene_perceived_from_a_cloud_is_drawn_with_boxes(client: TestClient) -> None:
    # A stored scene keeps no cloud: the camera view projects each object's box.
    scene = {"id": "perceived", "objects": [
        {"id": "object_0", "category": "stool", "confidence": 0.83, "centre": [0.6, 0.6, 2.1],
         "size": [0.4, 0.5, 0.4], "facing": None}]}
    identifier = client.post("/scenes", json=scene).json()["id"]
    svg = client.get(f"/scenes/{identifier}/render", params={"view": "camera", "format": "svg"})
    assert svg.status_code == 200
    groups = {g.get("id") for g in ET.fromstring(svg.content).iter(f"{SVG}g")}
    assert "box-object_0" in groups and not any(i.get("id") == "cloud" for i in ET.fromstring(svg.content).iter(
        f"{SVG}image"))
    assert "stool 0.83" in svg_texts(svg.content)


def test_errors_are_json_with_a_reason(client: TestClient, living_room: str) -> None:
    missing = client.get("/scenes/s99999/render")
    assert missing.status_code == 404 and missing.json()["detail"] == "no stored scene 's99999'"
    for params in ({"view": "side"}, {"format": "gif"}):
        refused = client.get(f"/scenes/{living_room}/render", params=params)
        assert refused.status_code == 422 and refused.json()["detail"][0]["loc"][-1] in params


def test_a_deleted_scene_has_no_picture(client: TestClient) -> None:
    identifier = client.post("/scenes", json=LIVING_ROOM).json()["id"]
    assert client.get(f"/scenes/{identifier}/render", params={"view": "top"}).status_code == 200
    assert client.delete(f"/scenes/{identifier}").status_code == 200
    assert client.get(f"/scenes/{identifier}/render", params={"view": "top"}).status_code == 404


def test_the_page_and_its_files_are_served(client: TestClient) -> None:
    page = client.get("/")
    assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
    for needed in ('src="/static/app.js"', 'href="/static/style.css"', 'id="upload-file"', 'id="narrative-a"',
                   'id="narrative-b"', 'id="facts"', 'id="ask-input"', 'id="diff-before"', 'id="diff-after"'):
        assert needed in page.text
    script = client.get("/static/app.js")
    assert script.status_code == 200 and "javascript" in script.headers["content-type"]
    assert "/render?view=" in script.text and '"/ask"' in script.text
    style = client.get("/static/style.css")
    assert style.status_code == 200 and style.headers["content-type"].startswith("text/css")
    assert client.get("/static/nothing.js").status_code == 404
    assert "/" not in client.get("/openapi.json").json()["paths"]
    assert "/scenes/{scene_id}/render" in client.get("/openapi.json").json()["paths"]


# --------------------------------------------------------------------------------------------
# qsn3d render SCENE: a stored id, a point cloud
# --------------------------------------------------------------------------------------------


def qsn3d(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "qsn3d.server.cli", *args], capture_output=True, text=True, cwd=ROOT,
                          timeout=300)


def test_cli_renders_a_stored_scene(tmp_path: Path) -> None:
    store = SceneStore.open(tmp_path / "data")
    identifier = store.add(LIVING_ROOM).id
    store.close()
    out = tmp_path / "stored.svg"
    result = qsn3d("render", identifier, "--data", str(tmp_path / "data"), "-o", str(out), "--view", "top")
    assert result.returncode == 0, result.stderr
    assert f"Top view of {identifier}" in svg_texts(out.read_bytes())
    for missing, message in ((["s999", "--data", str(tmp_path / "data")], "no stored scene"),
                             (["s1", "--data", str(tmp_path / "none")], "no scene store"),
                             (["nothing"], "not a scene .json, a point cloud")):
        result = qsn3d("render", *missing, "-o", str(tmp_path / "x.png"))
        assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1, result.stderr
        assert message in result.stderr
    assert not (tmp_path / "x.png").exists() and not (tmp_path / "none").exists()


@pytest.mark.skipif(importlib.util.find_spec("qsn3d.server.capture") is None, reason="perception is not installed")
def test_cli_renders_a_point_cloud_coloured_by_cluster(tmp_path: Path) -> None:
    out = tmp_path / "cloud.svg"
    result = qsn3d("render", str(ROOT / "scenes" / "living-room.pcd"), "-o", str(out), "--view", "camera")
    assert result.returncode == 0, result.stderr
    root = ET.fromstring(out.read_bytes())
    assert any(image.get("id") == "cloud" for image in root.iter(f"{SVG}image"))   # the cloud, not boxes
    assert not any((g.get("id") or "").startswith("box-") for g in root.iter(f"{SVG}g"))
    texts = svg_texts(out.read_bytes())
    assert "point cloud by cluster" in texts and "floor" in texts
    for category in ("armChair", "officeChair", "stool", "rubbishBin"):
        assert category in texts    # each perceived object labelled with its category and confidence
