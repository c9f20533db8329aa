"""Teaching it your room over HTTP (issue 16, parts 4 and 5), through `qsn3d serve` (uvicorn) on loopback: post
two frames of the NYU dining room (../shared/reference/real/), label their clusters (tests/fixtures/teach/
nyu_labels.json: the labels of `qsn3d segment`'s clusters of the same frames, matched here by their floor-frame
centres), train with the bundled views in the background, make the model active, post a third frame and read
what it says; perceive a stored scene again with another model; and the requests that must be refused with
nothing stored."""

from __future__ import annotations

import base64
import json
import math
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from tests.support import SHARED_REFERENCE, Server, needs_reference

REAL = SHARED_REFERENCE / "real"
ROOT = Path(__file__).resolve().parent.parent
FIXTURES = ROOT / "tests" / "fixtures" / "teach"
FRAMES = {frame: REAL / f"nyu_diningroom_{frame}_from_depth.pcd" for frame in ("f1", "f3", "f5")}
MATCH = 0.4          # metres on the floor: a cluster takes the label of the annotated cluster nearest to it
TRAINING_DEADLINE = 1500.0   # seconds: the whole training (two cores shared with others)


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    running = Server(tmp_path_factory.mktemp("teach") / "data")
    yield running
    running.stop()


def post_cloud(server: Server, path: Path) -> dict:
    with open(path, "rb") as cloud:
        response = httpx.post(server.url + "/scenes", files={"file": (path.name, cloud)}, timeout=300)
    assert response.status_code == 201, response.text
    return response.json()


def labels_of(frame: str, clusters: list[dict]) -> dict[int, str]:
    """The annotated labels of a frame's clusters: each annotated cluster's label goes to the cluster nearest to
    its centre on the floor (x, z), within :data:`MATCH`, one to one, nearest pairs first."""
    annotated = [(entry["centre"], entry["category"]) for name, entry in
                 json.loads((FIXTURES / "nyu_labels.json").read_text())["labels"].items()
                 if name.startswith(f"nyu_diningroom_{frame}_")]
    pairs = sorted((math.dist((c["centre"][0], c["centre"][2]), (centre[0], centre[2])), c["n"], index)
                   for c in clusters for index, (centre, _) in enumerate(annotated))
    taken_clusters, taken_labels, labels = set(), set(), {}
    for distance, n, index in pairs:
        if distance > MATCH or n in taken_clusters or index in taken_labels:
            continue
        taken_clusters.add(n)
        taken_labels.add(index)
        if annotated[index][1] is not None:
            labels[n] = annotated[index][1]
    return labels


def wait_for(server: Server, name: str) -> dict:
    deadline = time.monotonic() + TRAINING_DEADLINE
    while True:
        status = httpx.get(f"{server.url}/models/{name}", timeout=30).json()
        assert 0.0 <= status["progress"] <= 1.0
        if status["status"] != "training" or time.monotonic() > deadline:
            return status
        time.sleep(2.0)


def narrated_with_words(created: dict, words: dict[str, tuple[str, str]]) -> set[str]:
    """The taught categories of a created scene's objects, each checked to be narrated with its words (in
    narrative A, "a dining chair" or "dining chairs") and to be in its facts."""
    found = {o["category"] for o in created["objects"]} & words.keys()
    for category in found:
        one, many = words[category]
        assert one in created["narratives"]["A"] or many in created["narratives"]["A"], (category, created)
        assert any("is_categorized(object_" in fact and category in fact for fact in created["facts"])
    return found


def test_a_scene_posted_as_json_has_no_clusters_and_no_model(server: Server) -> None:
    scene = {"objects": [{"id": "a", "category": "stool", "centre": [0, 0.2, 2], "size": [0.4, 0.4, 0.4]}]}
    created = httpx.post(server.url + "/scenes", json=scene, timeout=30).json()
    assert created["model"] is None
    assert httpx.get(f"{server.url}/scenes/{created['id']}", timeout=30).json()["model"] is None
    response = httpx.get(f"{server.url}/scenes/{created['id']}/clusters", timeout=30)
    assert response.status_code == 404 and "no clusters" in response.json()["detail"]
    response = httpx.post(f"{server.url}/scenes/{created['id']}/clusters/0/label", json={"category": "stool"},
                          timeout=30)
    assert response.status_code == 404


def test_unknown_models_and_scenes_are_404(server: Server) -> None:
    for method, path, body in (("GET", "/models/nothing-here", None),
                               ("PUT", "/models/active", {"name": "nothing-here"}),
                               ("GET", "/scenes/s999/clusters", None),
                               ("POST", "/scenes/s999/clusters/0/label", {"category": "stool"}),
                               ("POST", "/scenes/s999/perceive", {"model": "bundled"})):
        response = httpx.request(method, server.url + path, json=body, timeout=30)
        assert response.status_code == 404, (path, response.text)
        assert response.json()["detail"]
    listing = httpx.get(server.url + "/models", timeout=30).json()
    assert listing["active"] == "bundled" and [m["name"] for m in listing["models"]][:1] == ["bundled"]


@needs_reference(FRAMES["f5"])
def test_teach_the_dining_room_over_http(server: Server) -> None:
    url = server.url
    # Two frames, perceived with the bundled model; each keeps its clusters.
    scenes = {frame: post_cloud(server, FRAMES[frame]) for frame in ("f1", "f3")}
    labelled: dict[str, int] = {}
    for frame, created in scenes.items():
        assert created["model"] == "bundled"
        assert httpx.get(f"{url}/scenes/{created['id']}", timeout=30).json()["model"] == "bundled"
        clusters = httpx.get(f"{url}/scenes/{created['id']}/clusters", timeout=30).json()["clusters"]
        assert [c["n"] for c in clusters] == list(range(len(clusters))) and len(clusters) >= 5
        assert all(c["label"] is None and c["points"] > 0 and len(c["centre"]) == 3 for c in clusters)
        assert {c["centre"][2] for c in clusters} >= {o["centre"][2] for o in created["objects"]}

        # Bad labels are refused and store nothing.
        for bad in ("dining chair", "1chair", "chair!", "x" * 41, ""):
            response = httpx.post(f"{url}/scenes/{created['id']}/clusters/0/label", json={"category": bad}, timeout=30)
            assert response.status_code == 422, (bad, response.text)
            assert response.json()["detail"]
        response = httpx.post(f"{url}/scenes/{created['id']}/clusters/{len(clusters)}/label",
                              json={"category": "stool"}, timeout=30)
        assert response.status_code == 404 and "no cluster" in response.json()["detail"]
        assert all(c["label"] is None for c in
                   httpx.get(f"{url}/scenes/{created['id']}/clusters", timeout=30).json()["clusters"])

        # Too few categories to train on, before anything is labelled: refused up front.
        if frame == "f1":
            response = httpx.post(url + "/models", json={"name": "too-few", "with_bundled": False}, timeout=30)
            assert response.status_code == 409 and "no cluster" in response.json()["detail"]
            assert httpx.get(url + "/models/too-few", timeout=30).status_code == 404

        if frame == "f1":   # one category labelled is not enough either; a label can be taken back (null)
            n, category = next(iter(labels_of(frame, clusters).items()))
            for given in ("stool", None, category):
                response = httpx.post(f"{url}/scenes/{created['id']}/clusters/{n}/label", json={"category": given},
                                      timeout=30)
                assert response.status_code == 200 and response.json() == {"n": n, "label": given}
            response = httpx.post(url + "/models", json={"name": "too-few", "with_bundled": False}, timeout=30)
            assert response.status_code == 409 and "at least 2 categories" in response.json()["detail"]
        for n, category in labels_of(frame, clusters).items():
            response = httpx.post(f"{url}/scenes/{created['id']}/clusters/{n}/label", json={"category": category},
                                  timeout=30)
            assert response.status_code == 200 and response.json() == {"n": n, "label": category}
            labelled[category] = labelled.get(category, 0) + 1
        shown = httpx.get(f"{url}/scenes/{created['id']}/clusters", timeout=30).json()["clusters"]
        assert {c["n"]: c["label"] for c in shown if c["label"]} == labels_of(frame, clusters)
    print(f"labelled: {labelled}")
    # The judged clutter was floor debris and far-wall blobs, which the segmentation now drops or cuts up
    # (38fab0d): the furniture must all be there; clutter comes from the bundled views anyway.
    assert {"dining-chair", "wing-chair", "sideboard"} <= labelled.keys()

    # Train in the background, with the bundled views.
    started = time.perf_counter()
    response = httpx.post(url + "/models", json={"name": "dining-room", "with_bundled": True}, timeout=60)
    assert response.status_code == 202, response.text
    assert response.json()["status"] == "training" and response.json()["name"] == "dining-room"
    again = httpx.post(url + "/models", json={"name": "dining-room", "with_bundled": True}, timeout=60)
    assert again.status_code == 409 and again.json()["detail"]
    status = wait_for(server, "dining-room")
    print(f"trained in {time.perf_counter() - started:.0f} s: {status}")
    assert status["status"] == "ready", status
    assert status["progress"] == 1.0 and 0.0 < status["accuracy"] <= 1.0 and status["error"] is None
    assert {"dining-chair", "wing-chair", "sideboard", "clutter", "armChair", "stool"} <= set(status["categories"])
    model_file = server.data / "models" / "dining-room.npz"
    assert model_file.exists()
    assert "dining-room" in {m["name"] for m in httpx.get(url + "/models", timeout=30).json()["models"]}

    # Active: the next cloud is perceived with it.
    response = httpx.put(url + "/models/active", json={"name": "dining-room"}, timeout=60)
    assert response.status_code == 200 and response.json() == {"active": "dining-room"}
    assert httpx.get(url + "/models", timeout=30).json()["active"] == "dining-room"
    f5 = post_cloud(server, FRAMES["f5"])
    assert f5["model"] == "dining-room"
    assert httpx.get(f"{url}/scenes/{f5['id']}", timeout=30).json()["model"] == "dining-room"
    print(f"f5 objects: {[(o['category'], o['centre']) for o in f5['objects']]}; narratives: {f5['narratives']}")
    words = {"dining-chair": ("a dining chair", "dining chairs"), "wing-chair": ("a wing chair", "wing chairs"),
             "sideboard": ("a sideboard", "sideboards")}
    # What f5 finds of the taught categories is narrated with their words. (Which of f5's clusters it finds
    # moves with the segmentation and a label or two, with 2-3 views a category: see the README; the frame
    # trained on, perceived again below, must find them.)
    narrated_with_words(f5, words)

    # Part 5: f1 again with the taught model, f5 again with the bundled one: new scenes, the old ones kept.
    again_f1 = httpx.post(f"{url}/scenes/{scenes['f1']['id']}/perceive", json={"model": "dining-room"}, timeout=300)
    assert again_f1.status_code == 201, again_f1.text
    again_f1 = again_f1.json()
    assert again_f1["id"] not in (scenes["f1"]["id"], f5["id"]) and again_f1["model"] == "dining-room"
    assert narrated_with_words(again_f1, words), again_f1["objects"]
    stored = httpx.get(f"{url}/scenes/{again_f1['id']}", timeout=30).json()
    assert stored["model"] == "dining-room" and stored["name"].endswith("(dining-room)")
    kept = httpx.get(f"{url}/scenes/{again_f1['id']}/clusters", timeout=30).json()["clusters"]
    assert len(kept) == len(httpx.get(f"{url}/scenes/{scenes['f1']['id']}/clusters", timeout=30).json()["clusters"])
    assert all(c["label"] is None for c in kept)   # the labels stay with the scene they were given in
    bundled_f5 = httpx.post(f"{url}/scenes/{f5['id']}/perceive", json={"model": "bundled"}, timeout=300).json()
    assert bundled_f5["model"] == "bundled"
    assert not {o["category"] for o in bundled_f5["objects"]} & words.keys()
    assert httpx.get(f"{url}/scenes/{f5['id']}", timeout=30).json()["model"] == "dining-room"
    response = httpx.post(f"{url}/scenes/{f5['id']}/perceive", json={"model": "not-trained"}, timeout=30)
    assert response.status_code == 404


def test_teaching_needs_the_write_role(tmp_path: Path) -> None:
    """With tokens on, a read token may list clusters and models but not label, train, activate or perceive."""
    from tests.test_auth import READ, WRITE, bearer, token_file

    running = Server(tmp_path / "data", "--token-file", str(token_file(tmp_path)))
    try:
        for method, path, body in (("POST", "/scenes/s1/clusters/0/label", {"category": "stool"}),
                                   ("POST", "/models", {"name": "mine", "with_bundled": True}),
                                   ("PUT", "/models/active", {"name": "bundled"}),
                                   ("POST", "/scenes/s1/perceive", {"model": "bundled"})):
            response = httpx.request(method, running.url + path, json=body, headers=bearer(READ), timeout=30)
            assert response.status_code == 403, (path, response.text)
            response = httpx.request(method, running.url + path, json=body, headers=bearer(WRITE), timeout=30)
            assert response.status_code in (200, 404, 409), (path, response.text)   # let in: no scene s1, no label
        assert httpx.get(running.url + "/models", headers=bearer(READ), timeout=30).status_code == 200
        assert httpx.get(running.url + "/scenes/s1/clusters", headers=bearer(READ), timeout=30).status_code == 404
    finally:
        running.stop()


def test_a_kept_cluster_is_described_as_the_cloud_s_cluster() -> None:
    """The points kept of a cluster (2 cm cubes, their counts and their points' colours) give the classifier
    the descriptor of the cluster itself; beyond the bound, a seeded subset of cubes."""
    import numpy as np
    from qsn3d.perception.capture import load_model
    from qsn3d.server.teaching import MAX_CLUSTER_POINTS, cluster_cloud, thin

    rng = np.random.default_rng(3)
    seat = np.stack([rng.uniform(-0.25, 0.25, 4000), np.full(4000, 0.9), rng.uniform(2.0, 2.5, 4000)], axis=1)
    back = np.stack([rng.uniform(-0.25, 0.25, 4000), rng.uniform(0.4, 0.9, 4000), np.full(4000, 2.5)], axis=1)
    points = np.round(np.vstack([seat, back]) / 0.01) * 0.01 + rng.normal(0, 0.002, (8000, 3))
    colours = rng.integers(0, 256, (8000, 3), dtype=np.uint8)
    means, kept_colours, counts = thin(points, colours)
    assert counts.sum() == len(points) and len(means) < len(points)
    record = {"cloud": {"xyz": base64.b64encode(means.astype(np.float32).tobytes()).decode(),
                        "rgb": base64.b64encode(kept_colours.tobytes()).decode(),
                        "count": base64.b64encode(counts.astype(np.uint32).tobytes()).decode()}}
    kept_points, kept_rgb = cluster_cloud(record)
    model = load_model(None)
    before, after = model.cluster_descriptor(points, colours=colours), model.cluster_descriptor(kept_points,
                                                                                                colours=kept_rgb)
    assert np.allclose(before, after, atol=1e-5, equal_nan=True)
    few, few_colours, few_counts = thin(points, colours, limit=50)
    assert len(few) == 50 and len(few_colours) == few_counts.sum() < len(points)
    assert MAX_CLUSTER_POINTS >= 5000


@pytest.fixture(params=["sqlite", "postgresql"])
def location(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    """A fresh store: a directory, or a new database on the session's PostgreSQL server (tests/conftest.py)."""
    if request.param == "sqlite":
        return str(tmp_path / "data")
    return request.getfixturevalue("postgres").database()


def test_both_stores_keep_clusters_and_labels_with_their_scene(location: str) -> None:
    """Clusters are written with their scene, labels one transaction each, both kept across a reopen and
    deleted with the scene; a scene without clusters has none."""
    from qsn3d.server.store import SceneClusters, SceneStore

    scene = {"objects": [{"id": "o", "category": "stool", "centre": [0, 0.7, 2], "size": [0.4, 0.5, 0.4],
                          "facing": None}]}
    records = [{"n": 0, "centre": [0, 0.7, 2], "cloud": {}}, {"n": 1, "centre": [1, 0.7, 3], "cloud": {}}]
    store = SceneStore.open(location)
    try:
        plain = store.add(scene)
        kept = store.add(scene, None, SceneClusters("bundled", records))
        assert store.clusters(plain.id) is None and store.clusters("s999") is None
        assert store.clusters(kept.id) == SceneClusters("bundled", records, {})
        assert store.set_label(kept.id, 1, "dining-chair") and store.set_label(kept.id, 0, "stool")
        assert store.set_label(kept.id, 0, None)                    # taken back
        assert not store.set_label(kept.id, 2, "stool") and not store.set_label(plain.id, 0, "stool")
        assert store.labelled_clusters() == [(kept.id, records[1], "dining-chair")]
    finally:
        store.close()
    store = SceneStore.open(location)
    try:
        assert store.clusters(kept.id) == SceneClusters("bundled", records, {1: "dining-chair"})
        assert store.delete(kept.id)
        assert store.clusters(kept.id) is None and store.labelled_clusters() == []
        assert len(store) == 1
    finally:
        store.close()


# --- a depth image over HTTP: multipart depth + intrinsics (+ colour, depth_scale) ---------------------------

DEPTH = REAL / "nyu_diningroom_f1_depth.pgm"
COLOUR = REAL / "nyu_diningroom_f1_color.png"
INTRINSICS = REAL / "nyu_diningroom_intrinsics.json"


def _objects(scene: dict) -> list[tuple[str, list[float]]]:
    return [(o["category"], o["centre"]) for o in scene["objects"]]


@needs_reference(DEPTH)
def test_a_depth_image_is_perceived_as_the_command_line_perceives_it(server: Server, tmp_path: Path) -> None:
    """A PGM with its intrinsics and colour frame, and the same depths as a 16-bit PNG with plain fx/fy/cx/cy
    intrinsics and depth_scale: the scenes `qsn3d describe IMAGE --intrinsics JSON` perceives, kept with their
    clusters and their squares of the camera view."""
    import numpy as np
    from PIL import Image
    from qsn3d.perception.cloud_io import read_intrinsics
    from qsn3d.server.capture import perceive_file
    from qsn3d.server.teaching import camera_cells

    # The module's server may have a taught model active (the dining-room test): back to the bundled one.
    assert httpx.put(server.url + "/models/active", json={"name": "bundled"}, timeout=60).status_code == 200
    parts = {"depth": (DEPTH.name, DEPTH.read_bytes()), "intrinsics": (INTRINSICS.name, INTRINSICS.read_bytes()),
             "colour": (COLOUR.name, COLOUR.read_bytes())}
    response = httpx.post(server.url + "/scenes", files=parts, timeout=300)
    assert response.status_code == 201, response.text
    created = response.json()
    # The command line's reading: the colour frame beside the image, the intrinsics given.
    perceived = perceive_file(DEPTH, None, options={"intrinsics": str(INTRINSICS)}, details=True)
    expected = perceived.scene
    assert _objects(created) == _objects(expected) and len(created["objects"]) >= 1
    assert created["model"] == "bundled"
    stored = httpx.get(f"{server.url}/scenes/{created['id']}", timeout=30).json()
    assert stored["name"] == "nyu_diningroom_f1_depth" and stored["model"] == "bundled"
    clusters = httpx.get(f"{server.url}/scenes/{created['id']}/clusters", params={"cells": "true"},
                         timeout=30).json()["clusters"]
    assert len(clusters) >= 5 and all(c["cells"] for c in clusters)
    assert all(0 <= u < 80 and 0 <= v < 60 for c in clusters for u, v in c["cells"])
    # The squares are those of the depth image's own camera (NYU's fx 518, cx 325.5), not Kinect v1's (525,
    # 319.5): the camera view the page draws and clicks in is the capture's.
    nyu = read_intrinsics(INTRINSICS)
    assert [c["cells"] for c in clusters] == [camera_cells(c.points_camera, intrinsics=nyu)
                                              for c in perceived.clusters][:len(clusters)]
    assert any(c["cells"] != camera_cells(k.points_camera) for c, k in zip(clusters, perceived.clusters, strict=False))
    listing = httpx.get(f"{server.url}/scenes/{created['id']}/clusters", params={"cells": "true"}, timeout=30).json()
    assert listing["view"] == {"width": 640, "height": 480}
    plain = httpx.get(f"{server.url}/scenes/{created['id']}/clusters", timeout=30).json()
    assert all("cells" not in c for c in plain["clusters"]) and "view" not in plain

    # The same depths as a 16-bit PNG in half millimetres, without colour, with depth_scale 2000 and
    # plain intrinsics: the scene of the PGM perceived without its colour frame.
    depth = np.frombuffer(DEPTH.read_bytes()[-640 * 480 * 2:], dtype=">u2").reshape(480, 640)
    png = tmp_path / "f1_depth.png"
    assert depth.max() < 32768
    Image.fromarray((depth * 2).astype(np.uint16)).save(png)
    assert Image.open(png).mode.startswith("I;16")
    plain_intrinsics = json.dumps({"width": 640, "height": 480, "fx": 518.0, "fy": 519.0, "cx": 325.5, "cy": 253.5})
    response = httpx.post(server.url + "/scenes", files={"depth": (png.name, png.read_bytes()),
                                                         "intrinsics": ("i.json", plain_intrinsics)},
                          data={"depth_scale": "2000"}, timeout=300)
    assert response.status_code == 201, response.text
    alone = tmp_path / "alone" / DEPTH.name               # no colour frame beside it
    alone.parent.mkdir()
    alone.write_bytes(DEPTH.read_bytes())
    assert _objects(response.json()) == _objects(perceive_file(alone, None, options={"intrinsics": str(INTRINSICS)}))

    # Every other pixel of it, 320x240 with its camera's intrinsics halved: the camera view is 320x240, its
    # 8-pixel squares 40 x 30.
    half = tmp_path / "f1_half_depth.png"
    Image.fromarray((depth[::2, ::2] * 2).astype(np.uint16)).save(half)
    half_intrinsics = json.dumps({"width": 320, "height": 240, "fx": 259.0, "fy": 259.5, "cx": 162.5, "cy": 126.5})
    response = httpx.post(server.url + "/scenes", files={"depth": (half.name, half.read_bytes()),
                                                         "intrinsics": ("i.json", half_intrinsics)},
                          data={"depth_scale": "2000"}, timeout=300)
    assert response.status_code == 201, response.text
    listing = httpx.get(f"{server.url}/scenes/{response.json()['id']}/clusters", params={"cells": "true"},
                        timeout=30).json()
    assert listing["view"] == {"width": 320, "height": 240} and listing["clusters"]
    assert all(0 <= u < 40 and 0 <= v < 30 for c in listing["clusters"] for u, v in c["cells"])
    assert max(v for c in listing["clusters"] for _, v in c["cells"]) >= 20  # the lower part of the image too


@needs_reference(DEPTH)
def test_a_depth_image_without_intrinsics_or_with_bad_parts_is_refused(server: Server) -> None:
    """Each bad upload of a depth image: 422 with a reason that says what is wrong; nothing stored."""
    depth, intrinsics, colour = DEPTH.read_bytes(), INTRINSICS.read_bytes(), COLOUR.read_bytes()
    before = httpx.get(server.url + "/scenes", timeout=30).json()["count"]

    def plain(**values: object) -> tuple[str, str]:
        return "i.json", json.dumps({"width": 640, "height": 480, "fx": 518.0, "fy": 519.0, "cx": 325.5,
                                     "cy": 253.5, **values})

    cases = {
        "a depth image needs its camera's intrinsics": [
            {"content": depth, "headers": {"content-type": "application/octet-stream"}},     # raw: no room for them
            {"files": {"depth": ("f1.pgm", depth)}},
            {"files": {"file": ("f1.pgm", depth)}},                                          # found by its bytes
            {"files": {"depth": ("f1.pgm", depth), "colour": ("c.png", colour)}}],
        "the depth part is not a depth image": [
            {"files": {"depth": ("f1.png", b"not an image at all"), "intrinsics": ("i.json", intrinsics)}}],
        "image mode RGB is not a depth image": [                                              # a colour PNG
            {"files": {"depth": ("f1.png", colour), "intrinsics": ("i.json", intrinsics)}}],
        "truncated PGM": [{"files": {"depth": ("f1.pgm", depth[:5000]), "intrinsics": ("i.json", intrinsics)}}],
        "the intrinsics part is not JSON": [{"files": {"depth": ("f1.pgm", depth), "intrinsics": ("i.json", b"{fx")}}],
        "the intrinsics part must be a JSON object": [
            {"files": {"depth": ("f1.pgm", depth), "intrinsics": ("i.json", b"[525, 525]")}}],
        "the intrinsics part lacks height, cy": [
            {"files": {"depth": ("f1.pgm", depth), "intrinsics": ("i.json", b'{"width": 640, "fx": 1, "fy": 1, '
                                                                             b'"cx": 1}')}}],
        "the intrinsics part is not an intrinsics JSON": [
            {"files": {"depth": ("f1.pgm", depth), "intrinsics": plain(fx="wide")}}],
        "fx and fy positive": [{"files": {"depth": ("f1.pgm", depth), "intrinsics": plain(fx=0)}}],
        "image is 640x480 but the intrinsics are for 320x240": [
            {"files": {"depth": ("f1.pgm", depth), "intrinsics": plain(width=320, height=240)}}],
        "depth_scale must be a positive number": [
            {"files": {"depth": ("f1.pgm", depth), "intrinsics": ("i.json", intrinsics)},
             "data": {"depth_scale": "0"}}],
        "is not a number": [
            {"files": {"depth": ("f1.pgm", depth), "intrinsics": ("i.json", intrinsics)},
             "data": {"depth_scale": "a lot"}}],
        "the colour image: image mode": [                                                      # the depth image twice
            {"files": {"depth": ("f1.pgm", depth), "intrinsics": ("i.json", intrinsics), "colour": ("c.png", depth)}}],
        "intrinsics: only with a depth image": [
            {"files": {"file": ("room.pcd", b"# .PCD v0.7\nVERSION 0.7\n"), "intrinsics": ("i.json", intrinsics)}}],
    }
    for reason, requests in cases.items():
        for request in requests:
            response = httpx.post(server.url + "/scenes", timeout=120, **request)
            assert response.status_code == 422, (reason, response.text)
            assert reason in response.json()["detail"], (reason, response.json())
            assert "/tmp" not in response.json()["detail"]          # no path of the service's own
    assert httpx.get(server.url + "/scenes", timeout=30).json()["count"] == before


@needs_reference(FRAMES["f5"])
def test_the_target_over_http_f1_f3_labelled_by_the_annotations_then_f5(tmp_path: Path) -> None:
    """Issue 16's target over HTTP, with our annotations (scripts/evaluate_teaching.py --http, here against
    `qsn3d serve` on loopback with a store of its own): post f1 and f3 as depth images with their intrinsics and
    colour frames, label their clusters by the annotated pieces (box labelling: the piece whose box and range
    gate hold half a cluster's points, else clutter), train
    with the bundled views, make the model active, post f5. At least what was measured is found with the taught
    category, the armchair (from behind) facing away; nothing is reported where no furniture stands."""
    import importlib.util

    from tests.test_teach import assert_f5_floor

    spec = importlib.util.spec_from_file_location("evaluate_teaching", ROOT / "scripts" / "evaluate_teaching.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    server = Server(tmp_path / "data")
    try:
        report = module.evaluate_http(tmp_path / "data", "name", "box", verbose=False, url=server.url)
    finally:
        server.stop()
    print(module.text_report(report))
    assert_f5_floor(report, module)
