"""Benchmark: what a Prolog goal costs on the ``POST /ask`` path, in process (no HTTP, no network): the
service's :meth:`SceneService.ask` of a goal about a stored scene (its facts remembered by the sandbox), and
of that the part that makes sure the active model's size ranges are the knowledge base's
(``Models.state_active_ranges``, server/teaching.py), each the median over rounds of the mean per call, wall
and CPU time.

    .venv/bin/python bench/bench_ask_goal.py [--calls 2000] [--rounds 5]
    PYTHONPATH=DIR .venv/bin/python bench/bench_ask_goal.py     # the code under DIR/qsn3d (an older commit)

The store is a temporary SQLite one with scenes/living-room.json; the model is the bundled one, active by
default. Loops are bounded (``--calls`` x ``--rounds``).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "scenes" / "living-room.json"
GOAL = "is_categorized(O, officeChair)"


def per_call_us(work: Callable[[], object], calls: int, rounds: int) -> tuple[float, float]:
    """Microseconds a call of ``work``, wall and CPU (this process's: less disturbed by others' load on a
    shared machine): the median over ``rounds`` of each round's mean of ``calls`` calls."""
    walls, cpus = [], []
    for _ in range(rounds):
        start, start_cpu = time.perf_counter(), time.process_time()
        for _ in range(calls):
            work()
        walls.append(1e6 * (time.perf_counter() - start) / calls)
        cpus.append(1e6 * (time.process_time() - start_cpu) / calls)
    return statistics.median(walls), statistics.median(cpus)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=2000, help="calls a round (default 2000)")
    parser.add_argument("--rounds", type=int, default=5, help="rounds (default 5)")
    args = parser.parse_args()
    if not 1 <= args.calls <= 100_000 or not 1 <= args.rounds <= 50:
        print("bench_ask_goal: --calls in 1..100000 and --rounds in 1..50", file=sys.stderr)
        return 2
    from qsn3d.server import service as service_module
    from qsn3d.server.schemas import AskRequest
    from qsn3d.server.service import SceneService
    from qsn3d.server.store import SceneStore

    with tempfile.TemporaryDirectory(prefix="qsn3d-bench-ask-") as directory:
        store = SceneStore.open(Path(directory) / "data")
        try:
            service = SceneService(store)
            identifier = service.add_json(json.loads(SCENE.read_text(encoding="utf-8"))).id
            request = AskRequest(query=GOAL, scene=identifier)
            first = time.perf_counter()
            answer = service.ask(request)     # the first goal: perception imported, the ranges stated
            first_ms = 1000 * (time.perf_counter() - first)
            assert answer.bindings == [{"O": "office_chair"}], answer   # type: ignore[union-attr]
            ranges_us = per_call_us(service.models.state_active_ranges, args.calls, args.rounds)
            ask_us = per_call_us(lambda: service.ask(request), args.calls, args.rounds)
        finally:
            store.close()
    print(f"bench_ask_goal: {Path(service_module.__file__).resolve().parent.parent}, {args.rounds} rounds of "
          f"{args.calls} calls; load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(f"  first goal (imports, ranges stated)   {first_ms:9.1f} ms wall")
    print(f"  {'a call (us)':<36} {'wall':>9} {'CPU':>9}")
    print(f"  {'state_active_ranges':<36} {ranges_us[0]:9.1f} {ranges_us[1]:9.1f}")
    print(f"  {'ask, a goal about a stored scene':<36} {ask_us[0]:9.1f} {ask_us[1]:9.1f}   ({GOAL})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
