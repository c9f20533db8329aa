"""``qsn3d facts``: output that swipl can consult, parameters, and bad input (status 2, one line)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SCENE03 = {
    "id": "scene03",
    "objects": [
        {"id": "object_0z", "category": "stool", "centre": [0.05, 0.6, 1.8], "size": [0.36, 0.46, 0.36],
         "facing": None},
        {"id": "object_1z", "category": "officeChair", "centre": [-0.9, 0.4, 3.1], "size": [0.6, 1.0, 0.6],
         "facing": [0.7, 0.0, -0.7]},
    ],
}
# Table 6 of the paper, scene 3, verbatim.
PUBLISHED_SCENE03 = """is_categorized(object_0z, stool). location_wrt_observer(object_0z, centre).
distance_wrt_observer(object_0z, foreground). close_object(object_0z, object_1z).
is_oriented(no, object_0z, none). is_categorized(object_1z, officeChair).
is_categorized(officeChair, chair). location_wrt_observer(object_1z, left).
distance_wrt_observer(object_1z, background). close_object(object_1z, object_0z).
is_oriented(yes, object_1z, front_right). location_wrt_close_object(object_1z, object_0z, centre)."""


def qsn3d(*args: str, stdin: str | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "qsn3d.server.cli", *args], capture_output=True, text=True,
                          cwd=ROOT, input=stdin, timeout=120)


def write(tmp_path: Path, data: object, name: str = "scene.json") -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else json.dumps(data))
    return path


def test_prolog_output_is_the_published_scene_3(tmp_path: Path) -> None:
    out = qsn3d("facts", str(write(tmp_path, SCENE03)))
    assert out.returncode == 0, out.stderr
    clauses = [line for line in out.stdout.splitlines()
               if line and not line.startswith(("%", ":-", " "))]
    expected = [c.strip() + "." for c in PUBLISHED_SCENE03.replace("\n", " ").split(".") if c.strip()]
    assert clauses == expected


def test_prolog_output_consults_in_swipl(tmp_path: Path) -> None:
    scene = json.loads(json.dumps(SCENE03))
    scene["objects"][1]["category"] = "white-table"
    out = qsn3d("facts", str(write(tmp_path, scene)))
    assert out.returncode == 0, out.stderr
    facts = tmp_path / "facts.pl"
    facts.write_text(out.stdout)
    swipl = (ROOT / ".local" / "swipl-path").read_text().strip()
    check = subprocess.run(
        [swipl, "-q", "-g", "consult(user:'facts.pl')", "-g", "is_categorized(object_1z, C), writeq(C), nl",
         "-t", "halt"], capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert check.returncode == 0, check.stderr
    assert check.stdout.strip() == "'white-table'"
    assert "Warning" not in check.stderr and "ERROR" not in check.stderr


def test_json_output(tmp_path: Path) -> None:
    out = qsn3d("facts", str(write(tmp_path, SCENE03)), "--format", "json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["id"] == "scene03"
    assert ["is_oriented", "yes", "object_1z", "front_right"] in data["terms"]
    assert len(data["facts"]) == len(data["terms"]) == 12


def test_set_distance_threshold_moves_the_boundary(tmp_path: Path) -> None:
    out = qsn3d("facts", str(write(tmp_path, SCENE03)), "--set", "distance_threshold=3.5")
    assert "distance_wrt_observer(object_1z, foreground)." in out.stdout
    out = qsn3d("facts", str(write(tmp_path, SCENE03)), "--set", "distance_threshold=1.0")
    assert "distance_wrt_observer(object_0z, background)." in out.stdout


def test_set_location_granularity(tmp_path: Path) -> None:
    out = qsn3d("facts", str(write(tmp_path, SCENE03)), "--set", "location_angles=60,85,95,120",
                "--set", "location_labels=far_left,left,centre,right,far_right")
    assert out.returncode == 0, out.stderr
    assert "location_wrt_observer(object_1z, left)." in out.stdout
    assert "location_wrt_observer(object_0z, centre)." in out.stdout


def test_set_close_distance(tmp_path: Path) -> None:
    out = qsn3d("facts", str(write(tmp_path, SCENE03)), "--set", "close_distance=1.0")
    assert out.returncode == 0
    clauses = [line for line in out.stdout.splitlines() if not line.startswith(("%", ":-", " "))]
    assert clauses and not any("close_object" in line for line in clauses)


BAD_SCENES = {
    "empty file": ("", "empty file"),
    "invalid json": ("{\"objects\": [", "invalid JSON"),
    "not an object": ("[1, 2]", "must be a JSON object"),
    "no objects": ("{}", "no 'objects'"),
    "missing centre": ({"objects": [{"id": "a", "category": "stool", "size": [1, 1, 1]}]}, "no 'centre'"),
    "non-numeric": ({"objects": [{"id": "a", "category": "stool", "centre": [0, "x", 1], "size": [1, 1, 1]}]},
                    "numbers"),
    "wrong length": ({"objects": [{"id": "a", "category": "stool", "centre": [0, 1], "size": [1, 1, 1]}]},
                     "3 numbers"),
    "nan": ('{"objects": [{"id": "a", "category": "stool", "centre": [NaN, 0, 1], "size": [1, 1, 1]}]}',
            "finite"),
    "zero facing": ({"objects": [{"id": "a", "category": "stool", "centre": [0, 0, 1], "size": [1, 1, 1],
                                  "facing": [0, 0, 0]}]}, "non-zero"),
    "duplicate ids": ({"objects": [{"id": "a", "category": "stool", "centre": [0, 0, 1], "size": [1, 1, 1]},
                                   {"id": "a", "category": "stool", "centre": [1, 0, 1], "size": [1, 1, 1]}]},
                      "duplicate object id"),
    "unknown scene parameter": ({"objects": [], "params": {"colour": 1}}, "unknown parameter"),
}


@pytest.mark.parametrize("case", sorted(BAD_SCENES))
def test_bad_scene_is_one_line_and_status_2(tmp_path: Path, case: str) -> None:
    content, message = BAD_SCENES[case]
    out = qsn3d("facts", str(write(tmp_path, content)))
    assert out.returncode == 2
    assert out.stdout == ""
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert message in lines[0]
    assert "Traceback" not in out.stderr


@pytest.mark.parametrize(
    "args, message",
    [
        (["facts", "/no/such/scene.json"], "no such file"),
        (["facts", "{scene}", "--set", "colour=red"], "unknown parameter"),
        (["facts", "{scene}", "--set", "distance_threshold=near"], "needs a number"),
        (["facts", "{scene}", "--set", "distance_threshold"], "NAME=VALUE"),
        (["facts", "{scene}", "--set", "location_angles=80"], "invalid parameters"),
        (["facts", "{scene}", "--set", "location_angles=100,80"], "increasing"),
        (["facts", "{scene}", "--format", "xml"], "invalid choice"),
        (["facts", "/"], "is a directory"),
    ],
)
def test_bad_arguments_are_one_line_and_status_2(tmp_path: Path, args: list[str], message: str) -> None:
    scene = str(write(tmp_path, SCENE03))
    out = qsn3d(*[a.replace("{scene}", scene) for a in args])
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert message in lines[0]


def test_demo_scene_is_valid_and_has_facts() -> None:
    out = qsn3d("facts", str(ROOT / "scenes" / "living-room.json"))
    assert out.returncode == 0, out.stderr
    assert "is_oriented(yes, armchair, front)." in out.stdout
