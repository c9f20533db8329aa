"""The paper's twelve published scenes: from a quantitative layout of each, the rules derive its facts.

The paper publishes only the qualitative facts of scenes 1-12 (Tables 2, 6-9); the layouts in
``scenes/published/`` are positions, sizes and facings chosen (with
``scripts/fit_published_scene.py``) so that ``kb/model.pl`` with its default parameters derives
those facts.  Where the published facts are not something the rules can derive from any layout,
the difference is recorded in EXPECTED_DIFFERENCES with its reason, and the tests assert that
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

# Published facts the rules do not derive ("missing") and derived facts the paper does not
# publish ("extra"), per scene, each with why.  Facts are written as the paper writes them.
EXPECTED_DIFFERENCES: dict[int, dict[str, dict[str, str]]] = {
    5: {
        "missing": {
            "is_categorized(object_2e, chair).": "Table 7 relates the armchair object itself to "
            "the parent category; the model, like Table 2 (scenes 1 and 2), relates the "
            "categories: is_categorized(armChair, chair)",
        },
        "extra": {
            "is_categorized(armChair, chair).": "the same knowledge in Table 2's form",
        },
    },
    6: {
        "missing": {
            "is_categorized(object_2w, chair).": "Table 7 relates the office chair object itself "
            "to the parent category; the model, like Table 2 and Table 6, relates the "
            "categories: is_categorized(officeChair, chair)",
        },
        "extra": {
            "is_categorized(officeChair, chair).": "the same knowledge in Table 2's form",
        },
    },
    11: {
        "missing": {
            "location_wrt_close_object(object_0h, object_1h, behind).": "the white table is "
            "published as not oriented (is_oriented(no, object_0h, none)), so it has no front "
            "and no intrinsic frame to be behind in; the rule is defined for oriented objects only",
            "location_wrt_close_object(object_0h, object_2h, right).": "the same: a non-oriented "
            "object has no intrinsic left or right",
        },
    },
}

# Scenes that carry their own parameters (d_n is scene-specific in the paper): none needs to.
SCENE_PARAMS: dict[int, dict[str, float]] = {}

SALIENT_CATEGORIES = {
    "an armchair": "armChair",
    "an office chair": "officeChair",
    "a stool": "stool",
    "a rubbish bin": "rubbishBin",
    "a white-table": "white-table",
    "a wooden-chair": "wooden-chair",
    "a white-chair": "white-chair",
}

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


@pytest.mark.parametrize("number", NUMBERS)
def test_salient_objects(number: int) -> None:
    """Narrative A starts from the biggest object, narrative B from the closest."""
    objects = layout(number)["objects"]
    by_volume = sorted(objects, key=lambda o: -math.prod(o["size"]))
    by_range = sorted(objects, key=lambda o: math.hypot(o["centre"][0], o["centre"][2]))
    assert by_volume[0]["category"] == SALIENT_CATEGORIES[PUBLISHED[number]["salient_A"]]
    assert math.prod(by_volume[0]["size"]) > math.prod(by_volume[1]["size"])
    assert by_range[0]["category"] == SALIENT_CATEGORIES[PUBLISHED[number]["salient_B"]]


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
