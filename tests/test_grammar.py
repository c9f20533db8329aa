"""The grammar G(QSn3D) through the Python API (kb/narrative.py): narratives A and B of scenes,
parsing them back, and the round trip on random scenes (property-based)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from qsn3d.kb import narrative, prolog
from qsn3d.kb.scene_format import SceneError

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = ROOT / "tests" / "fixtures" / "published"
LIVING_ROOM = json.loads((ROOT / "scenes" / "living-room.json").read_text())

CATEGORIES = ["armChair", "officeChair", "stool", "rubbishBin", "white-table", "wooden-chair", "white-chair"]
LOCATIONS = ["left", "centre", "right"]
DISTANCES = ["foreground", "background"]
DIRECTIONS = ["front", "front_right", "right", "back_right", "back", "back_left", "left", "front_left"]
INTRINSIC = ["left", "right", "centre", "behind"]


def home_scene(number: int) -> dict:
    scenes = json.loads((FIXTURES / "published-home-scenes.json").read_text())["scenes"]
    return next(s for s in scenes if s["scene"] == number)


def round_trip(facts_goal: str, options: dict, **inputs) -> dict:
    """Narratives of a scene, each parsed back and checked against the scene's facts, in one query.

    ``facts_goal`` binds ``_Facts``; the answer has ``Texts`` (A, B) and ``Agrees`` (yes/no each).
    """
    return prolog.query_once(
        facts_goal + ", qsn3d_grammar:scene_narratives(_Facts, Options, _R),"
        " findall(_T, ( member(_K, ['A', 'B']), get_dict(_K, _R, _N), get_dict(text, _N, _T) ), Texts),"
        " findall(_Ok, ( member(_T2, Texts),"
        "               ( qsn3d_parsing:parse_narrative(_T2, _S),"
        "                 qsn3d_agreement:agrees_with_facts(_S, _Facts) -> _Ok = yes ; _Ok = no ) ),"
        "         Agrees)",
        Options=options,
        **inputs,
    )


# --------------------------------------------------------------------------- the API


def test_narratives_of_a_scene_in_one_call() -> None:
    told = narrative.narratives(LIVING_ROOM)
    assert list(told) == ["A", "B"]
    # The bundled living room is laid out as scene 1 of the paper; the model finds the stool close
    # to the armchair, so narrative A is the published one word for word.
    assert told["A"] == home_scene(1)["narrative_A"]
    assert told["B"].startswith("In the foreground, there is a stool in the centre. There is a rubbish bin")


def test_narrate_gives_the_starting_objects() -> None:
    told = narrative.narrate(LIVING_ROOM)
    assert told["A"]["start"] == "armchair" and told["A"]["saliency"] == "size"
    assert told["B"]["start"] == "stool" and told["B"]["saliency"] == "proximity"


def test_one_saliency_and_a_start() -> None:
    told = narrative.narratives(LIVING_ROOM, saliency="proximity", start="bin")
    assert list(told) == ["B"]
    assert told["B"].startswith("In the foreground, there is a rubbish bin on the left.")
    both = narrative.narrate(LIVING_ROOM, start=["office_chair", "bin"])
    assert (both["A"]["start"], both["B"]["start"]) == ("office_chair", "bin")


def test_parameters_reach_the_model() -> None:
    # With every object in the foreground, the four objects make one section.
    told = narrative.narratives(LIVING_ROOM, saliency="size", params={"distance_threshold": 10.0})
    assert "background" not in told["A"]


def test_extended_style_between_two_labels() -> None:
    scene = json.loads(json.dumps(LIVING_ROOM))
    scene["objects"][1]["centre"] = [0.58, 0.5, 3.4]  # 99.7 degrees: centre, but nearly right
    paper = narrative.narratives(scene, saliency="size", start="office_chair")["A"]
    extended = narrative.narratives(scene, saliency="size", start="office_chair", style="extended")["A"]
    assert "office chair (oriented" in paper and "between the centre and the right" not in paper
    assert "between the centre and the right" not in extended  # a group member has no location
    alone = {"id": "one", "objects": [scene["objects"][1]]}
    assert narrative.narratives(alone, style="extended", saliency="size")["A"] == (
        "In the background, there is an office chair between the centre and the right "
        "(oriented to the front)."
    )
    assert narrative.narratives(alone, style="paper", saliency="size")["A"] == (
        "In the background, there is an office chair in the centre (oriented to the front)."
    )


def test_extended_style_in_between_three_objects() -> None:
    scene = {"id": "three", "objects": [
        {"id": "a", "category": "armChair", "centre": [-1.2, 0.5, 3.2], "size": [0.8, 0.9, 0.8],
         "facing": [0, 0, -1]},
        {"id": "s", "category": "stool", "centre": [0.0, 0.7, 3.3], "size": [0.36, 0.46, 0.36],
         "facing": None},
        {"id": "w", "category": "white-chair", "centre": [1.2, 0.5, 3.2], "size": [0.5, 0.9, 0.5],
         "facing": [0, 0, -1]},
    ]}
    extended = narrative.narratives(scene, style="extended")
    paper = narrative.narratives(scene, style="paper")
    for key in ("A", "B"):
        assert extended[key].endswith("The stool is in between the armchair and the white-chair.")
        assert "in between" not in paper[key]


def test_the_salient_oriented_object_lists_all_its_close_objects() -> None:
    """Issue 11's example: the stool is close to the office chair and to the bigger armchair; the
    salient office chair (narrative B) lists both, as Algorithm 1 has it (kb/saliency.pl, rule 5),
    where the stool used to be left for the armchair ("The armchair has a stool on the left.")."""
    scene = {"id": "issue-11", "objects": [
        {"id": "office_chair", "category": "officeChair", "centre": [0.0, 0.5, 1.5], "size": [0.6, 1.0, 0.6],
         "facing": [0.0, 0.0, -1.0]},
        {"id": "armchair", "category": "armChair", "centre": [-0.9, 0.5, 2.0], "size": [0.8, 0.9, 0.8],
         "facing": [0.0, 0.0, -1.0]},
        {"id": "stool", "category": "stool", "centre": [0.6, 0.5, 2.3], "size": [0.36, 0.46, 0.36],
         "facing": None},
    ]}
    told = narrative.narratives(scene)
    assert told["B"] == ("In the foreground there are two chairs. There is an office chair (oriented to the front). "
                         "The office chair has an armchair on the right and a stool behind.")
    assert told["A"] == ("In the foreground there are two chairs. There is an armchair (oriented to the front). "
                         "The armchair has an office chair on the left and a stool on the left.")


def test_facts_without_sizes_need_the_biggest_object_named() -> None:
    facts = "\n".join(home_scene(3)["facts"])
    with pytest.raises(narrative.NarrativeError, match="no sizes"):
        narrative.narrate_facts(facts, saliency="size")
    assert narrative.narrate_facts(facts, saliency="size", start="object_1z")["A"]["text"] == (
        home_scene(3)["narrative_A"])


def test_parse_gives_clauses_and_terms() -> None:
    parsed = narrative.parse(home_scene(3)["narrative_A"])
    assert parsed["clauses"][:3] == [
        "is_categorized(object_0, officeChair).",
        "is_categorized(officeChair, chair).",
        "location_wrt_observer(object_0, left).",
    ]
    assert parsed["terms"][0] == ["is_categorized", "object_0", "officeChair"]


def test_narrate_published_facts() -> None:
    scene = home_scene(1)
    told = narrative.narrate_facts("\n".join(scene["facts"]), start=["object_0b", "object_3b"])
    assert told["B"]["text"] == scene["narrative_B"]


def test_bad_input_is_a_value_error() -> None:
    with pytest.raises(narrative.NarrativeError, match="no object sofa"):
        narrative.narratives(LIVING_ROOM, start="sofa")
    with pytest.raises(narrative.NarrativeError, match=r'sentence 1 at character 0 .*"hello"'):
        narrative.parse("Hello world.")
    with pytest.raises(narrative.NarrativeError, match="line 1: .*not a QSn3D fact"):
        narrative.narrate_facts("colour(object_0, blue).")
    with pytest.raises(narrative.NarrativeError, match="saliency"):
        narrative.narratives(LIVING_ROOM, saliency="colour")
    with pytest.raises(narrative.NarrativeError, match="style"):
        narrative.narratives(LIVING_ROOM, style="poetic")
    with pytest.raises(narrative.NarrativeError, match="3 starting objects"):
        narrative.narratives(LIVING_ROOM, start=["a", "b", "c"])
    with pytest.raises(SceneError):
        narrative.narratives({"objects": [{"id": "x"}]})
    unknown = {"id": "u", "objects": [{"id": "x", "category": "hammock", "centre": [0, 0.5, 2],
                                       "size": [2, 1, 1], "facing": None}]}
    with pytest.raises(narrative.NarrativeError, match="hammock .*lexicon"):
        narrative.narratives(unknown)
    assert issubclass(narrative.NarrativeError, ValueError)


def test_all_published_home_narratives_parse() -> None:
    for number in range(1, 7):
        scene = home_scene(number)
        for key in ("narrative_A", "narrative_B"):
            assert narrative.parse(scene[key])["clauses"]


# --------------------------------------------------------------------------- round trip, facts


@st.composite
def qualitative_scenes(draw: st.DrawFn) -> tuple[str, list[str], bool]:
    """Random facts in the paper's predicates: 1-8 objects, random labels, random close objects
    and intrinsic relations of the oriented ones; sometimes graded locations (extended style)."""
    n = draw(st.integers(1, 8))
    ids = [f"object_{i}x" for i in range(n)]
    facts: list[str] = []
    graded = draw(st.booleans())
    for i, obj in enumerate(ids):
        category = draw(st.sampled_from(CATEGORIES))
        location = draw(st.sampled_from(LOCATIONS))
        facts += [f"is_categorized({obj}, '{category}').", f"location_wrt_observer({obj}, {location}).",
                  f"distance_wrt_observer({obj}, {draw(st.sampled_from(DISTANCES))})."]
        oriented = draw(st.booleans())
        for j, other in enumerate(ids):
            if j != i and draw(st.integers(0, 2)) > 0:
                facts.append(f"close_object({obj}, {other}).")
                if oriented:
                    facts.append(f"location_wrt_close_object({obj}, {other}, {draw(st.sampled_from(INTRINSIC))}).")
        facts.append(f"is_oriented(yes, {obj}, {draw(st.sampled_from(DIRECTIONS))})." if oriented
                     else f"is_oriented(no, {obj}, none).")
        if graded:
            second = draw(st.sampled_from([lab for lab in LOCATIONS if lab != location]))
            degree = draw(st.floats(0.0, 0.5))
            facts += [f"location_degree({obj}, {location}, {1 - degree}).",
                      f"location_degree({obj}, {second}, {degree})."]
    starts = [draw(st.sampled_from(ids)), draw(st.sampled_from(ids))]
    return "\n".join(facts), starts, draw(st.booleans())


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(qualitative_scenes())
def test_round_trip_on_random_facts(case: tuple[str, list[str], bool]) -> None:
    text, starts, extended = case
    style = "extended" if extended else "paper"
    # The facts hold no sizes: saliency by size needs its start named (kb/saliency.pl, rule 1).
    for saliency, start, agrees in (("proximity", [], ["yes"]), ("both", starts, ["yes", "yes"])):
        options = {"saliency": saliency, "style": style, "starts": start}
        answer = round_trip("qsn3d_facts_file:read_facts_text(Text, _Facts)", options, Text=text)
        assert answer["Agrees"] == agrees, (text, start, answer["Texts"])
        for told in answer["Texts"]:
            assert told.endswith(".") and told[0].isupper()
            if not extended:
                assert "between" not in told


# --------------------------------------------------------------------------- round trip, layouts


@st.composite
def layouts(draw: st.DrawFn) -> dict:
    """Random scene JSON: 1-8 objects of the lexicon's categories in front of the observer."""
    n = draw(st.integers(1, 8))
    objects = []
    for i in range(n):
        category = draw(st.sampled_from(CATEGORIES))
        x = draw(st.floats(-3.0, 3.0))
        z = draw(st.floats(0.6, 6.0))
        size = [draw(st.floats(0.2, 1.2)), draw(st.floats(0.2, 1.2)), draw(st.floats(0.2, 1.2))]
        facing = None
        if draw(st.booleans()):
            angle = draw(st.floats(0.0, 2 * math.pi))
            facing = [math.sin(angle), 0.0, -math.cos(angle)]
        objects.append({"id": f"o{i}", "category": category, "centre": [x, 0.5, z], "size": size,
                        "facing": facing})
    return {"id": "random", "objects": objects}


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(layouts(), st.sampled_from(["paper", "extended"]))
def test_round_trip_on_random_layouts(scene: dict, style: str) -> None:
    options = {"saliency": "both", "style": style, "starts": []}
    answer = round_trip("qsn3d_model:scene_json_facts(Scene, _{}, _Facts)", options, Scene=scene)
    assert answer["Agrees"] == ["yes", "yes"], answer["Texts"]
    told = narrative.narratives(scene, style=style)
    assert [told["A"], told["B"]] == answer["Texts"]
    for text in told.values():
        assert narrative.parse(text)["clauses"]
