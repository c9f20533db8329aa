"""The furniture of ordinary rooms in the knowledge base (issue 17): its category rows, and its words in
narratives, parsing, questions and tidy plans."""

from __future__ import annotations

import pytest
from qsn3d.kb import narrative, reasoning
from qsn3d.kb.api import category_table
from qsn3d.perception import synth

ROOM = {
    "id": "dining-room",
    "objects": [
        {"id": "sofa", "category": "sofa", "centre": [-1.2, 0.6, 3.4], "size": [2.1, 0.85, 0.9],
         "facing": [0.0, 0.0, -1.0]},
        {"id": "table", "category": "diningTable", "centre": [0.4, 0.64, 2.6], "size": [1.6, 0.75, 0.9],
         "facing": None},
        {"id": "chair", "category": "diningChair", "centre": [0.4, 0.55, 1.9], "size": [0.45, 0.95, 0.5],
         "facing": [0.0, 0.0, 1.0]},
        {"id": "low_table", "category": "coffeeTable", "centre": [-1.2, 0.82, 2.3], "size": [1.0, 0.42, 0.6],
         "facing": None},
        {"id": "chest", "category": "cabinet", "centre": [1.5, 0.55, 3.8], "size": [0.9, 1.0, 0.45],
         "facing": None},
    ],
}


def test_every_synthesised_category_has_a_row_with_its_parent() -> None:
    table = category_table()
    assert set(synth.ALL_CATEGORIES) <= set(table)
    parents = {name: table[name]["parent"] for name in synth.ROOM_CATEGORIES}
    assert parents == {"sofa": None, "diningChair": "chair", "diningTable": "table", "coffeeTable": "table",
                       "desk": "table", "cabinet": None, "bed": None}
    assert table["diningChair"]["noun"] == "dining chair" and table["coffeeTable"]["plural"] == "coffee tables"
    assert all(table[name]["article"] == "a" for name in synth.ROOM_CATEGORIES)


def test_narratives_name_the_room_furniture_and_parse_back() -> None:
    told = narrative.narratives(ROOM)
    text = " ".join(told.values())
    for words in ("sofa", "dining table", "dining chair", "coffee table", "cabinet"):
        assert words in text, (words, text)
    for story in told.values():
        categories = {term[2] for term in narrative.parse(story)["terms"] if term[0] == "is_categorized"}
        assert categories <= {"sofa", "diningTable", "diningChair", "coffeeTable", "cabinet", "table", "chair"}
        assert "sofa" in categories


@pytest.mark.parametrize("sentence, category", [
    ("In the foreground, there is a dining chair on the left.", "diningChair"),
    ("In the background, there is a couch in the centre.", "sofa"),
    ("In the background, there is a chest of drawers on the right.", "cabinet"),
    ("In the foreground, there is a coffee table on the right.", "coffeeTable"),
    ("In the background, there is a desk on the left.", "desk"),
    ("In the background, there is a bed in the centre.", "bed"),
])
def test_the_parser_reads_the_new_nouns(sentence: str, category: str) -> None:
    terms = narrative.parse(sentence)["terms"]
    assert ["is_categorized", "object_0", category] in terms


def test_questions_about_the_room_furniture() -> None:
    assert "sofa" in reasoning.ask("where is the sofa", ROOM)["answer"]
    assert "no bed" in reasoning.ask("where is the bed", ROOM)["answer"]
    # a dining chair is a chair, a dining table and a coffee table are tables
    tables = reasoning.ask("how many tables are there", ROOM)["answer"]
    assert "two" in tables.lower() or "2" in tables, tables
    assert "one" in reasoning.ask("how many chairs are there", ROOM)["answer"].lower()
