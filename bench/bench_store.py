"""Start-up time of the scene store with 10,000 stored scenes (target: under 5 s).

    .venv/bin/python bench/bench_store.py [--scenes 10000]
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from qsn3d.server.store import SceneStore  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=10_000)
    args = parser.parse_args()
    scene = json.loads((ROOT / "scenes" / "living-room.json").read_text())
    with tempfile.TemporaryDirectory(prefix="qsn3d-bench-store-") as directory:
        store = SceneStore.open(directory)
        scenes = []
        for n in range(args.scenes):
            variant = copy.deepcopy(scene)
            variant["objects"][3]["centre"][0] = n / args.scenes
            variant["tags"] = [f"batch{n // 1000}"]
            scenes.append(variant)
        started = time.perf_counter()
        for start in range(0, len(scenes), 1000):
            store.add_many(scenes[start:start + 1000])
        written = time.perf_counter() - started
        store.close()
        size = sum(f.stat().st_size for f in Path(directory).iterdir())
        started = time.perf_counter()
        reopened = SceneStore.open(directory)
        opened = time.perf_counter() - started
        assert len(reopened) == args.scenes and not reopened.report.dropped
        single = time.perf_counter()
        for _ in range(200):
            reopened.add(scene)
        per_write = (time.perf_counter() - single) / 200
        reopened.close()
    print(f"store: {args.scenes} scenes written in {written:.2f} s (batches of 1000), {size / 1e6:.1f} MB on disk")
    print(f"store: start-up with {args.scenes} scenes: {opened:.2f} s (target < 5 s) "
          f"{'OK' if opened < 5 else 'TOO SLOW'}")
    print(f"store: one acknowledged write (own transaction, fsync): {per_write * 1000:.2f} ms")
    return 0 if opened < 5 else 1


if __name__ == "__main__":
    sys.exit(main())
