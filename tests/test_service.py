"""The HTTP service, end to end: a real `qsn3d serve` (uvicorn, a subprocess) spoken to over HTTP."""

from __future__ import annotations

import json
import os
import subprocess
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.support import Server

ROOT = Path(__file__).resolve().parent.parent
SWIPL = (ROOT / ".local" / "swipl-path").read_text().strip() if (ROOT / ".local" / "swipl-path").exists() else "swipl"
SCENE = json.loads((ROOT / "scenes" / "living-room.json").read_text())
MAX_BODY = 200_000


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    running = Server(tmp_path_factory.mktemp("service") / "data", "--max-body", str(MAX_BODY))
    yield running
    running.stop()


@pytest.fixture(scope="module")
def client(server: Server) -> Iterator[httpx.Client]:
    with httpx.Client(base_url=server.url, timeout=30) as http:
        yield http


@pytest.fixture(scope="module")
def stored(client: httpx.Client) -> str:
    response = client.post("/scenes", json=SCENE)
    assert response.status_code == 201, response.text
    return response.json()["id"]


def test_post_scene_answers_id_objects_facts_narratives(client: httpx.Client) -> None:
    response = client.post("/scenes", json=SCENE | {"tags": ["home"], "time": "2024-05-01T10:00:00Z"})
    assert response.status_code == 201
    body = response.json()
    assert set(body) == {"id", "objects", "facts", "narratives", "rejected", "model"}
    assert body["model"] is None  # posted as JSON: no model perceived it
    assert body["rejected"] == []  # nothing set aside in a scene JSON without "rejected"
    assert body["id"].startswith("s")
    assert [o["id"] for o in body["objects"]] == ["armchair", "office_chair", "bin", "stool"]
    assert "location_wrt_observer(armchair, left)." in body["facts"]
    assert set(body["narratives"]) == {"A", "B"}
    got = client.get(f"/scenes/{body['id']}").json()
    assert got["tags"] == ["home"] and got["time"] == "2024-05-01T10:00:00.000Z"
    assert got["name"] == SCENE["name"]


def test_raw_json_body_without_content_type(client: httpx.Client) -> None:
    response = client.post("/scenes", content=json.dumps(SCENE).encode(),
                           headers={"content-type": "application/octet-stream"})
    assert response.status_code == 201


def test_list_get_describe_facts_delete(client: httpx.Client, stored: str, tmp_path: Path) -> None:
    listing = client.get("/scenes").json()
    assert stored in [s["id"] for s in listing["scenes"]] and listing["count"] >= 1
    assert client.get(f"/scenes/{stored}").json()["objects"][0]["category"] == "armChair"
    for saliency in ("size", "proximity", "both"):
        for style in ("paper", "extended"):
            described = client.get(f"/scenes/{stored}/describe", params={"saliency": saliency, "style": style})
            assert described.status_code == 200
            expected = {"size": {"A"}, "proximity": {"B"}, "both": {"A", "B"}}[saliency]
            assert described.json()["id"] == stored and set(described.json()["narratives"]) == expected
    assert client.get(f"/scenes/{stored}/describe", params={"saliency": "colour"}).status_code == 422
    facts = client.get(f"/scenes/{stored}/facts")
    assert facts.status_code == 200 and facts.headers["content-type"].startswith("text/plain")
    path = tmp_path / "facts.pl"
    path.write_text(facts.text)
    consulted = subprocess.run([SWIPL, "-q", "-g", f"consult('{path}')",
                                "-g", "forall(location_wrt_observer(O, left), (write(O), nl))", "-t", "halt"],
                               capture_output=True, text=True, timeout=30)
    assert consulted.returncode == 0 and consulted.stdout.split() == ["armchair", "bin"], consulted.stderr
    extra = client.post("/scenes", json=SCENE).json()["id"]
    assert client.delete(f"/scenes/{extra}").json() == {"id": extra, "deleted": True}
    assert client.get(f"/scenes/{extra}").status_code == 404
    assert client.delete(f"/scenes/{extra}").status_code == 404


def test_unknown_scene_is_404_with_a_reason(client: httpx.Client) -> None:
    for path in ("/scenes/s999999", "/scenes/nope/describe", "/scenes/nope/facts"):
        response = client.get(path)
        assert response.status_code == 404 and "no stored scene" in response.json()["detail"]
    assert client.get("/diff", params={"before": "nope", "after": "nope2"}).status_code == 404
    assert client.post("/ask", json={"query": "true", "scene": "nope"}).status_code == 404


@pytest.mark.parametrize("body", [
    b"", b"{", b"[]", b'{"objects": 3}', b'{"objects": [{"id": "a"}]}', b"\xff\xfe",
    json.dumps({"objects": [{"id": "a", "category": "stool", "centre": [1, 2], "size": [1, 1, 1]}]}).encode(),
    json.dumps({"objects": [{"id": "a", "category": "stool", "centre": [1e999, 0, 0], "size": [1, 1, 1]}]}).encode(),
    b'{"objects": [{"id": "a", "category": "stool", "centre": [' + b"9" * 400 + b', 0, 0], "size": [1, 1, 1]}]}',
    b'{"objects": [], "params": {"colour": 1}}', b'{"objects": [], "time": "yesterday"}',
    b"[" * 100_000, b"not a scene nor a cloud",
])
def test_bad_scene_bodies_are_422_with_a_reason(client: httpx.Client, body: bytes) -> None:
    response = client.post("/scenes", content=body, headers={"content-type": "application/json"})
    assert response.status_code == 422, response.text
    assert response.json()["detail"]


def test_bodies_over_the_limit_are_413(client: httpx.Client) -> None:
    big = b'{"objects": [], "pad": "' + b"x" * (MAX_BODY + 10) + b'"}'
    response = client.post("/scenes", content=big, headers={"content-type": "application/json"})
    assert response.status_code == 413 and "larger than" in response.json()["detail"]

    def chunks() -> Iterator[bytes]:  # no Content-Length: streamed
        for _ in range(30):
            yield b"x" * 10_000

    response = client.post("/scenes", content=chunks(), headers={"content-type": "application/octet-stream"})
    assert response.status_code == 413


def test_ask_with_a_prolog_goal(client: httpx.Client, stored: str) -> None:
    response = client.post("/ask", json={"query": "location_wrt_observer(O, left)", "scene": stored})
    assert response.status_code == 200
    assert response.json() == {"bindings": [{"O": "armchair"}, {"O": "bin"}], "truncated": False}
    refused = client.post("/ask", json={"query": "shell(ls)", "scene": stored})
    assert refused.status_code == 422 and refused.json()["kind"] == "refused"
    for bad in ({}, {"query": "true", "question": "why?"}, {"query": 3}, {"query": "true", "extra": 1}):
        assert client.post("/ask", json=bad).status_code == 422


def test_docs_and_health(client: httpx.Client, stored: str) -> None:
    assert client.get("/docs").status_code == 200
    spec = client.get("/openapi.json").json()
    assert {"/scenes", "/scenes/{scene_id}", "/scenes/{scene_id}/describe", "/scenes/{scene_id}/facts", "/ask",
            "/diff", "/health"} <= set(spec["paths"])
    assert "SceneIn" in spec["components"]["schemas"]
    health = client.get("/health").json()
    assert health["status"] == "ok" and health["scenes"] >= 1


HOSTILE_GOALS = ["halt", "shell('touch /tmp/qsn3d-pwned-http')", "retractall(_)", "qsn3d_model:object(_,_,_,_,_,_)",
                 "between(1, inf, _), fail", "length(_, 300000000)", "assertz(user:stored_scene(s1, x))",
                 "open('/etc/passwd', read, _)", "X = f(X)", "between(1, inf, N), atom_concat(a, N, _), fail",
                 "G = halt, G", "system:halt(0)", "abolish(location_wrt_observer/2)"]


def test_hostile_goals_over_http_change_nothing(client: httpx.Client, stored: str) -> None:
    before = client.get(f"/scenes/{stored}").json(), client.get(f"/scenes/{stored}/facts").text
    listing = client.get("/scenes").json()
    for goal in HOSTILE_GOALS:
        response = client.post("/ask", json={"query": goal, "scene": stored})
        assert response.status_code == 422, (goal, response.text)
        assert client.get("/health").status_code == 200
    assert (client.get(f"/scenes/{stored}").json(), client.get(f"/scenes/{stored}/facts").text) == before
    assert client.get("/scenes").json() == listing
    assert not Path("/tmp/qsn3d-pwned-http").exists()


json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=True) | st.text(max_size=20),
    lambda children: st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=10), children, max_size=4),
    max_leaves=20)
vectors = st.one_of(st.lists(st.floats(allow_nan=False, width=32), min_size=3, max_size=3), json_values)
objects = st.fixed_dictionaries({"id": st.text(max_size=8) | json_values, "category": st.text(max_size=8),
                                 "centre": vectors, "size": vectors},
                                optional={"facing": vectors, "confidence": json_values})
scenes = st.fixed_dictionaries({"objects": st.lists(objects, max_size=4)},
                               optional={"id": json_values, "params": json_values, "tags": json_values,
                                         "time": json_values, "name": json_values})


@settings(max_examples=120, deadline=None, suppress_health_check=list(HealthCheck))
@given(body=st.one_of(json_values, scenes))
def test_fuzzed_bodies_never_get_a_500(client: httpx.Client, body: object) -> None:
    response = client.post("/scenes", content=json.dumps(body).encode(), headers={"content-type": "application/json"})
    assert response.status_code in (201, 422), (body, response.text)
    asked = client.post("/ask", content=json.dumps(body).encode(), headers={"content-type": "application/json"})
    assert asked.status_code < 500, (body, asked.text)


@settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck))
@given(goal=st.text(max_size=60), raw=st.binary(max_size=200))
def test_fuzzed_goals_and_raw_bytes_never_get_a_500(client: httpx.Client, stored: str, goal: str, raw: bytes) -> None:
    assert client.post("/ask", json={"query": goal, "scene": stored}).status_code < 500
    assert client.post("/scenes", content=raw).status_code < 500
    assert client.post("/scenes", content=raw, headers={"content-type": "multipart/form-data; boundary=x"}
                       ).status_code < 500


def test_kill_9_mid_stream_loses_no_acknowledged_scene(tmp_path: Path) -> None:
    data = tmp_path / "data"
    first = Server(data)
    acknowledged: dict[str, list] = {}
    stop = threading.Event()

    def writer(worker: int) -> None:
        with httpx.Client(base_url=first.url, timeout=10) as http:
            n = 0
            while not stop.is_set():
                scene = json.loads(json.dumps(SCENE))
                scene["objects"][3]["centre"] = [worker + n / 1000, 0.77, 2.2]
                try:
                    response = http.post("/scenes", json=scene)
                except httpx.HTTPError:
                    return                      # the server died under us: not acknowledged
                if response.status_code == 201:
                    acknowledged[response.json()["id"]] = response.json()["objects"]
                n += 1

    threads = [threading.Thread(target=writer, args=(w,)) for w in range(4)]
    for thread in threads:
        thread.start()
    time.sleep(1.5)
    first.kill()                                # kill -9, mid-stream
    stop.set()
    for thread in threads:
        thread.join(timeout=30)
    assert len(acknowledged) > 10
    second = Server(data)
    try:
        with httpx.Client(base_url=second.url, timeout=10) as http:
            present = {s["id"] for s in http.get("/scenes", params={"limit": 100_000}).json()["scenes"]}
            assert set(acknowledged) <= present
            for identifier, stored_objects in acknowledged.items():
                assert http.get(f"/scenes/{identifier}").json()["objects"] == stored_objects
    finally:
        second.stop()


def test_torn_last_record_does_not_stop_the_service(tmp_path: Path) -> None:
    data = tmp_path / "data"
    first = Server(data)
    with httpx.Client(base_url=first.url, timeout=10) as http:
        ids = [http.post("/scenes", json=SCENE).json()["id"] for _ in range(4)]
    first.kill()
    wal = data / "scenes.db-wal"
    with open(wal, "r+b") as handle:          # tear the last write
        handle.truncate(os.path.getsize(wal) - 1500)
    second = Server(data)
    try:
        with httpx.Client(base_url=second.url, timeout=10) as http:
            health = http.get("/health").json()
            assert health["scenes"] == 3 and any("write-ahead log" in line for line in health["dropped"])
            assert [s["id"] for s in http.get("/scenes").json()["scenes"]] == ids[:3]
    finally:
        second.stop()


def test_ask_with_an_english_question(client: httpx.Client, stored: str) -> None:
    # The README's session: the answer and the facts it rests on.
    response = client.post("/ask", json={"question": "where is the armchair?", "scene": stored})
    assert response.status_code == 200, response.text
    assert response.json() == {
        "answer": "The armchair is on the left, in the background (oriented to the front), to the right of the "
                  "office chair.",
        "facts": ["location_wrt_observer(armchair, left).", "distance_wrt_observer(armchair, background).",
                  "is_oriented(yes, armchair, front).", "location_wrt_close_object(office_chair, armchair, right)."]}


def test_diff(client: httpx.Client, stored: str) -> None:
    moved = json.loads(json.dumps(SCENE))
    moved["objects"][0]["centre"] = [1.2, 0.55, 3.2]
    after = client.post("/scenes", json=moved).json()["id"]
    assert client.get("/diff", params={"before": stored}).status_code == 422
    assert client.get("/diff", params={"before": stored, "after": "s999"}).status_code == 404
    response = client.get("/diff", params={"before": stored, "after": after})
    assert response.status_code == 200, response.text
    assert response.json() == {   # the README's session
        "changes": ["moved(armchair, armchair, 2.3, [location_wrt_observer(left, right), "
                    "location_wrt_close_object(office_chair, right, left)])."],
        "plan": ["move(armchair, intrinsic(office_chair, right))."],
        "steps": [{"action": "move", "object": "armchair", "category": "armChair", "to": [-1.1, 0.55, 3.2],
                   "facing": [0.0, 0.0, -1.0], "relative_to": "office_chair",
                   "text": "Put the armchair back to the right of the office chair, 3.2 m ahead of you, oriented to "
                           "the front."}],
        "verified": True,
        "unrestored": [],
        "text": "The armchair moved 2.30 m (from the left to the right, relative to the office chair from its right "
                "to its left). Put the armchair back to the right of the office chair, 3.2 m ahead of you, oriented "
                "to the front."}


def test_point_cloud_uploads_are_perceived_or_refused_with_a_reason(client: httpx.Client) -> None:
    # Three points have no floor: refused with perception's reason, raw or as a multipart file.
    cloud = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n" \
            b"end_header\n0 0 1\n0 1 1\n1 0 1\n"
    reason = ("the point cloud could not be perceived: no floor found: no large, roughly horizontal plane with "
              "nothing below it (no roughly horizontal plane at all)")
    raw = client.post("/scenes", content=cloud, headers={"content-type": "application/octet-stream"})
    multipart = client.post("/scenes", files={"file": ("room.ply", cloud, "application/octet-stream")})
    for response in (raw, multipart):
        assert response.status_code == 422 and response.json() == {"detail": reason}


def test_the_bundled_capture_is_perceived(tmp_path: Path) -> None:
    # A server of its own: the capture (1.7 MB) is over the module server's --max-body.
    own = Server(tmp_path / "data")
    try:
        with httpx.Client(base_url=own.url, timeout=120) as client:
            capture = (ROOT / "scenes" / "living-room.pcd").read_bytes()
            perceived = client.post("/scenes", files={"file": ("living-room.pcd", capture, "application/octet-stream")})
            assert perceived.status_code == 201, perceived.text
            assert sorted(o["category"] for o in perceived.json()["objects"]) == [
                "armChair", "officeChair", "rubbishBin", "stool"]
            assert client.get(f"/scenes/{perceived.json()['id']}").json()["name"] == "living-room"
    finally:
        own.stop()
