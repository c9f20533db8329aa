"""The categories' knowledge asked as Prolog goals (kb/sandbox.pl, knowledge_predicate/1): over HTTP from a
real `qsn3d serve` (uvicorn, a subprocess) that has perceived nothing, from `qsn3d ask --query` and in
`qsn3d repl`, each with the size ranges of the model in use (the bundled one, or the active one), also after
another worker wrote the active file and after a scene was perceived with another model (the service states the
ranges again only then: server/teaching.py, Models.state_active_ranges)."""

from __future__ import annotations

import copy
import json
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from qsn3d.perception.capture import load_model

from tests.support import Server

ROOT = Path(__file__).resolve().parent.parent
SCENE = json.loads((ROOT / "scenes" / "living-room.json").read_text())
GOAL = "category_size_range(officeChair, height, L, H)"


def bundled_sizes(stage: str = "first") -> dict[str, dict[str, list[float]]]:
    """The bundled model file's learnt ranges (its category_info), the first stage's or the fallback's."""
    model = load_model(None)
    info = (model.category_info if stage == "first" else model.fallback.category_info)
    return {category: entry["size"] for category, entry in info.items() if isinstance(entry.get("size"), dict)}


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    running = Server(tmp_path_factory.mktemp("knowledge") / "data")
    yield running
    running.stop()


@pytest.fixture(scope="module")
def client(server: Server) -> Iterator[httpx.Client]:
    with httpx.Client(base_url=server.url, timeout=60) as http:
        yield http


def ask(client: httpx.Client, goal: str, scene: str | None = None) -> httpx.Response:
    return client.post("/ask", json={"query": goal, **({"scene": scene} if scene else {})})


def test_a_fresh_service_answers_the_bundled_models_ranges(client: httpx.Client) -> None:
    # Nothing stored, nothing perceived: the goal is about the categories, not a scene.
    low, high = bundled_sizes()["officeChair"]["height"]
    response = ask(client, GOAL)
    assert response.status_code == 200, response.text
    assert response.json() == {"bindings": [{"L": low, "H": high}], "truncated": False}
    every = ask(client, "category_size_range(C, M, L, H)").json()["bindings"]
    assert {(b["C"], b["M"]): [b["L"], b["H"]] for b in every} == {
        (category, measure): bounds for category, size in bundled_sizes().items() for measure, bounds in size.items()}
    fallback = ask(client, "fallback_size_range(C, M, L, H)").json()["bindings"]
    assert fallback and {(b["C"], b["M"]): [b["L"], b["H"]] for b in fallback} == {
        (category, measure): bounds for category, size in bundled_sizes("fallback").items()
        for measure, bounds in size.items()}
    seats = ask(client, "seat_category(C), category_parent(C, chair)").json()["bindings"]
    assert {"C": "officeChair"} in seats and {"C": "armChair"} in seats
    assert ask(client, "location_wrt_observer(O, L)").json() == {"bindings": [], "truncated": False}
    # an English question still needs a scene
    assert client.post("/ask", json={"question": "where is the stool?"}).status_code == 404


def test_refused_goals_are_still_refused_with_their_reason(client: httpx.Client) -> None:
    for goal in ("assertz(category_size_range(sofa, height, 0.0, 9.0))", "retract(category_size_range(_, _, _, _))",
                 "qsn3d_plausibility:category_size_range(C, M, L, H)", "call(category_size_range, C, M, L, H)",
                 "set_size_ranges([], [])", "shell(ls)"):
        response = ask(client, goal)
        assert response.status_code == 422, (goal, response.text)
        body = response.json()
        assert body["kind"] == "refused" and body["detail"].startswith("refused"), (goal, body)
    low, high = bundled_sizes()["officeChair"]["height"]
    assert ask(client, GOAL).json()["bindings"] == [{"L": low, "H": high}]     # nothing changed


def test_knowledge_joined_with_a_stored_scenes_facts(client: httpx.Client) -> None:
    created = client.post("/scenes", json=SCENE)
    assert created.status_code == 201, created.text
    identifier = created.json()["id"]
    goal = "is_categorized(O, officeChair), category_size_range(officeChair, height, L, H)"
    low, high = bundled_sizes()["officeChair"]["height"]
    for _ in range(2):              # the second time from the scene's remembered facts
        response = ask(client, goal, identifier)
        assert response.status_code == 200, response.text
        assert response.json()["bindings"] == [{"O": "office_chair", "L": low, "H": high}]


def save_model(server: Server, name: str, height: list[float]) -> None:
    """A model of the store's own: the bundled one with another office chair's height range, ready."""
    model = copy.deepcopy(load_model(None))
    sizes = copy.deepcopy(model.category_info)
    sizes["officeChair"]["size"]["height"] = height
    model.category_info = sizes
    directory = server.data / "models"
    directory.mkdir(parents=True, exist_ok=True)
    model.save(directory / f"{name}.npz")
    (directory / f"{name}.json").write_text(json.dumps({
        "name": name, "status": "ready", "progress": 1.0, "accuracy": None,
        "categories": [str(c) for c in model.classes_], "error": None}))


def test_the_active_models_ranges_once_it_is_made_active(client: httpx.Client, server: Server) -> None:
    # A model of the store's own (the bundled one with a taller office chair), made active over HTTP.
    save_model(server, "taller", [0.25, 1.45])
    try:
        assert client.put("/models/active", json={"name": "taller"}).status_code == 200
        assert ask(client, GOAL).json()["bindings"] == [{"L": 0.25, "H": 1.45}]
    finally:
        assert client.put("/models/active", json={"name": "bundled"}).status_code == 200
    low, high = bundled_sizes()["officeChair"]["height"]
    assert ask(client, GOAL).json()["bindings"] == [{"L": low, "H": high}]


def test_the_ranges_follow_the_active_file_another_worker_writes(client: httpx.Client, server: Server) -> None:
    # Another worker's PUT /models/active writes the store's active file: this one's next goal reads it.
    save_model(server, "shorter", [0.25, 0.95])
    active = server.data / "models" / "active.json"
    low, high = bundled_sizes()["officeChair"]["height"]
    assert ask(client, GOAL).json()["bindings"] == [{"L": low, "H": high}]
    try:
        active.write_text(json.dumps({"name": "shorter"}))
        assert ask(client, GOAL).json()["bindings"] == [{"L": 0.25, "H": 0.95}]
        assert ask(client, GOAL).json()["bindings"] == [{"L": 0.25, "H": 0.95}]
    finally:
        active.write_text(json.dumps({"name": "bundled"}))
    assert ask(client, GOAL).json()["bindings"] == [{"L": low, "H": high}]


def test_the_active_models_ranges_after_perceiving_with_another_model(client: httpx.Client, server: Server) -> None:
    # Perceiving a stored scene again with a model that is not the active one states that model's ranges
    # (server/capture.py choose): the next goal has the active model's again, whichever is active.
    save_model(server, "tallest", [0.25, 1.65])
    with open(ROOT / "scenes" / "living-room.pcd", "rb") as cloud:
        created = client.post("/scenes", files={"file": ("living-room.pcd", cloud)})
    assert created.status_code == 201, created.text
    identifier = created.json()["id"]
    low, high = bundled_sizes()["officeChair"]["height"]
    assert ask(client, GOAL).json()["bindings"] == [{"L": low, "H": high}]
    again = client.post(f"/scenes/{identifier}/perceive", json={"model": "tallest"})
    assert again.status_code == 201, again.text
    assert ask(client, GOAL).json()["bindings"] == [{"L": low, "H": high}]
    try:
        assert client.put("/models/active", json={"name": "tallest"}).status_code == 200
        assert ask(client, GOAL).json()["bindings"] == [{"L": 0.25, "H": 1.65}]
        assert client.post(f"/scenes/{identifier}/perceive", json={"model": "bundled"}).status_code == 201
        assert ask(client, GOAL).json()["bindings"] == [{"L": 0.25, "H": 1.65}]
    finally:
        assert client.put("/models/active", json={"name": "bundled"}).status_code == 200
    assert ask(client, GOAL).json()["bindings"] == [{"L": low, "H": high}]


def qsn3d(*args: str, stdin: str | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "qsn3d.server.cli", *args], input=stdin, capture_output=True,
                          text=True, timeout=120, cwd=ROOT)


def test_qsn3d_ask_query_from_the_shell(tmp_path: Path) -> None:
    low, high = bundled_sizes()["officeChair"]["height"]
    answered = qsn3d("ask", "--query", GOAL, "--data", str(tmp_path))
    assert answered.returncode == 0, answered.stderr
    assert answered.stdout == f"L = {low}, H = {high}\n"
    as_json = qsn3d("ask", "--query", GOAL, "--format", "json", "--data", str(tmp_path))
    assert json.loads(as_json.stdout) == {"bindings": [{"L": low, "H": high}], "truncated": False}
    assert qsn3d("ask", "--query", "seat_category(sofa)", "--data", str(tmp_path)).stdout == "false.\n"
    refused = qsn3d("ask", "--query", "assertz(seat_category(sofa))", "--data", str(tmp_path))
    assert refused.returncode == 2 and refused.stdout == ""
    assert len(refused.stderr.splitlines()) == 1 and "assertz/1 is not allowed" in refused.stderr
    both = qsn3d("ask", "where is the stool?", "--query", GOAL, "--data", str(tmp_path))
    assert both.returncode == 2 and "one of them" in both.stderr


def test_the_repl_knows_the_models_ranges(tmp_path: Path) -> None:
    low, high = bundled_sizes()["officeChair"]["height"]
    result = qsn3d("repl", "--data", str(tmp_path), stdin=f"{GOAL}.\nseat_category(stool).\n"
                                                          "plausibility_param(seat_max_top, V).\n")
    assert result.returncode == 0, result.stderr
    assert f"?- {GOAL}.\nL = {low},\nH = {high}.\n" in result.stdout
    assert "?- seat_category(stool).\ntrue.\n" in result.stdout
    assert "V = 1.5." in result.stdout
