"""The annotations of the real captures (tests/fixtures/real) and `qsn3d evaluate-real` (server/real_evaluation.py).

The schema and scoring tests need no reference data; the last tests describe the real captures in
../shared/reference/real and hold the figures to a floor set from the measurement of 2026-12-18.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest
from qsn3d.server import real_evaluation as ev

from tests.support import SHARED_REFERENCE, needs_reference

FIXTURES = Path(__file__).resolve().parent / "fixtures" / "real"
REAL = SHARED_REFERENCE / "real"
TARGET = [
    "pcl_office1_kinect_officechair_desk_bin.pcd", "pcl_kinect_officechair_drawers_bottles_floor.pcd",
    "doilab_rgbd_chair_table_bin_backpack_optical.pcd", "tum_officechairs_desk_depth.png",
    "nyu_diningroom_f1_depth.pgm", "nyu_diningroom_f3_depth.pgm", "nyu_diningroom_f5_depth.pgm",
    "esanet_kinect2_sofa_coffeetable_depth.png", "sunrgbd_000017_bedroom.ply",
]


# --- the annotation files ------------------------------------------------------------------------------------


def _annotation(name: str) -> dict[str, Any]:
    return json.loads((FIXTURES / f"{name}.json").read_text(encoding="utf-8"))


def test_every_target_capture_is_annotated_and_nothing_else() -> None:
    assert sorted(path.name for path in FIXTURES.glob("*.json")) == sorted(f"{name}.json" for name in TARGET)
    assert [doc["capture"] for doc in ev.load_annotations(FIXTURES)] == sorted(TARGET)


@pytest.mark.parametrize("name", TARGET)
def test_annotation_is_well_formed(name: str) -> None:
    doc = ev.check_annotation(_annotation(name), name)
    assert doc["capture"] == name
    counted = [piece for piece in doc["furniture"] if ev.counted(piece)]
    assert counted, "every target capture holds furniture to be found"
    for item in doc["furniture"] + doc["not_furniture"]:
        for located in [item, *item.get("parts", [])]:
            point = located["point"]
            assert all(math.isfinite(v) for v in point)
            # In front of the camera: z forward in the optical frame; SUN RGB-D's upright frame has y forward.
            forward = point[1] if name.endswith(".ply") else point[2]
            assert 0.3 < forward < 10, (item["id"], point)
            low, high = located["range_gate"]
            # The median of the points in the gate (coordinate-wise: near the gate, not exactly in it).
            assert low - 0.3 <= math.dist(point, (0, 0, 0)) <= high + 0.3, (item["id"], "the point is in its gate")
            assert located["points"] >= 20, (item["id"], "a position backed by points of the capture")
    for piece in doc["furniture"]:
        assert piece["category"] in ev.CATEGORY_KEYS and piece["what"].strip() and piece["name"].strip()
        assert piece["confidence"] in ("high", "medium", "low")


def test_annotations_total_and_small_things_are_not_furniture() -> None:
    docs = ev.load_annotations(FIXTURES)
    counted = [piece for doc in docs for piece in doc["furniture"] if ev.counted(piece)]
    assert len(counted) == 35
    assert {piece["category"] for piece in counted} >= {"chair", "armchair", "sofa", "table", "desk", "cabinet", "bed",
                                                         "bin"}
    things = " ".join(thing["what"] for doc in docs for thing in doc["not_furniture"])
    for word in ("bottles", "backpack", "person", "box", "bag"):
        assert word in things


@pytest.mark.parametrize("doc, message", [
    ({"capture": "x"}, "'frame'"),
    ({**dict.fromkeys(("capture", "frame", "method", "judged", "confidence"), "x"), "furniture": [
        {"id": "f0", "what": "chair", "name": "chair", "category": "throne", "half_visible": True, "point": [0, 0, 1],
         "box": [0, 0, 1, 1]}]}, "'category'"),
    ({**dict.fromkeys(("capture", "frame", "method", "judged", "confidence"), "x"), "furniture": [
        {"id": "f0", "what": "chair", "name": "chair", "category": "chair", "half_visible": True,
         "point": [0, float("nan"), 1], "box": [0, 0, 1, 1]}]}, "'point'"),
    ({**dict.fromkeys(("capture", "frame", "method", "judged", "confidence"), "x"), "furniture": [
        {"id": "f0", "what": "chair", "name": "chair", "category": "chair", "half_visible": "yes", "point": [0, 0, 1],
         "box": [0, 0, 1, 1]}]}, "'half_visible'"),
    ({**dict.fromkeys(("capture", "frame", "method", "judged", "confidence"), "x"), "furniture": [
        {"id": "f0", "what": "chair", "name": "chair", "category": "chair", "half_visible": True, "point": [0, 0, 1],
         "box": [0, 0, 1, 1]}], "not_furniture": [{"id": "f0", "what": "bag", "point": [0, 0, 1],
                                                    "box": [0, 0, 1, 1]}]}, "unique"),
])
def test_malformed_annotations_are_refused(doc: dict[str, Any], message: str) -> None:
    with pytest.raises(ev.AnnotationError, match=message):
        ev.check_annotation(doc)


# --- scoring on hand-made inputs ---------------------------------------------------------------------------------


def _piece(pid: str, x: float, z: float, *, half: bool = True, fixed: bool = False,
           parts: list[tuple[float, float]] | None = None) -> dict[str, Any]:
    return {"id": pid, "what": pid, "name": "chair", "category": "chair", "half_visible": half, "fixed": fixed,
            "floor": [x, 0.9, z], "floor_parts": [[px, 0.9, pz] for px, pz in parts or []]}


def _obj(oid: str, x: float, z: float, size: tuple[float, float, float] = (0.5, 0.9, 0.5),
         category: str = "officeChair", y: float = 0.8) -> dict[str, Any]:
    return {"id": oid, "category": category, "centre": [x, y, z], "size": list(size)}


def test_a_piece_is_found_within_half_a_metre_on_the_floor_plane() -> None:
    inside = ev.score([_piece("a", 0.0, 2.0)], [], [_obj("o", 0.3, 2.39, y=-3.0)])  # 0.49 m; height ignored
    assert (inside["found"], inside["false_reports"]) == (1, 0)
    outside = ev.score([_piece("a", 0.0, 2.0)], [], [_obj("o", 0.3, 2.41)])  # 0.51 m
    assert (outside["found"], outside["false_reports"]) == (0, 1)


def test_matching_is_one_to_one_and_as_large_as_possible() -> None:
    # Two reports on one chair: it is found once; the second report stands by furniture, so it is not false.
    twice = ev.score([_piece("a", 0.0, 2.0)], [], [_obj("o1", 0.1, 2.0), _obj("o2", -0.1, 2.1)])
    assert (twice["furniture"], twice["found"], twice["false_reports"]) == (1, 1, 0)
    # One report between two chairs finds one of them, not both.
    between = ev.score([_piece("a", 0.0, 2.0), _piece("b", 0.6, 2.0)], [], [_obj("o", 0.3, 2.0)])
    assert between["found"] == 1
    # Piece a is near reports 1 and 2, piece b only near report 1: a maximum matching finds both (a greedy
    # nearest-first one would give report 1 to a, its nearest, and leave b unfound).
    pairs = ev.match([_piece("a", 0.0, 2.0), _piece("b", 0.45, 2.0)], [[0.05, 0, 2.0], [-0.4, 0, 2.0]])
    assert pairs == {0: 1, 1: 0}


def test_pieces_not_half_visible_or_built_in_are_not_asked_for_but_are_not_empty_floor() -> None:
    pieces = [_piece("a", 0.0, 2.0), _piece("hidden", 2.0, 3.0, half=False), _piece("wardrobe", -2.0, 3.0, fixed=True)]
    result = ev.score(pieces, [], [_obj("o1", 2.1, 3.0), _obj("o2", -2.0, 3.2)])
    assert (result["furniture"], result["found"], result["false_reports"]) == (1, 0, 0)


def test_reports_at_small_things_or_nowhere_are_false() -> None:
    things = [{"id": "n0", "what": "backpack", "floor": [1.0, 1.0, 2.0]}]
    result = ev.score([_piece("a", 0.0, 2.0)], things, [_obj("o1", 1.0, 2.1), _obj("o2", 3.0, 5.0)])
    assert (result["found"], result["false_reports"]) == (0, 2)
    assert [o["near_not_furniture"] for o in result["objects"]] == ["backpack", None]


def test_a_big_piece_is_matched_at_any_of_its_parts() -> None:
    sofa = _piece("sofa", 0.0, 2.0, parts=[(-1.2, 2.5), (0.8, 3.0)])
    result = ev.score([sofa], [], [_obj("o1", -1.1, 2.8)])
    assert (result["found"], result["false_reports"]) == (1, 0)
    # Beyond the part's end of the segment from the piece's point (0, 2) to it: measured to the part itself.
    assert result["pieces"][0]["distance"] == pytest.approx(math.hypot(0.1, 0.3), abs=1e-3)


def test_a_report_between_a_piece_and_its_part_stands_on_it() -> None:
    # A bed annotated at its foot (0, 2) with its head as a part (0, 4): a report in the middle, 1 m from both,
    # is on the bed; one 0.6 m to the side of the middle is not; one beyond the head is measured to the head.
    bed = _piece("bed", 0.0, 2.0, parts=[(0.0, 4.0)])
    middle = ev.score([bed], [], [_obj("o1", 0.3, 3.0)])
    assert (middle["found"], middle["false_reports"]) == (1, 0)
    assert middle["pieces"][0]["distance"] == pytest.approx(0.3, abs=1e-9)
    beside = ev.score([bed], [], [_obj("o1", 0.6, 3.0)])
    assert (beside["found"], beside["false_reports"]) == (0, 1)
    beyond = ev.score([bed], [], [_obj("o1", 0.0, 4.45)])
    assert beyond["found"] == 1 and beyond["pieces"][0]["distance"] == pytest.approx(0.45, abs=1e-9)
    # A corner sofa's wings are joined to its point, not to each other: the floor inside the corner is not sofa.
    corner = _piece("sofa", 0.0, 3.0, parts=[(2.0, 3.0), (0.0, 1.0)])
    inside = ev.score([corner], [], [_obj("o1", 1.0, 2.0)])
    assert (inside["found"], inside["false_reports"]) == (0, 1)


@pytest.mark.parametrize("category, key", [
    ("officeChair", "chair"), ("armChair", "armchair"), ("wooden-chair", "chair"), ("stool", "stool"),
    ("rubbishBin", "bin"), ("white-table", "table"), ("coffeeTable", "table"), ("chestOfDrawers", "cabinet"),
    ("nightstand", "cabinet"), ("cornerSofa", "sofa"), ("bed", "bed"), ("ladderBack", "chair"), ("plant", None),
])
def test_category_keys(category: str, key: str | None) -> None:
    assert ev.category_key(category, {"ladderBack": "chair"}) == key


def test_found_pieces_are_named_sensibly_or_not() -> None:
    desk = {**_piece("d", 0.0, 2.0), "category": "desk"}
    chair = _piece("c", 2.0, 2.0)
    result = ev.score([desk, chair], [], [_obj("o1", 0.0, 2.1, category="white-table"),
                                          _obj("o2", 2.0, 2.1, category="armChair")])
    assert (result["found"], result["named"]) == (2, 1)
    assert [p["named"] for p in result["pieces"]] == [True, False]  # a desk is a table; a chair is no armchair


@pytest.mark.parametrize("category, size, impossible", [
    ("officeChair", (0.6, 1.2, 0.6), False),
    ("officeChair", (0.6, 1.6, 0.6), True),  # a chair taller than 1.5 m
    ("stool", (1.4, 0.6, 0.4), True),  # a stool longer than 1.3 m
    ("armChair", (0.9, 1.0, 1.35), True),
    ("white-table", (1.6, 0.75, 0.9), False),  # a table may be long ...
    ("white-table", (1.6, 2.3, 0.9), True),  # ... but nothing is taller than 2.2 m
    ("rubbishBin", (0.03, 0.8, 0.4), True),  # a thin slab
    ("rubbishBin", (0.03, 0.3, 0.4), False),  # thin but low
    ("ladderBack", (0.5, 1.6, 0.5), True),  # a chair by the knowledge base's hierarchy
    ("sofa", (2.2, 0.9, 0.9), False),
])
def test_impossible_sizes(category: str, size: tuple[float, float, float], impossible: bool) -> None:
    reason = ev.impossible_size(_obj("o", 0, 2, size, category), parents={"ladderBack": "chair"})
    assert (reason is not None) is impossible, reason


def test_a_missing_reference_directory_is_one_line_and_status_2(tmp_path: Path,
                                                              capsys: pytest.CaptureFixture[str]) -> None:
    from qsn3d.server.cli import main

    assert main(["evaluate-real", "--reference", str(tmp_path / "none")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no reference directory" in err
    assert main(["evaluate-real", "--reference", str(tmp_path), "--fixtures", str(tmp_path / "none")]) == 2
    assert "no annotation directory" in capsys.readouterr().err
    assert main(["evaluate-real", "--reference", str(tmp_path), "--capture", "nowhere.pcd"]) == 2
    assert "nowhere.pcd: not an annotated capture" in capsys.readouterr().err


# --- the real captures ---------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def measured() -> dict[str, Any]:
    return ev.evaluate(FIXTURES, REAL)


@needs_reference(REAL)
def test_real_captures_do_not_get_worse(measured: dict[str, Any]) -> None:
    # Measured on 2026-12-18 with the bundled model, `qsn3d evaluate-real` (per capture: found/n, named, false,
    # impossible):
    # - at cdf9205, before the plausible sizes of issue 17 parts 1-2: found 15 of 35 (43 %), named sensibly 4,
    #   false reports 4, impossible 5 (doilab 2/3 0 0 1, esanet 0/2 0 2 2, nyu f1 3/7 1 0 0, nyu f3 4/6 1 1 0,
    #   nyu f5 1/5 0 0 1, pcl_kinect 1/2 1 1 1, pcl_office1 3/3 0 0 0, sunrgbd 0/3 0 0 0, tum 1/4 1 0 0);
    # - at 90bbebd, with them (implausible clusters set aside, some of which stood on real furniture): found 10
    #   of 35 (29 %), named sensibly 4, false reports 0, impossible 0 (doilab 1/3, esanet 0/2, nyu f1 3/7,
    #   nyu f3 3/6, nyu f5 0/5, pcl_kinect 1/2, pcl_office1 1/3, sunrgbd 0/3, tum 1/4);
    # - at b81a5b7, with clusters no furniture can be cut at walls (clusters.split_oversized): found 13 of 35
    #   (37 %), named sensibly 5, false reports 1, impossible 0 (doilab 1/3, esanet 0/2, nyu f1 3/7, nyu f3 4/6
    #   with 1 false, nyu f5 0/5, pcl_kinect 1/2, pcl_office1 1/3, sunrgbd 0/3, tum 3/4); segmented 25 of 35;
    # - at b2593ba, with floor debris dropped and clusters cut at weak links (clusters.floor_debris,
    #   split_weak_links): found 15 of 35 (43 %), named sensibly 5, false reports 1, impossible 0 (doilab 2/3,
    #   esanet 1/2, nyu f1 3/7, nyu f3 4/6 with 1 false, nyu f5 0/5, pcl_kinect 1/2, pcl_office1 1/3, sunrgbd
    #   0/3, tum 3/4); segmented 31 of 35 (a cluster of its own, reported or set aside, within 0.5 m);
    # - at b9b88c3, with the candidates weighed over what the size allows (kb/plausibility.pl): found 17 of 35
    #   (49 %), named sensibly 6, false reports 2, impossible 0 (nyu f1 5/7, esanet 1/2 with 1 false; the
    #   rest as above); segmented 31.
    # - at 5d3400e, with the bundled model's fallback stage (the 15-class candidate A of models/README.md) for
    #   the clusters no first-stage category's size fits, and the rule of seats: found 23 of 35 (66 %), named
    #   sensibly 7, false reports 3, impossible 0 (doilab 3/3, nyu f3 5/6 with 1 false, nyu f5 3/5,
    #   pcl_office1 2/3, pcl_kinect 1/2 with 1 false: a "bed" 1.68 x 0.36 x 0.76 m 3.6 m away; the rest as
    #   above); segmented 31.
    # - with a big piece's distance measured to the segments joining its point to its parts (a report between
    #   a bed's foot and head stands on the bed): the same figures.
    # - then with background clusters asked again when the fallback names a category the first stage does
    #   not know (kb/plausibility.pl, cascade_choice/6): found 26 of 35 (74 %), named sensibly 10, false
    #   reports 3, impossible 0 (esanet 2/2: the corner sofa; nyu f1 6/7: the table as a "bed"; sunrgbd 1/3:
    #   the bed; the rest as above); segmented 31.
    # The floor is a little below the last: improvements pass, a regression fails. Raise it as they improve.
    total = measured["total"]
    assert total["captures"] == len(TARGET) and total["furniture"] == 35
    assert total["found"] >= 25, total
    assert total["named"] >= 9, total
    assert total["segmented"] >= 29, total
    # The target is at most 2 across the nine frames; the fallback stage's six more pieces found cost
    # one more (pcl_kinect's "bed" above): 3 is allowed until that one goes, no more.
    assert total["false_reports"] <= 3, total
    assert total["impossible"] == 0, total  # the target: none
    for capture in measured["captures"]:
        assert {o["id"] for o in capture["objects"]} >= {p["reported"] for p in capture["pieces"] if p["found"]}


@needs_reference(REAL)
def test_evaluate_real_json_on_one_capture(capsys: pytest.CaptureFixture[str]) -> None:
    from qsn3d.server.cli import main

    name = "pcl_office1_kinect_officechair_desk_bin.pcd"
    assert main(["evaluate-real", "--reference", str(REAL), "--capture", name, "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert [c["capture"] for c in report["captures"]] == [name]
    assert report["total"]["furniture"] == 3
    assert set(report["total"]) == {"captures", "furniture", "found", "found_share", "named", "false_reports",
                                    "impossible", "segmented"}
