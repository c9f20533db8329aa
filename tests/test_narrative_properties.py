"""Properties of the narratives on random scenes (issue 11): Algorithm 1 as the rules of kb/saliency.pl
state it, checked on facts the grammar has never seen.

On random scenes of 2-7 objects in the paper's predicates -- any mix of categories, the parent
``chair`` of armchairs and office chairs stated (Table 2's ``is_categorized(armChair, chair)`` or
Table 7's ``is_categorized(Object, chair)``) or not, sizes given or not -- each narrative

- mentions every object exactly once, as the subject of a "there is" sentence or as a listed close
  object of "The X has ...";
- groups ("there are two chairs") only objects of one category or objects whose shared parent the
  facts state;
- parses back into facts the scene has (qsn3d_agreement).

Derandomized, so that a failure is the same on every run.
"""

from __future__ import annotations

import json

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from qsn3d.kb import prolog

CATEGORIES = ["armChair", "officeChair", "stool", "rubbishBin", "white-table", "wooden-chair", "white-chair"]
CHAIRS = {"armChair", "officeChair"}  # the category model's only children (of chair)
LOCATIONS = ["left", "centre", "right"]
DISTANCES = ["foreground", "background"]
DIRECTIONS = ["front", "front_right", "right", "back_right", "back", "back_left", "left", "front_left"]
INTRINSIC = ["left", "right", "centre", "behind"]

GOAL = """
qsn3d_facts_file:read_facts_text(Text, _Facts),
qsn3d_saliency:scene_index(_Facts, _Index),
qsn3d_saliency:object_groups(_Index, _Groups),
findall([_Noun|_Members], member(group(_, _Noun, _Members), _Groups), Groups),
findall(_Result,
        ( member(_Saliency-_Start, [size-StartA, proximity-StartB]),
          _Options = [saliency(_Saliency), start(_Start)],
          qsn3d_saliency:description_plan(_Index, _Options, _Plan),
          findall(_O, member(observe(_O, _, _, _, _), _Plan), _Observed),
          findall(_X, ( member(intrinsic(_, _, _Items), _Plan), member(item(_X, _, _), _Items) ), _Listed),
          findall([_K, _GN], member(group(_, _K, _GN), _Plan), _Announced),
          qsn3d_grammar:narrative_sentences(_Facts, _Options, _Sentences),
          aggregate_all(count, member(there_is(_, _, _, _), _Sentences), _Subjects),
          aggregate_all(sum(_L), ( member(has(_, _Is), _Sentences), length(_Is, _L) ), _ListedCount),
          qsn3d_grammar:narrative(_Facts, _Options, _Text),
          (   qsn3d_parsing:parse_narrative(_Text, _Stated),
              qsn3d_agreement:agrees_with_facts(_Stated, _Facts)
          ->  _Agrees = yes
          ;   _Agrees = no
          ),
          _Result = _{saliency: _Saliency, observed: _Observed, listed: _Listed, announced: _Announced,
                      subjects: _Subjects, listed_count: _ListedCount, text: _Text, agrees: _Agrees}
        ),
        Results)
"""


@st.composite
def scenes(draw: st.DrawFn) -> dict:
    """Random facts: objects, labels, close objects with intrinsic relations of the oriented ones,
    the parents stated or not, the sizes given or not, and the starting object of A and of B."""
    n = draw(st.integers(2, 7))
    ids = [f"object_{i}r" for i in range(n)]
    categories = {obj: draw(st.sampled_from(CATEGORIES)) for obj in ids}
    facts: list[str] = []
    stated_parents = {c for c in CHAIRS if draw(st.booleans())}  # Table 2's form
    facts += [f"is_categorized({c}, chair)." for c in sorted(stated_parents)]
    object_parents: set[str] = set()  # Table 7's form
    sized = draw(st.booleans())
    for i, obj in enumerate(ids):
        facts.append(f"is_categorized({obj}, '{categories[obj]}').")
        if categories[obj] in CHAIRS and draw(st.integers(0, 3)) == 0:
            facts.append(f"is_categorized({obj}, chair).")
            object_parents.add(obj)
        facts += [f"location_wrt_observer({obj}, {draw(st.sampled_from(LOCATIONS))}).",
                  f"distance_wrt_observer({obj}, {draw(st.sampled_from(DISTANCES))})."]
        oriented = draw(st.booleans())
        for j, other in enumerate(ids):
            if j != i and draw(st.integers(0, 2)) > 0:
                facts.append(f"close_object({obj}, {other}).")
                if oriented and draw(st.integers(0, 5)) > 0:
                    facts.append(f"location_wrt_close_object({obj}, {other}, {draw(st.sampled_from(INTRINSIC))}).")
        facts.append(f"is_oriented(yes, {obj}, {draw(st.sampled_from(DIRECTIONS))})." if oriented
                     else f"is_oriented(no, {obj}, none).")
        if sized:
            facts.append(f"object_volume({obj}, {draw(st.floats(0.01, 1.0)):.4f}).")
    return {"text": "\n".join(facts), "ids": ids, "categories": categories,
            "stated_parents": stated_parents, "object_parents": object_parents,
            "starts": [draw(st.sampled_from(ids)), draw(st.sampled_from(ids))]}


def has_stated_parent(scene: dict, obj: str, parent: str) -> bool:
    category = scene["categories"][obj]
    return parent == "chair" and (category in scene["stated_parents"] or obj in scene["object_parents"])


@settings(max_examples=120, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(scenes())
def test_every_object_once_no_unstated_group_parses_back(scene: dict) -> None:
    start_a, start_b = scene["starts"]
    answer = prolog.query_once(GOAL, Text=scene["text"], StartA=start_a, StartB=start_b)
    assert answer is not None
    context = json.dumps({"facts": scene["text"].splitlines(), "starts": scene["starts"]}, indent=1)
    for noun, *members in answer["Groups"]:
        assert len(members) >= 2
        same = {scene["categories"][m] for m in members} == {noun}
        assert same or all(has_stated_parent(scene, m, noun) for m in members), context
    group_nouns = {noun for noun, *_ in answer["Groups"]}
    for result in answer["Results"]:
        told = f"{context}\n{result['text']}"
        mentioned = list(result["observed"]) + list(result["listed"])
        assert sorted(mentioned) == sorted(scene["ids"]), told  # each object exactly once
        assert result["subjects"] + result["listed_count"] == len(scene["ids"]), told
        assert all(noun in group_nouns for _, noun in result["announced"]), told
        assert ("there are" in result["text"].lower()) == bool(result["announced"]), told
        assert result["agrees"] == "yes", told
