"""Median time of a diff of two 8-object scenes, and of English questions about a 10-object scene with 20
stored scenes (kb/reasoning.py; target: a question's median under 5 ms)."""

from __future__ import annotations

import copy
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from qsn3d.kb import reasoning  # noqa: E402

CATEGORIES = ["armChair", "officeChair", "stool", "rubbishBin", "stool", "white-table", "wooden-chair", "stool"]
BEFORE = {"id": "before", "objects": [
    {"id": f"object_{i}", "category": category, "centre": [-2.0 + 0.55 * i, 0.5, 1.5 + 0.4 * (i % 4)],
     "size": [0.5, 0.8, 0.5], "facing": [0.0, 0.0, -1.0] if "hair" in category else None}
    for i, category in enumerate(CATEGORIES)]}
AFTER = copy.deepcopy(BEFORE)
AFTER["objects"][2]["centre"] = [1.5, 0.5, 3.5]          # a stool moved
AFTER["objects"][1]["facing"] = [1.0, 0.0, 0.0]          # the office chair turned
del AFTER["objects"][3]                                   # the bin taken away
QUESTIONS = ["Where is the stool?", "What is left of the armchair?", "How many chairs are there?",
             "Which objects are in the foreground?", "What changed between scenes s1 and s2?"]


def median_ms(function, repeat: int = 30) -> float:
    function()                                            # load the knowledge base, warm caches
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append((time.perf_counter() - start) * 1000)
    return statistics.median(times)


TEN = {"id": "ten", "objects": [
    {"id": f"object_{i}", "category": category, "centre": [-2.0 + 0.45 * i, 0.5, 1.2 + 0.5 * (i % 5)],
     "size": [0.5, 0.8, 0.5], "facing": [0.0, 0.0, -1.0] if "hair" in category else None}
    for i, category in enumerate(CATEGORIES + ["table", "armChair"])]}
HISTORY = {}
for number in range(20):                                  # 20 stored scenes of the same room
    stored_scene = copy.deepcopy(TEN)
    stored_scene["id"] = f"s{number + 1}"
    stored_scene["objects"][number % 10]["centre"][0] += 0.1 * number
    HISTORY[stored_scene["id"]] = stored_scene
EVERYDAY = ["where is the stool?", "what's near the table?", "which chair is nearest to me?",
            "is there a lamp?", "how many chairs are there on the left?", "which way is the armchair facing?",
            "what's the largest thing here?", "is the bin behind the table?", "what has changed?",
            "did anything move?", "where did the stool use to be?", "how do I put the room back?"]


def main() -> None:
    stored = {"s1": BEFORE, "s2": AFTER}
    diff_ms = median_ms(lambda: reasoning.diff(BEFORE, AFTER))
    ask_ms = median_ms(lambda: [reasoning.ask(q, BEFORE, stored) for q in QUESTIONS])
    print(f"diff of two 8-object scenes: {diff_ms:.2f} ms (median)")
    print(f"5 questions: {ask_ms:.2f} ms (median, {ask_ms / len(QUESTIONS):.2f} ms per question)")
    latest = HISTORY["s20"]
    per_question = {q: median_ms(lambda q=q: reasoning.ask(q, latest, HISTORY), repeat=15) for q in EVERYDAY}
    median = statistics.median(per_question.values())
    slowest = max(per_question, key=per_question.get)
    history = statistics.median(per_question[q] for q in EVERYDAY[-4:])
    print(f"{len(EVERYDAY)} everyday questions, 10-object scene, 20 stored scenes: median {median:.2f} ms a question "
          f"(slowest {per_question[slowest]:.2f} ms: {slowest!r}; about changes {history:.2f} ms); "
          f"target < 5 ms: {'met' if median < 5 else 'NOT met'}")


if __name__ == "__main__":
    main()
