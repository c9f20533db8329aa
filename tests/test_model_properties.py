"""Property-based tests of the QSn3D rules through the Python API, on random layouts."""

from __future__ import annotations

import math
from collections import Counter

from hypothesis import given, settings
from hypothesis import strategies as st
from qsn3d.kb import api, prolog
from qsn3d.kb.scene_format import SceneError, validate_scene

from tests.support import scenes


def by_predicate(terms: list[list]) -> dict[str, list[tuple]]:
    out: dict[str, list[tuple]] = {}
    for term in terms:
        out.setdefault(term[0], []).append(tuple(term[1:]))
    return out


@settings(max_examples=60, deadline=None)
@given(scenes())
def test_every_object_gets_exactly_one_label_of_each_kind(scene: dict) -> None:
    facts = by_predicate(api.fact_terms(scene))
    ids = [o["id"] for o in scene["objects"]]
    for predicate in ("location_wrt_observer", "distance_wrt_observer"):
        assert Counter(args[0] for args in facts[predicate]) == Counter(ids)
    assert Counter(args[1] for args in facts["is_oriented"]) == Counter(ids)


@settings(max_examples=60, deadline=None)
@given(scenes())
def test_close_object_is_symmetric_and_intrinsic_facts_need_an_oriented_close_object(scene: dict) -> None:
    facts = by_predicate(api.fact_terms(scene))
    close = set(facts.get("close_object", []))
    assert close == {(b, a) for a, b in close}
    assert all(a != b for a, b in close)
    oriented = {args[1] for args in facts["is_oriented"] if args[0] == "yes"}
    for a, b, label in facts.get("location_wrt_close_object", []):
        assert a in oriented and (a, b) in close
        assert label in {"left", "right", "centre", "behind"}
    # every close pair from an oriented object has exactly one intrinsic label
    expected = Counter((a, b) for a, b in close if a in oriented)
    got = Counter((a, b) for a, b, _ in facts.get("location_wrt_close_object", []))
    assert got == expected


@settings(max_examples=60, deadline=None)
@given(scenes(), st.floats(min_value=1.0, max_value=5.0))
def test_distance_threshold_splits_on_z(scene: dict, threshold: float) -> None:
    facts = by_predicate(api.fact_terms(scene, {"distance_threshold": threshold}))
    z = {o["id"]: o["centre"][2] for o in scene["objects"]}
    for obj, label in facts["distance_wrt_observer"]:
        assert label == ("foreground" if z[obj] <= threshold else "background")


@settings(max_examples=60, deadline=None)
@given(scenes())
def test_graded_degrees_sum_to_one_and_crisp_label_is_the_most_certain(scene: dict) -> None:
    checked = validate_scene(scene)
    answer = prolog.query_once(
        "qsn3d_model:scene_from_dict(D, _S),"
        "findall([_O, _L, _G], qsn3d_model:location_degree(_S, _O, _L, _G), Ls),"
        "findall([_P, _M], qsn3d_model:location_wrt_observer(_S, _P, _M), Cs)",
        D=checked,
    )
    degrees: dict[str, dict[str, float]] = {}
    for obj, label, degree in answer["Ls"]:
        degrees.setdefault(obj, {})[label] = degree
    for obj, label in answer["Cs"]:
        assert math.isclose(sum(degrees[obj].values()), 1.0, abs_tol=1e-9)
        assert degrees[obj][label] == max(degrees[obj].values())
        assert degrees[obj][label] >= 0.5


def test_facing_sectors_of_the_eight_directions() -> None:
    expected = ["front", "front_right", "right", "back_right", "back", "back_left", "left", "front_left"]
    for k, sector in enumerate(expected):
        yaw = math.radians(45 * k)
        scene = {"objects": [{"id": "c", "category": "officeChair", "centre": [0, 0.5, 2], "size": [1, 1, 1],
                              "facing": [math.sin(yaw), 0, -math.cos(yaw)]}]}
        assert ["is_oriented", "yes", "c", sector] in api.fact_terms(scene)


def test_intrinsic_left_of_an_object_facing_the_observer_is_the_observers_right() -> None:
    scene = {"objects": [
        {"id": "chair", "category": "armChair", "centre": [0, 0.5, 3], "size": [1, 1, 1], "facing": [0, 0, -1]},
        {"id": "east", "category": "stool", "centre": [1, 0.5, 3], "size": [1, 1, 1], "facing": None},
        {"id": "west", "category": "stool", "centre": [-1, 0.5, 3], "size": [1, 1, 1], "facing": None},
        {"id": "near", "category": "stool", "centre": [0, 0.5, 2], "size": [1, 1, 1], "facing": None},
        {"id": "far", "category": "stool", "centre": [0, 0.5, 4], "size": [1, 1, 1], "facing": None},
    ]}
    terms = api.fact_terms(scene)
    assert ["location_wrt_close_object", "chair", "east", "left"] in terms
    assert ["location_wrt_close_object", "chair", "west", "right"] in terms
    assert ["location_wrt_close_object", "chair", "near", "centre"] in terms
    assert ["location_wrt_close_object", "chair", "far", "behind"] in terms


def test_validation_normalises_facing() -> None:
    scene = validate_scene({"objects": [{"id": "a", "category": "stool", "centre": [0, 0, 1], "size": [1, 1, 1],
                                         "facing": [3, 1, 4]}]})
    assert scene["objects"][0]["facing"] == [0.6, 0.0, 0.8]


@given(st.sampled_from(["centre", "size", "facing"]), st.lists(st.floats(allow_nan=False), max_size=5))
def test_validation_rejects_wrong_vectors(field: str, vector: list[float]) -> None:
    obj = {"id": "a", "category": "stool", "centre": [0, 0, 1], "size": [1, 1, 1], "facing": None}
    obj[field] = vector
    # the documented limits: finite, within +-1e6 m, sizes not negative, a facing with a horizontal direction
    valid = len(vector) == 3 and all(math.isfinite(v) and abs(v) <= 1e6 for v in vector)
    if field == "size":
        valid = valid and all(v >= 0 for v in vector)
    if field == "facing":
        valid = valid and max(abs(vector[0]), abs(vector[2])) >= 1e-9
    try:
        validate_scene({"objects": [obj]})
    except SceneError:
        assert not valid
    else:
        assert valid


def test_a_call_override_of_distance_threshold_beats_the_scenes_distance_bounds() -> None:
    scene = {"params": {"distance_bounds": [1.0]},
             "objects": [{"id": "a", "category": "stool", "centre": [0, 0, 2], "size": [1, 1, 1]}]}
    assert ["distance_wrt_observer", "a", "background"] in api.fact_terms(scene)
    assert ["distance_wrt_observer", "a", "foreground"] in api.fact_terms(scene, {"distance_threshold": 3})
    scene["params"] = {"distance_threshold": 3.0}
    assert ["distance_wrt_observer", "a", "background"] in api.fact_terms(scene, {"distance_bounds": [1.5]})


@given(st.one_of(st.integers(min_value=10**308 * 2), st.floats(allow_nan=True, allow_infinity=True).filter(
    lambda v: not math.isfinite(v))))
def test_validation_refuses_non_finite_and_huge_numbers_without_crashing(value: float) -> None:
    obj = {"id": "a", "category": "stool", "centre": [0, value, 1], "size": [1, 1, 1]}
    try:
        validate_scene({"objects": [obj]})
    except SceneError as error:
        assert "finite" in str(error)
    else:  # pragma: no cover - must not happen
        raise AssertionError("accepted a non-finite coordinate")
