"""The reasoning API (kb/reasoning.py): scene diffs, tidy plans and English questions."""

from __future__ import annotations

import copy
import json
import math
import random
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from qsn3d.kb import reasoning
from qsn3d.kb.scene_format import SceneError

from tests.support import scenes

ROOT = Path(__file__).resolve().parent.parent
LIVING_ROOM = json.loads((ROOT / "scenes" / "living-room.json").read_text())


def untidy_living_room() -> dict:
    after = copy.deepcopy(LIVING_ROOM)
    objects = {o["id"]: o for o in after["objects"]}
    objects["stool"]["centre"] = [1.0, 0.77, 2.2]
    objects["office_chair"]["facing"] = [1.0, 0.0, 0.0]
    after["objects"] = [o for o in after["objects"] if o["id"] != "bin"]
    after["objects"].append({"id": "box", "category": "box", "centre": [0.0, 0.5, 1.0],
                             "size": [0.3, 0.3, 0.3], "facing": None})
    return after


def test_diff_of_the_untidy_living_room() -> None:
    result = reasoning.diff(LIVING_ROOM, untidy_living_room())
    assert "turned(office_chair, office_chair, front, right)." in result["changes"]
    assert "disappeared(bin)." in result["changes"]
    assert "appeared(box)." in result["changes"]
    moved = "moved(stool, stool, 0.9, [location_wrt_observer(centre, right)"
    assert any(c.startswith(moved) for c in result["changes"])
    assert result["plan"] == [
        "remove(box).",
        "bring(rubbishBin, intrinsic(armchair, centre)).",
        "turn(office_chair, front).",
        "move(stool, intrinsic(armchair, left)).",
    ]
    # The steps, in order, each with its target and anchor; the text says them one sentence a step.
    assert [(s["action"], s["object"], s["relative_to"]) for s in result["steps"]] == [
        ("remove", "box", None), ("bring", "bin", "armchair"), ("turn", "office_chair", None),
        ("move", "stool", "armchair")]
    assert result["steps"][3]["to"] == [0.1, 0.77, 2.2] and result["steps"][3]["facing"] is None
    assert result["verified"] is True and result["unrestored"] == []
    assert result["text"].endswith(
        "Take away the box in the centre, 1.0 m ahead of you. "
        "Bring back the rubbish bin in front of the armchair, 2.1 m ahead of you. "
        "Turn the office chair back to face the front, as you see it. "
        "Put the stool back to the left of the armchair, 2.2 m ahead of you."
    )


def test_diff_options_and_bad_params() -> None:
    after = copy.deepcopy(LIVING_ROOM)
    after["objects"][3]["centre"] = [0.3, 0.77, 2.2]        # 0.2 m, no label changes
    assert len(reasoning.diff(LIVING_ROOM, after)["changes"]) == 1
    assert reasoning.diff(LIVING_ROOM, after, {"move_threshold": 0.5})["changes"] == []
    with pytest.raises(SceneError):
        reasoning.diff(LIVING_ROOM, after, {"no_such_parameter": 1})
    with pytest.raises(SceneError):
        reasoning.diff(LIVING_ROOM, {"objects": [{"id": "x"}]})


@settings(max_examples=40, deadline=None)
@given(scenes())
def test_a_scene_diffed_with_itself_has_no_changes(scene: dict) -> None:
    result = reasoning.diff(scene, scene)
    assert result["changes"] == [] and result["plan"] == [] and result["steps"] == []
    assert result["verified"] is True
    assert result["text"] == "Nothing changed."


@settings(max_examples=40, deadline=None)
@given(scenes(), st.randoms(use_true_random=False))
def test_renamed_and_reordered_objects_are_no_change(scene: dict, rng: random.Random) -> None:
    shuffled = copy.deepcopy(scene)
    rng.shuffle(shuffled["objects"])
    for i, obj in enumerate(shuffled["objects"]):
        obj["id"] = f"renamed_{i}"
    result = reasoning.diff(scene, shuffled)
    assert result["changes"] == [] and result["plan"] == []


@settings(max_examples=40, deadline=None)
@given(scenes(), st.data())
def test_moving_one_object_far_is_exactly_one_move(scene: dict, data: st.DataObject) -> None:
    index = data.draw(st.integers(0, len(scene["objects"]) - 1))
    angle = data.draw(st.floats(0, 2 * math.pi))
    metres = data.draw(st.floats(0.6, 2.0))
    after = copy.deepcopy(scene)
    moved = after["objects"][index]
    moved["centre"][0] += metres * math.cos(angle)
    moved["centre"][2] += metres * math.sin(angle)
    changes = reasoning.diff(scene, after)["changes"]
    moves = [c for c in changes if c.startswith("moved(")]
    assert len(moves) == 1, changes
    # An object of the same category at the very same place cannot be told apart from it.
    twins = {o["id"] for o in scene["objects"]
             if o["category"] == moved["category"] and o["centre"] == scene["objects"][index]["centre"]}
    assert any(moves[0].startswith(f"moved({twin}, ") for twin in twins), moves
    assert all(c.startswith("moved(") for c in changes)


@settings(max_examples=40, deadline=None)
@given(scenes(), st.data())
def test_removing_an_object_is_disappeared_and_brought_back(scene: dict, data: st.DataObject) -> None:
    index = data.draw(st.integers(0, len(scene["objects"]) - 1))
    after = copy.deepcopy(scene)
    removed = after["objects"].pop(index)
    result = reasoning.diff(scene, after)
    assert result["changes"] == [f"disappeared({removed['id']})."] or (
        # another object of the same category may now be paired with it instead
        sum(c.startswith("disappeared(") for c in result["changes"]) == 1
    )
    quoted = f"'{removed['category']}'" if "-" in removed["category"] else removed["category"]
    assert any(p.startswith(f"bring({quoted}, ") for p in result["plan"])
    assert "Bring back the " in result["text"]


def test_ask_about_the_living_room() -> None:
    stored = {"s1": LIVING_ROOM, "s2": untidy_living_room()}
    cases = {
        "Where is the stool?": "The stool is in the centre, in the foreground, to the left of the armchair "
                               "and in front of the office chair.",
        "how many chairs are there": "There are two chairs: an armchair and an office chair.",
        "WHAT IS LEFT OF THE ARMCHAIR": "The armchair has the office chair and the stool on its left.",
        "is the stool in front of the office chair?": "Yes, the stool is in front of the office chair.",
        "which objects are in the foreground?": "The rubbish bin and the stool are in the foreground.",
        "where is the sofa": "There is no sofa in this scene.",
        "in which scenes was the stool in front of the office chair":
            "The stool was in front of the office chair in scene s1.",
    }
    for question, expected in cases.items():
        assert reasoning.ask(question, LIVING_ROOM, stored)["answer"] == expected, question
    tidy = reasoning.ask("How do I tidy scene s2 back to scene s1?", None, stored)
    # the tidy steps of GET /diff: the new box goes first, the missing bin comes back in front of the armchair
    assert tidy["answer"].startswith("Take away the box in the centre, 1.0 m ahead of you. Bring back the rubbish bin "
                                     "in front of the armchair")
    assert "remove(box, none, none, observer)." in tidy["facts"]
    changed = reasoning.ask("what changed between scenes s1 and s2", None, stored)
    assert "disappeared(bin)." in changed["facts"]


def test_ask_errors() -> None:
    with pytest.raises(SceneError, match='after "where is"'):
        reasoning.ask("where is", LIVING_ROOM)
    with pytest.raises(SceneError, match='stopped at "the"'):
        reasoning.ask("where the stool", LIVING_ROOM)
    with pytest.raises(SceneError, match="unknown scene id 's9'"):
        reasoning.ask("what changed between scenes s1 and s9", None, {"s1": LIVING_ROOM})
    with pytest.raises(SceneError, match="about a scene"):
        reasoning.ask("where is the stool", None)
    with pytest.raises(SceneError):
        reasoning.ask("", LIVING_ROOM)
