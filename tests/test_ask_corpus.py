"""Questions as people ask them (issue 12), end to end: the corpus of tests/fixtures/questions over
HTTP (``POST /ask`` of a real ``qsn3d serve``), a question it cannot read (422 with suggestions),
``qsn3d ask`` from the shell, and a property: every question the grammar generates parses back."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from qsn3d.kb import prolog, reasoning

from tests.support import Server

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = ROOT / "tests" / "fixtures" / "questions"
SCENES = json.loads((FIXTURES / "scenes.json").read_text())


def corpus() -> list[tuple[str, str, list[str], list[str]]]:
    cases = []
    for line in (FIXTURES / "corpus.txt").read_text().splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        scene, question, must, must_not = (part.strip() for part in line.split("|"))
        cases.append((scene, question, [m.strip() for m in must.split(";") if m.strip()],
                      [m.strip() for m in must_not.split(";") if m.strip()]))
    return cases


CASES = corpus()
STORED = {"t1": "s1", "t2": "s2"}   # a fresh store gives the two scenes these ids


def stored_ids(text: str) -> str:
    for name, identifier in STORED.items():
        text = text.replace(name, identifier)
    return text


def problems(answer: str, must: list[str], must_not: list[str]) -> list[str]:
    found = []
    for wanted in must:
        if wanted.startswith("="):
            ok = answer == wanted[1:]
        elif wanted.startswith("^"):
            ok = answer.startswith(wanted[1:])
        else:
            ok = wanted in answer
        if not ok:
            found.append(f"must: {wanted}")
    found += [f"must not: {unwanted}" for unwanted in must_not if unwanted in answer]
    return found


@pytest.fixture(scope="module")
def client(tmp_path_factory: pytest.TempPathFactory) -> Iterator[httpx.Client]:
    server = Server(tmp_path_factory.mktemp("ask") / "data")
    try:
        with httpx.Client(base_url=server.url, timeout=30) as http:
            for name in ("t1", "t2"):
                response = http.post("/scenes", json=SCENES[name])
                assert response.status_code == 201, response.text
                assert response.json()["id"] == STORED[name]
            yield http
    finally:
        server.stop()


def test_the_corpus_has_at_least_150_questions() -> None:
    assert len(CASES) >= 150


def test_the_corpus_over_http(client: httpx.Client) -> None:
    failures = []
    for scene, question, must, must_not in CASES:
        response = client.post("/ask", json={"question": stored_ids(question), "scene": STORED[scene]})
        if response.status_code != 200:
            failures.append(f"{question!r}: {response.status_code} {response.text}")
            continue
        body = response.json()
        assert set(body) == {"answer", "facts"}
        found = problems(body["answer"], [stored_ids(m) for m in must], must_not)
        if found:
            failures.append(f"{question!r}: {body['answer']!r} {found}")
    assert not failures, "\n".join(failures)


def test_changes_default_to_the_latest_scene_and_the_one_before(client: httpx.Client) -> None:
    response = client.post("/ask", json={"question": "what's gone?"})
    assert response.json()["answer"] == "The rubbish bin is gone (it was in the centre, in the foreground)."
    assert response.json()["facts"] == ["disappeared(bin)."]


def test_a_question_it_cannot_read_is_422_with_suggestions(client: httpx.Client) -> None:
    response = client.post("/ask", json={"question": "wher is the stool", "scene": "s1"})
    assert response.status_code == 422
    body = response.json()
    assert body["suggestions"][0] == "where is the stool?" and 2 <= len(body["suggestions"]) <= 3
    assert 'cannot start with "wher"' in body["detail"] and "Did you mean: where is the stool?" in body["detail"]
    for suggestion in body["suggestions"]:   # each suggestion is a question the grammar reads
        assert client.post("/ask", json={"question": suggestion, "scene": "s1"}).status_code == 200


def test_unknown_scene_id_in_a_question_is_422_without_suggestions(client: httpx.Client) -> None:
    response = client.post("/ask", json={"question": "what changed since s9"})
    assert response.status_code == 422 and "unknown scene id 's9'" in response.json()["detail"]
    assert "suggestions" not in response.json()


def test_qsn3d_ask_from_the_shell(tmp_path: Path) -> None:
    from qsn3d.kb.scene_format import validate_scene
    from qsn3d.server.store import SceneStore

    store = SceneStore.open(tmp_path)
    for name in ("t1", "t2"):
        store.add(validate_scene(SCENES[name]))
    store.close()

    def ask(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([sys.executable, "-m", "qsn3d.server.cli", "ask", *args, "--data", str(tmp_path)],
                              cwd=ROOT, capture_output=True, text=True, timeout=120)

    answered = ask("what's new?")
    assert answered.returncode == 0, answered.stderr
    assert answered.stdout == "A white-chair is new: it is on the right, in the background.\n"
    as_json = ask("where is the lamp", "--scene", "s1", "--format", "json")
    assert json.loads(as_json.stdout) == {"answer": "There is no lamp in this scene.", "facts": []}
    refused = ask("wher is the stool")
    assert refused.returncode == 2 and refused.stdout == ""
    assert len(refused.stderr.splitlines()) == 1 and "Did you mean: where is the stool?" in refused.stderr


def test_generated_questions_parse_back_to_the_same_term() -> None:
    # The grammar run as a generator: the canonical wording of each kind of question, and up to
    # 40 wordings of each, parse back to the question term they were generated from.
    reasoning.ask("where is the stool", SCENES["t1"])   # loads the question modules
    answer = prolog.query_once(
        "findall(_Q-_Ws, ( qsn3d_question_grammar:generated_question(_Q, _Ws),"
        "                  qsn3d_question_grammar:parse_question(_Ws, _R), _R \\== question(_Q) ), _Bad),"
        " aggregate_all(count, qsn3d_question_grammar:generated_question(_, _), Count),"
        " format(string(BadText), '~q', [_Bad])")
    assert answer["Count"] > 500
    assert answer["BadText"] == "[]"


def test_ask_in_the_repl(tmp_path: Path) -> None:
    from qsn3d.kb.scene_format import validate_scene
    from qsn3d.server.store import SceneStore

    store = SceneStore.open(tmp_path)
    for name in ("t1", "t2"):
        store.add(validate_scene(SCENES[name]))
    store.close()
    queries = 'ask("what is gone?").\nuse_scene(s1), ask("where is the stool on the right").\nask("wher is it").\n'
    run = subprocess.run([sys.executable, "-m", "qsn3d.server.cli", "repl", "--data", str(tmp_path)], input=queries,
                         cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "The rubbish bin is gone (it was in the centre, in the foreground).\ntrue." in run.stdout
    assert "The stool on the right is on the right, in the foreground, to the left of the office chair." in run.stdout
    assert 'Not understood: could not understand the question: it cannot start with "wher"' in run.stdout


def test_changes_since_a_time_of_day_use_the_stored_times() -> None:
    evening = 1_700_000_000.0                   # 2023-11-14 22:13:20 UTC
    third = json.loads(json.dumps(SCENES["t2"]))
    third["id"] = "t3"
    third["objects"] = [o for o in third["objects"] if o["id"] != "stool_a"]
    scenes = {"t1": SCENES["t1"], "t2": SCENES["t2"], "t3": third}
    times = {"t1": evening, "t2": evening + 3 * 3600, "t3": evening + 5 * 3600}   # 01:13 and 03:13 the next day
    since_yesterday = reasoning.ask("what changed since yesterday?", third, scenes, times=times)
    assert "white-chair" in since_yesterday["answer"] and "stool on the left" in since_yesterday["answer"]
    since_two = reasoning.ask("what's gone since 2 o'clock", third, scenes, times=times)
    assert since_two["answer"] == "The stool on the left is gone (it was on the left, in the foreground)."
    since_one = reasoning.ask("what has been removed since 1am?", third, scenes, times=times)
    assert "rubbish bin" in since_one["answer"] and "stool" in since_one["answer"]
    with pytest.raises(reasoning.SceneError, match="no times"):
        reasoning.ask("what changed since yesterday", third, scenes)
