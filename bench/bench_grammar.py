"""Benchmark of the G(QSn3D) grammar (issue 3): median milliseconds, in-process through kb.prolog.

- generating both narratives (A and B) for a stored scene of 10 objects: the scene's facts are
  derived once and kept in Prolog as a term (a ``janus.Term``), as a stored scene is; each
  repetition is one query that indexes the facts and generates both narratives (target < 1 ms);
- the same from the scene JSON, facts derived by the model in the same query (for reference);
- parsing a 5-sentence narrative (scene 1 B of the paper) into facts (target < 2 ms).

Each row gives the median wall-clock and CPU milliseconds per call (CPU time is what a busy
machine leaves alone). Run: ``.venv/bin/python bench/bench_grammar.py [--repeat N]``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from qsn3d.kb import narrative, prolog  # noqa: E402

# Scene 1 B of the paper: five sentences.
FIVE_SENTENCES = (
    "In the foreground, there is a stool in the centre. There is a rubbish bin on the left. "
    "In the background there are two chairs. There is an office chair (oriented to the front). "
    "The office chair has an armchair on the right."
)

CATEGORIES = [
    ("armChair", [0.8, 0.9, 0.8], True),
    ("officeChair", [0.6, 1.0, 0.6], True),
    ("stool", [0.36, 0.46, 0.36], False),
    ("rubbishBin", [0.3, 0.35, 0.3], False),
    ("white-chair", [0.5, 0.9, 0.5], True),
    ("white-table", [0.8, 0.75, 0.8], False),
    ("wooden-chair", [0.45, 0.9, 0.45], True),
]


def ten_object_scene() -> dict:
    """A fixed living room of 10 objects spread over 1.2-4.5 m in front of the observer."""
    objects = []
    for i in range(10):
        category, size, oriented = CATEGORIES[i % len(CATEGORIES)]
        angle = math.radians(55 + 7 * i)  # from the observer's left to the right
        depth = 1.2 + 0.35 * i
        x, z = -depth * math.cos(angle) / math.sin(angle), depth
        facing = [math.sin(i), 0.0, -math.cos(i)] if oriented else None
        objects.append({"id": f"o{i}", "category": category, "centre": [round(x, 3), 0.5, z],
                        "size": size, "facing": facing})
    return {"id": "bench-10", "objects": objects}


def median_ms(action: Callable[[], object], repeat: int) -> tuple[float, float]:
    """(wall, CPU) milliseconds per call, medians: CPU time is what contention leaves alone."""
    for _ in range(min(50, repeat)):  # warm up: janus caches each goal string
        action()
    wall, cpu = [], []
    for _ in range(repeat):
        start, start_cpu = time.perf_counter(), time.process_time()
        action()
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    return statistics.median(wall) * 1000.0, statistics.median(cpu) * 1000.0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=2000)
    args = parser.parse_args(argv)

    scene = ten_object_scene()
    stored = prolog.query_once(
        "qsn3d_model:scene_json_facts(Scene, _{}, _Facts), Stored = prolog(facts(_Facts))", Scene=scene
    )["Stored"]
    options = {"saliency": "both", "style": "paper", "starts": []}

    def both_from_stored() -> object:
        return prolog.query_once(
            "Stored = facts(_Facts), qsn3d_grammar:scene_narratives(_Facts, Options, Result)",
            Stored=stored,
            Options=options,
        )

    texts = both_from_stored()["Result"]
    rows = [
        ("generate A and B, stored 10-object scene", median_ms(both_from_stored, args.repeat), "< 1 ms"),
        ("generate A and B from scene JSON (with model)",
         median_ms(lambda: narrative.narratives(scene), max(200, args.repeat // 4)), "reference"),
        ("parse a 5-sentence narrative", median_ms(lambda: narrative.parse(FIVE_SENTENCES), args.repeat),
         "< 2 ms"),
        ("empty query (janus round trip)", median_ms(lambda: prolog.query_once("true"), args.repeat),
         "floor"),
    ]
    print(f"narrative A: {texts['A']['text']}")
    print(f"narrative B: {texts['B']['text']}")
    print(f"{'median per call':48} {'wall ms':>8} {'CPU ms':>8}  target")
    for name, (wall, cpu), target in rows:
        print(f"{name:48} {wall:8.3f} {cpu:8.3f}  {target}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
