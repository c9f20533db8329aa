"""Median time of a diff of two 8-object scenes and of five English questions (kb/reasoning.py)."""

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
             "Which objects are in the foreground?", "What changed between scenes before and after?"]


def median_ms(function, repeat: int = 30) -> float:
    function()                                            # load the knowledge base, warm caches
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append((time.perf_counter() - start) * 1000)
    return statistics.median(times)


def main() -> None:
    stored = {"before": BEFORE, "after": AFTER}
    diff_ms = median_ms(lambda: reasoning.diff(BEFORE, AFTER))
    ask_ms = median_ms(lambda: [reasoning.ask(q, BEFORE, stored) for q in QUESTIONS])
    print(f"diff of two 8-object scenes: {diff_ms:.2f} ms (median)")
    print(f"5 questions: {ask_ms:.2f} ms (median, {ask_ms / len(QUESTIONS):.2f} ms per question)")


if __name__ == "__main__":
    main()
