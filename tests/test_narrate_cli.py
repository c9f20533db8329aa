"""``qsn3d narrate`` and ``qsn3d parse`` (server/narrate_cli.py)."""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest
from qsn3d.server.cli import main

ROOT = Path(__file__).resolve().parent.parent
LIVING_ROOM = ROOT / "scenes" / "living-room.json"
HOME = json.loads((ROOT / "tests" / "fixtures" / "published" / "published-home-scenes.json").read_text())
OFFICE = json.loads((ROOT / "tests" / "fixtures" / "published" / "published-office-facts.json").read_text())


def published(scenes: dict, number: int) -> dict:
    return next(s for s in scenes["scenes"] if s["scene"] == number)


def fact_file(tmp_path: Path, scene: dict) -> Path:
    """The published facts of a scene as a Prolog file, verbatim (white-table unquoted)."""
    path = tmp_path / f"scene{scene['scene']}.pl"
    path.write_text("\n".join(scene["facts"]) + "\n")
    return path


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_narrate_a_scene_json(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err = run(capsys, "narrate", str(LIVING_ROOM))
    assert status == 0 and err == ""
    lines = out.splitlines()
    assert [line[:3] for line in lines] == ["A: ", "B: "]
    assert lines[0][3:] == published(HOME, 1)["narrative_A"]


def test_narrate_json_format(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = run(capsys, "narrate", str(LIVING_ROOM), "--format", "json", "--style", "extended")
    assert status == 0
    data = json.loads(out)
    assert data["style"] == "extended"
    assert data["narratives"]["A"]["start"] == "armchair"
    assert data["narratives"]["B"]["saliency"] == "proximity"


@pytest.mark.parametrize("number", [1, 2, 3, 4, 5, 6])
def test_narrate_published_fact_files(capsys: pytest.CaptureFixture[str], tmp_path: Path, number: int) -> None:
    scene = published(HOME, number)
    path = fact_file(tmp_path, scene)
    ids = {fact.split("(")[1].split(",")[0] for fact in scene["facts"] if fact.startswith("location_wrt_observer")}
    status, out, err = run(capsys, "narrate", str(path), "--saliency", "proximity", "--format", "json")
    assert status == 0, err
    told = json.loads(out)["narratives"]["B"]
    assert told["start"] in ids
    assert told["text"] == scene["narrative_B"]  # every published B agrees with its facts


def test_narrate_with_start_for_a_fact_file(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = fact_file(tmp_path, published(HOME, 3))
    status, out, _ = run(capsys, "narrate", str(path), "--saliency", "size", "--start", "object_1z")
    assert status == 0
    assert out.strip() == published(HOME, 3)["narrative_A"]
    status, out, _ = run(capsys, "narrate", str(path), "--start", "object_1z", "--start", "object_0z")
    assert out.splitlines() == [f"A: {published(HOME, 3)['narrative_A']}", f"B: {published(HOME, 3)['narrative_B']}"]


def test_narrate_office_facts_with_unquoted_white_table(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = fact_file(tmp_path, published(OFFICE, 7))
    assert "white-table)" in path.read_text()
    status, out, _ = run(capsys, "narrate", str(path), "--saliency", "size", "--start", "object_0b")
    assert status == 0
    assert out.strip() == ("In the foreground, there is a white-table on the left. "
                           "There is a wooden-chair in the centre (oriented to the back).")


def starting_object(scene: dict, key: str) -> str:
    """The object the published salient_A/B ("a white-chair") names: the one of that category."""
    category = scene[key].split(" ", 1)[1]
    [obj] = [f.split("(")[1].split(",")[0] for f in scene["facts"]
             if f.startswith("is_categorized(object") and f.split(",")[1].strip(" ).") == category]
    return obj


@pytest.mark.parametrize("number", [7, 8, 9, 10, 11, 12])
@pytest.mark.parametrize(("saliency", "key"), [("size", "salient_A"), ("proximity", "salient_B")])
def test_narrate_office_fact_files_as_published(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, number: int, saliency: str, key: str
) -> None:
    """The office scenes from their facts and published starting objects, as the issue 11 check runs
    them: no "two chairs" (the facts state no parent), a salient oriented object lists all its
    close objects, and the narrative parses back."""
    scene = published(OFFICE, number)
    start = starting_object(scene, key)
    status, out, err = run(capsys, "narrate", str(fact_file(tmp_path, scene)), "--saliency", saliency,
                           "--start", start, "--style", "paper")
    assert status == 0, err
    text = out.strip()
    assert "there are" not in text.lower()
    listed = [f for f in scene["facts"] if f.startswith(f"location_wrt_close_object({start},")]
    oriented = f"is_oriented(yes, {start}," in "\n".join(scene["facts"])
    if oriented and listed:
        has = next(s for s in text.split(". ") if s.startswith("The "))
        assert has.count(" a ") == len(listed), text
    status, _, err = run(capsys, "parse", text)
    assert status == 0, err


def test_narrate_a_fact_file_without_start_needs_it_for_size(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    status, out, err = run(capsys, "narrate", str(fact_file(tmp_path, published(OFFICE, 10))))
    assert status == 2 and out == ""
    assert "no sizes" in err and "--start" in err


def test_narrate_reads_stdin(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("sys.stdin", io.StringIO(LIVING_ROOM.read_text()))
    status, out, _ = run(capsys, "narrate", "-", "--saliency", "size")
    assert status == 0 and out.startswith("In the background there are two chairs.")


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["narrate", "/no/such/scene.json"], "no such file"),
        (["narrate", "{dir}"], "is a directory"),
        (["narrate", "{bad_json}"], "invalid JSON"),
        (["narrate", "{not_a_scene}"], "no 'objects'"),
        (["narrate", "{bad_facts}"], "line 2: syntax error"),
        (["narrate", "{unknown_fact}"], "colour/2 is not a QSn3D fact"),
        (["narrate", "{empty}"], "empty input"),
        (["narrate", str(LIVING_ROOM), "--start", "sofa"], "no object sofa"),
        (["narrate", str(LIVING_ROOM), "--saliency", "size", "--start", "bin", "--start", "stool"],
         "2 starting objects for 1 narrative"),
        (["narrate", "{facts}", "--set", "close_distance=1"], "--set applies to a scene JSON"),
        (["narrate", "{unknown_category}"], "hammock"),
        (["parse", "In the background, there is a blue sofa."], 'character 30 (word 8, "blue")'),
        (["parse", "In the foreground, there is a stool in the centre"], "ends in the middle of sentence 1"),
        (["parse", ""], "empty"),
    ],
)
def test_bad_input_is_one_line_and_status_2(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, argv: list[str], message: str
) -> None:
    files = {
        "dir": tmp_path,
        "bad_json": tmp_path / "bad.json",
        "not_a_scene": tmp_path / "not_a_scene.json",
        "bad_facts": tmp_path / "bad.pl",
        "unknown_fact": tmp_path / "unknown.pl",
        "empty": tmp_path / "empty.pl",
        "facts": fact_file(tmp_path, published(HOME, 4)),
        "unknown_category": tmp_path / "hammock.pl",
    }
    files["bad_json"].write_text('{"objects": [')
    files["not_a_scene"].write_text('{"scenes": []}')
    files["bad_facts"].write_text("is_categorized(o, stool).\nlocation_wrt_observer(o left).\n")
    files["unknown_fact"].write_text("colour(o, blue).\n")
    files["empty"].write_text("\n")
    files["unknown_category"].write_text("is_categorized(o, hammock).\ndistance_wrt_observer(o, background).\n")
    status, out, err = run(capsys, *[arg.format(**files) for arg in argv])
    assert status == 2 and out == ""
    assert message in err
    assert len(err.strip().splitlines()) == 1
    assert err.startswith("qsn3d: error: ")


def test_bad_option_is_argparses_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["narrate", str(LIVING_ROOM), "--saliency", "colour"])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert "invalid choice" in err and len(err.strip().splitlines()) == 1


def test_parse_prints_the_papers_predicates(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = run(capsys, "parse", published(HOME, 5)["narrative_A"])
    assert status == 0
    clauses = [line for line in out.splitlines() if line and not line.startswith(("%", ":-", " "))]
    assert clauses == [
        "is_categorized(object_0, armChair).",
        "is_categorized(armChair, chair).",
        "location_wrt_observer(object_0, centre).",
        "distance_wrt_observer(object_0, background).",
        "close_object(object_0, object_1).",
        "close_object(object_0, object_2).",
        "is_oriented(yes, object_0, right).",
        "location_wrt_close_object(object_0, object_1, right).",
        "location_wrt_close_object(object_0, object_2, behind).",
        "is_categorized(object_1, rubbishBin).",
        "is_categorized(object_2, stool).",
    ]


def test_parse_json_and_stdin(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("sys.stdin", io.StringIO("In the foreground, there is a stool in the centre.\n"))
    status, out, _ = run(capsys, "parse", "-", "--format", "json")
    assert status == 0
    data = json.loads(out)
    assert data["facts"][0] == "is_categorized(object_0, stool)."
    assert data["terms"][0] == ["is_categorized", "object_0", "stool"]


def test_parse_output_narrates_again(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    text = published(HOME, 1)["narrative_B"]
    status, out, _ = run(capsys, "parse", text)
    assert status == 0
    path = tmp_path / "parsed.pl"
    path.write_text(out)
    status, out, _ = run(capsys, "narrate", str(path), "--saliency", "proximity", "--start", "object_0")
    assert status == 0 and out.strip() == text
