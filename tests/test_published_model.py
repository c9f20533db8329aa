"""The paper's twelve published scenes: from a quantitative layout of each, the rules derive its facts.

The paper publishes only the qualitative facts of scenes 1-12 (Tables 2, 6-9); the layouts in
``scenes/published/`` are positions, sizes and facings chosen (with
``scripts/fit_published_scene.py``) so that ``kb/model.pl`` with its default parameters derives
those facts.  Where the published facts are not something the rules can derive from any layout,
the difference is recorded, with its reason, in ``tests/fixtures/published/expected-differences.json``
(EXPECTED_DIFFERENCES here, which the fitting script reads too), and the tests assert that
the derived facts are the published ones minus the recorded ``missing`` plus the recorded
``extra`` facts, exactly.

The layouts are also realistic: objects 1-4.5 m ahead inside the camera's field of view, boxes
of real furniture that do not overlap, the published biggest object (narrative A's
``salient_A``) the biggest by volume, and the published closest (``salient_B``) the nearest to
the observer; and no layout sits on a boundary of the rules (a small move keeps its facts).
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest
from qsn3d.kb.prolog import query_once

from tests.support import needs_reference

TESTS = Path(__file__).resolve().parent
FIXTURES = TESTS / "fixtures" / "published"
SCENES = TESTS.parent / "scenes" / "published"
REFERENCE = TESTS.parent.parent / "shared" / "reference"
NUMBERS = range(1, 13)

PAPER_PREDICATES = [
    "is_categorized",
    "location_wrt_observer",
    "distance_wrt_observer",
    "close_object",
    "is_oriented",
    "location_wrt_close_object",
]

# The recorded differences between published and derived facts ("missing": published, not derived;
# "extra": derived, not published), per scene, each with why; the parameters a scene carries of its
# own; and the category of each published salient object's name.  A data file, so that
# scripts/fit_published_scene.py reads the same.
RECORDED = json.loads((FIXTURES / "expected-differences.json").read_text(encoding="utf-8"))
EXPECTED_DIFFERENCES: dict[int, dict[str, dict[str, str]]] = {
    int(number): kinds for number, kinds in RECORDED["differences"].items()
}
SCENE_PARAMS: dict[int, dict[str, float]] = {int(n): p for n, p in RECORDED["scene_params"].items()}
SALIENT_CATEGORIES: dict[str, str] = RECORDED["salient_categories"]

FACTS_GOAL = (
    "qsn3d_model:scene_json_facts(Scene, [], _Facts),"
    "findall(_S, ( member(_F, _Facts), functor(_F, _N, _), memberchk(_N, Names),"
    " format(string(_S), '~q', [_F]) ), Strings)"
)


def normalise(fact: str) -> str:
    """A fact as ``~q`` writes it: no spaces or full stop, ``white-table`` quoted."""
    text = fact.strip().removesuffix(".").replace(" ", "")
    return re.sub(r"(?<![\w'])([a-z]\w*(?:-[a-z]\w*)+)(?![\w'])", r"'\1'", text)


def load_published() -> dict[int, dict]:
    scenes = {}
    for name in ("published-home-scenes.json", "published-office-facts.json"):
        for scene in json.loads((FIXTURES / name).read_text(encoding="utf-8"))["scenes"]:
            scenes[scene["scene"]] = scene
    return scenes


PUBLISHED = load_published()


def layout(number: int) -> dict:
    return json.loads((SCENES / f"scene{number:02d}.json").read_text(encoding="utf-8"))


def derived(scene: dict) -> list[str]:
    """The paper's facts the rules derive for ``scene``, in their order, normalised."""
    answer = query_once(FACTS_GOAL, Scene=scene, Names=PAPER_PREDICATES)
    assert answer is not None
    return [normalise(s) for s in answer["Strings"]]


def differences(number: int, kind: str) -> set[str]:
    return {normalise(f) for f in EXPECTED_DIFFERENCES.get(number, {}).get(kind, {})}


def published_facts(number: int) -> list[str]:
    return [normalise(f) for f in PUBLISHED[number]["facts"]]


def test_twelve_published_scenes() -> None:
    assert sorted(PUBLISHED) == list(NUMBERS)


@needs_reference(REFERENCE)
@pytest.mark.parametrize("name", ["published-home-scenes.json", "published-office-facts.json"])
def test_fixtures_are_the_reference(name: str) -> None:
    assert json.loads((FIXTURES / name).read_text()) == json.loads((REFERENCE / name).read_text())


@pytest.mark.parametrize("number", sorted(EXPECTED_DIFFERENCES))
def test_recorded_differences_are_real(number: int) -> None:
    published = set(published_facts(number))
    assert differences(number, "missing") <= published
    assert not differences(number, "extra") & published
    for reasons in EXPECTED_DIFFERENCES[number].values():
        assert all(why.strip() for why in reasons.values())


@pytest.mark.parametrize("number", NUMBERS)
def test_rules_derive_the_published_facts(number: int) -> None:
    facts = set(derived(layout(number)))
    expected = (set(published_facts(number)) - differences(number, "missing")) | differences(number, "extra")
    assert facts - expected == set(), "derived but not published"
    assert expected - facts == set(), "published but not derived"


@pytest.mark.parametrize("number", NUMBERS)
def test_facts_come_in_the_papers_order(number: int) -> None:
    """Object by object, each object's facts in Table 1's order, as the paper prints them."""
    extra, missing = differences(number, "extra"), differences(number, "missing")
    ours = [f for f in derived(layout(number)) if f not in extra]
    theirs = [f for f in published_facts(number) if f not in missing]
    assert ours == theirs


@pytest.mark.parametrize("number", NUMBERS)
def test_scene_file(number: int) -> None:
    scene = layout(number)
    assert scene["id"] == f"scene{number:02d}"
    assert scene["name"]
    assert scene["source"].startswith("QSn3D paper, Table ") and scene["source"].endswith(f"scene {number}")
    assert scene.get("params", {}) == SCENE_PARAMS.get(number, {})
    published = published_facts(number)
    ids = [m[1] for f in published if (m := re.fullmatch(r"is_oriented\((?:yes|no),(\w+),\w+\)", f))]
    assert [o["id"] for o in scene["objects"]] == ids
    for obj in scene["objects"]:
        category = obj["category"]
        assert normalise(f"is_categorized({obj['id']}, {category})") in published
        oriented = normalise(f"is_oriented(no, {obj['id']}, none)") not in published
        assert (obj["facing"] is not None) == oriented
        if oriented:
            fx, fy, fz = obj["facing"]
            assert fy == 0 and math.isclose(math.hypot(fx, fz), 1.0, abs_tol=1e-3)


def test_scene_files_pass_the_scene_format() -> None:
    scene_format = pytest.importorskip("qsn3d.kb.scene_format")
    for number in NUMBERS:
        scene_format.validate_scene(layout(number))


@pytest.mark.parametrize("number", NUMBERS)
def test_layout_is_realistic(number: int) -> None:
    objects = layout(number)["objects"]
    for obj in objects:
        x, y, z = obj["centre"]
        width, height, depth = obj["size"]
        assert 1.0 <= z <= 4.5, obj["id"]
        assert abs(x) < 0.55 * z, f"{obj['id']} outside the field of view"
        assert math.isclose(y, 1.0 - height / 2, abs_tol=0.01), "the camera is 1 m above the floor"
        assert 0.25 <= width <= 0.9 and 0.3 <= height <= 1.1 and 0.25 <= depth <= 0.9
    for i, a in enumerate(objects):
        for b in objects[i + 1:]:
            apart_x = abs(a["centre"][0] - b["centre"][0]) >= (a["size"][0] + b["size"][0]) / 2
            apart_z = abs(a["centre"][2] - b["centre"][2]) >= (a["size"][2] + b["size"][2]) / 2
            assert apart_x or apart_z, f"{a['id']} and {b['id']} overlap"


SALIENCY_GOAL = (
    "qsn3d_model:scene_json_facts(Scene, [], _Facts),"
    "qsn3d_saliency:scene_index(_Facts, _Index),"
    "qsn3d_saliency:most_salient(_Index, size, A),"
    "qsn3d_saliency:most_salient(_Index, proximity, B),"
    "findall(_K, qsn3d_saliency:object_property(_Index, _, saliency_key(size, _K-_)), SizeKeys),"
    "findall(_K, qsn3d_saliency:object_property(_Index, _, saliency_key(proximity, _K-_)), RangeKeys)"
)


@pytest.mark.parametrize("number", NUMBERS)
def test_salient_objects(number: int) -> None:
    """The knowledge base's saliency starts narrative A from the published biggest object and
    narrative B from the published closest, each without a tie (ties would go to the first)."""
    scene = layout(number)
    answer = query_once(SALIENCY_GOAL, Scene=scene)
    assert answer is not None
    category = {o["id"]: o["category"] for o in scene["objects"]}
    assert category[answer["A"]] == SALIENT_CATEGORIES[PUBLISHED[number]["salient_A"]]
    assert category[answer["B"]] == SALIENT_CATEGORIES[PUBLISHED[number]["salient_B"]]
    for keys in (answer["SizeKeys"], answer["RangeKeys"]):
        assert sorted(keys)[0] < sorted(keys)[1], "the most salient object is tied"


def moved(scene: dict, index: int, coordinate: str, amount: float) -> dict:
    """``scene`` with one object moved along x or z (metres) or turned (degrees)."""
    scene = json.loads(json.dumps(scene))
    obj = scene["objects"][index]
    if coordinate == "turn":
        fx, _, fz = obj["facing"]
        angle = math.atan2(fx, -fz) + math.radians(amount)
        obj["facing"] = [math.sin(angle), 0.0, -math.cos(angle)]
    else:
        obj["centre"][{"x": 0, "z": 2}[coordinate]] += amount
    return scene


@pytest.mark.parametrize("number", NUMBERS)
def test_layout_is_not_on_a_boundary(number: int) -> None:
    """Moving any object by 3 cm or turning it by 3 degrees keeps every fact."""
    scene = layout(number)
    facts = set(derived(scene))
    for index, obj in enumerate(scene["objects"]):
        for coordinate in ("x", "z", "turn") if obj["facing"] else ("x", "z"):
            for amount in (0.03, -0.03):
                turned = amount * 100 if coordinate == "turn" else amount
                assert set(derived(moved(scene, index, coordinate, turned))) == facts, (
                    obj["id"], coordinate, turned)


@pytest.mark.parametrize("number", NUMBERS)
def test_the_api_gives_the_same_facts(number: int) -> None:
    """kb.api (scene validation, then Prolog) agrees with the rules called directly."""
    api = pytest.importorskip("qsn3d.kb.api")
    if not hasattr(api, "fact_clauses"):
        pytest.skip("kb.api has no fact_clauses")
    scene = layout(number)
    assert [normalise(c) for c in api.fact_clauses(scene)] == derived(scene)
