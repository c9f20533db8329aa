"""The tidy plan's steps (kb/diff.pl, tidy_steps/5) on random tidy rooms and random disorder.

A tidy room of 3-7 objects is disordered at random: some objects moved (0.3-2 m), some oriented ones
turned (50-180 degrees, so that their facing sector changes), one missing, one new, two objects'
places swapped. The steps of ``kb.reasoning.diff`` are then carried out here, in Python, on the
disordered scene, and its facts derived as ``qsn3d facts`` derives them (kb.api):

- the facts are the tidy room's, and the knowledge base says ``verified``;
- no step touches an undisturbed object;
- every anchor (``relative_to``) is another object, in place before the step and touched by no
  later step; a step without one is anchored on the observer;
- removals come first, and no step puts an object on a place that an object still to be moved
  stands on (two objects that swapped places: one is first moved out of the way);
- the English text is the steps' sentences in the steps' order.
"""

from __future__ import annotations

import copy
import math
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from qsn3d.kb import api, reasoning

from tests.support import CATEGORIES

ORIENTED = {"armChair", "officeChair", "wooden-chair", "white-chair"}


@st.composite
def tidy_rooms(draw: st.DrawFn) -> dict[str, Any]:
    """A room of 3 to 7 objects in front of the observer, ids t0, t1, ..."""
    n = draw(st.integers(min_value=3, max_value=7))
    objects = []
    for i in range(n):
        category = draw(st.sampled_from(CATEGORIES))
        yaw = draw(st.floats(min_value=-math.pi, max_value=math.pi))
        objects.append({
            "id": f"t{i}",
            "category": category,
            "centre": [round(draw(st.floats(-3, 3)), 3), round(draw(st.floats(0.2, 0.9)), 3),
                       round(draw(st.floats(0.5, 6)), 3)],
            "size": [round(draw(st.floats(0.2, 0.9)), 3), round(draw(st.floats(0.3, 1.2)), 3),
                     round(draw(st.floats(0.2, 0.9)), 3)],
            "facing": [math.sin(yaw), 0.0, -math.cos(yaw)] if category in ORIENTED else None,
        })
    return {"id": "tidy", "objects": objects}


def turned(facing: list[float], degrees: float) -> list[float]:
    yaw = math.atan2(facing[0], -facing[2]) + math.radians(degrees)
    return [math.sin(yaw), 0.0, -math.cos(yaw)]


@st.composite
def disorders(draw: st.DrawFn) -> tuple[dict[str, Any], dict[str, Any], set[str]]:
    """(tidy, later, undisturbed ids): the later scene is the tidy one disordered."""
    tidy = draw(tidy_rooms())
    later = copy.deepcopy(tidy)
    objects = {o["id"]: o for o in later["objects"]}
    ids = list(objects)
    order = draw(st.permutations(ids))
    disturbed: set[str] = set()
    cursor = 0

    def take(count: int) -> list[str]:
        nonlocal cursor
        chosen = list(order[cursor:cursor + count])
        cursor += len(chosen)
        disturbed.update(chosen)
        return chosen

    for identifier in take(draw(st.integers(0, 2))):                      # moves
        angle, metres = draw(st.floats(0, 2 * math.pi)), draw(st.floats(0.3, 2.0))
        objects[identifier]["centre"][0] += metres * math.cos(angle)
        objects[identifier]["centre"][2] += metres * math.sin(angle)
    for identifier in take(draw(st.integers(0, 2))):                      # turns
        if objects[identifier]["facing"] is None:
            disturbed.discard(identifier)
        else:
            objects[identifier]["facing"] = turned(objects[identifier]["facing"],
                                                   draw(st.sampled_from([-1, 1])) * draw(st.floats(50, 180)))
    if draw(st.booleans()):                                                # a swap of two places
        pair = take(2)
        if len(pair) == 2:
            first, second = objects[pair[0]], objects[pair[1]]
            first["centre"], second["centre"] = second["centre"], first["centre"]
    missing_category = None
    if draw(st.booleans()):                                                # one missing
        for identifier in take(1):
            missing_category = objects.pop(identifier)["category"]
    if draw(st.booleans()):                                                # one new, of another category
        category = draw(st.sampled_from([c for c in CATEGORIES + ["box"] if c != missing_category]))
        later_ids = set(objects)
        new = {"id": "new", "category": category,
               "centre": [round(draw(st.floats(-3, 3)), 3), 0.5, round(draw(st.floats(0.5, 6)), 3)],
               "size": [0.4, 0.5, 0.4], "facing": [0.0, 0.0, -1.0] if category in ORIENTED else None}
        assert "new" not in later_ids
        objects["new"] = new
    later["id"] = "later"
    later["objects"] = list(objects.values())
    return tidy, later, set(ids) - disturbed


def overlaps(centre: list[float], size: list[float], other: list[float], other_size: list[float]) -> bool:
    return (abs(centre[0] - other[0]) < (size[0] + other_size[0]) / 2
            and abs(centre[2] - other[2]) < (size[2] + other_size[2]) / 2)


def blocked(objects: dict[str, Any], movers: list[str], target: list[float], size: list[float], own: str) -> bool:
    """An object still to be moved, other than ``own``, stands on the place ``target``."""
    return any(overlaps(target, size, objects[o]["centre"], objects[o]["size"])
               for o in movers if o != own and o in objects)


def carry_out(tidy: dict[str, Any], later: dict[str, Any], steps: list[dict[str, Any]]) -> dict[str, Any]:
    """The later scene with the steps carried out, one after the other, checking each as it goes."""
    scene = copy.deepcopy(later)
    objects = {o["id"]: o for o in scene["objects"]}
    tidy_objects = {o["id"]: o for o in tidy["objects"]}
    touched_later = [{s["object"] for s in steps[i + 1:]} for i in range(len(steps))]
    seen_placement = False
    for i, step in enumerate(steps):
        action, identifier, anchor = step["action"], step["object"], step["relative_to"]
        # anchored on another object that is there and stays, or on the observer
        if anchor is not None:
            assert anchor != identifier, step
            assert anchor in objects, (step, "the anchor is not in the room")
            assert anchor not in touched_later[i], (step, "the anchor is still to be moved")
        if action == "remove":
            assert not seen_placement, "a removal after a placement"
            assert anchor is None and step["to"] is None
            del objects[identifier]
            continue
        seen_placement = True
        if action in ("move", "bring"):
            # the place is free: no object still to be moved stands on it
            size = objects[identifier]["size"] if action == "move" else tidy_objects[identifier]["size"]
            movers = [s["object"] for s in steps[i:] if s["action"] == "move"]
            assert not blocked(objects, movers, step["to"], size, identifier), (step, "its place is taken")
        if action == "bring":
            assert identifier not in objects
            source = tidy_objects[identifier]
            objects[identifier] = {"id": identifier, "category": step["category"], "centre": step["to"],
                                   "size": source["size"], "facing": step["facing"]}
        elif action == "move":
            objects[identifier]["centre"] = step["to"]
            if step["facing"] is not None:
                objects[identifier]["facing"] = step["facing"]
        else:
            assert action == "turn" and step["to"] is None and anchor is None
            objects[identifier]["facing"] = step["facing"]
    scene["objects"] = list(objects.values())
    return scene


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(disorders())
def test_steps_carried_out_give_the_tidy_facts_back(case: tuple[dict[str, Any], dict[str, Any], set[str]]) -> None:
    tidy, later, undisturbed = case
    result = reasoning.diff(tidy, later)
    steps = result["steps"]
    assert result["verified"] is True, result["unrestored"]
    restored = carry_out(tidy, later, steps)
    assert sorted(api.fact_clauses(restored)) == sorted(api.fact_clauses(tidy)), steps
    assert not {s["object"] for s in steps} & undisturbed, (steps, undisturbed)
    if steps:
        assert result["text"].endswith(" ".join(s["text"] for s in steps))
    for step in steps:   # one sentence each, naming its anchor
        text = step["text"]
        assert text.endswith(".") and ". " not in text, step
        if step["relative_to"] is not None:
            assert any(f"{words} the " in text for words in ("left of", "right of", "front of", "behind")), step
        elif step["action"] != "turn":
            assert "you" in text, step


def test_two_displaced_objects_are_not_anchored_on_each_other() -> None:
    # The case: the armchair and the office chair both moved, each close to the other.
    tidy = {"objects": [
        {"id": "armchair", "category": "armChair", "centre": [-0.5, 0.5, 3.0], "size": [0.8, 0.9, 0.8],
         "facing": [0.0, 0.0, -1.0]},
        {"id": "office_chair", "category": "officeChair", "centre": [0.5, 0.5, 3.0], "size": [0.6, 1.0, 0.6],
         "facing": [0.0, 0.0, -1.0]}]}
    later = copy.deepcopy(tidy)
    later["objects"][0]["centre"] = [1.5, 0.5, 3.0]
    later["objects"][1]["centre"] = [-1.5, 0.5, 3.0]
    result = reasoning.diff(tidy, later)
    assert [(s["object"], s["relative_to"]) for s in result["steps"]] == [("armchair", None),
                                                                          ("office_chair", "armchair")]
    assert result["text"].endswith(
        "Put the armchair back in the centre, 3.0 m ahead of you, oriented to the front. "
        "Put the office chair back to the left of the armchair, 3.0 m ahead of you, oriented to the front.")


def test_identity_by_id_before_place() -> None:
    # Two stools that exchanged places are, by their ids, two moved stools.
    tidy = {"objects": [
        {"id": "a", "category": "stool", "centre": [-1.0, 0.7, 2.0], "size": [0.4, 0.5, 0.4], "facing": None},
        {"id": "b", "category": "stool", "centre": [1.0, 0.7, 2.0], "size": [0.4, 0.5, 0.4], "facing": None}]}
    later = copy.deepcopy(tidy)
    later["objects"][0]["centre"], later["objects"][1]["centre"] = [1.0, 0.7, 2.0], [-1.0, 0.7, 2.0]
    result = reasoning.diff(tidy, later)
    assert {s["object"] for s in result["steps"]} == {"a", "b"}     # one of them out of the way first
    assert result["verified"] is True


def test_objects_that_took_each_others_places_one_goes_out_of_the_way_first() -> None:
    tidy = {"objects": [
        {"id": "s", "category": "stool", "centre": [-1.0, 0.7, 2.0], "size": [0.4, 0.5, 0.4], "facing": None},
        {"id": "b", "category": "rubbishBin", "centre": [1.0, 0.7, 2.0], "size": [0.3, 0.4, 0.3], "facing": None}]}
    later = copy.deepcopy(tidy)
    later["objects"][0]["centre"], later["objects"][1]["centre"] = [1.0, 0.7, 2.0], [-1.0, 0.7, 2.0]
    result = reasoning.diff(tidy, later)
    assert [(s["action"], s["object"]) for s in result["steps"]] == [("move", "b"), ("move", "s"), ("move", "b")]
    assert result["steps"][0]["text"] == "Move the rubbish bin out of the way for now, in the centre, 2.0 m ahead " \
                                         "of you."
    assert result["verified"] is True
    assert sorted(api.fact_clauses(carry_out(tidy, later, result["steps"]))) == sorted(api.fact_clauses(tidy))


def test_a_replacement_is_removed_before_the_missing_object_comes_back() -> None:
    tidy = {"objects": [{"id": "s", "category": "stool", "centre": [0.0, 0.7, 2.0], "size": [0.4, 0.5, 0.4],
                         "facing": None}]}
    later = {"objects": [{"id": "r", "category": "rubbishBin", "centre": [0.1, 0.8, 2.0], "size": [0.3, 0.35, 0.3],
                          "facing": None}]}
    result = reasoning.diff(tidy, later)
    assert [(s["action"], s["object"]) for s in result["steps"]] == [("remove", "r"), ("bring", "s")]
    assert result["steps"][0]["text"] == "Take away the rubbish bin in the centre, 2.0 m ahead of you: it replaced " \
                                         "the stool."
    assert result["steps"][1]["text"] == "Bring back the stool in the centre, 2.0 m ahead of you."
    assert result["verified"] is True


def test_what_the_steps_cannot_restore_is_listed() -> None:
    # The tidy stool had no front; the later one has one: no step takes a front away.
    tidy = {"objects": [{"id": "s", "category": "stool", "centre": [0.0, 0.7, 2.0], "size": [0.4, 0.5, 0.4],
                         "facing": None}]}
    later = copy.deepcopy(tidy)
    later["objects"][0]["facing"] = [1.0, 0.0, 0.0]
    result = reasoning.diff(tidy, later)
    assert result["verified"] is False and result["steps"] == []
    assert result["unrestored"] == ["missing: is_oriented(no, s, none).", "extra: is_oriented(yes, s, right)."]
