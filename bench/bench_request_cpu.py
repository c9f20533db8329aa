"""Where the CPU of one request goes in one worker: per thread (from /proc) and, in the threads that call
Prolog, the thread CPU inside each janus call (Prolog runs there without the GIL).

    .venv/bin/python bench/bench_request_cpu.py [ask|goal|question|list] [REQUESTS]

Starts uvicorn in a child process over create_app (one worker, a token file, 8 stored scenes), sends
REQUESTS requests from 16 connections (the mix of bench_service.py --workers: half goals, half
questions), and prints ms of CPU a request: the event loop (the main thread: HTTP, middleware,
routing, JSON), the route threads (anyio's pool: the service's Python and the Prolog it calls), the
sandbox's own Prolog threads, and inside the route threads the Prolog calls by goal.  The GIL-held
share is the loop plus the route threads' Python; the rest runs in parallel with it, which is why one
worker already uses more than one core and a second worker on two cores gains little.
Measurement only: the child wraps kb/prolog.py's _call and query_all to time them.
"""

from __future__ import annotations

import asyncio
import json
import os
import signal
import socket
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_service as bench  # noqa: E402


def threads(pid: int) -> dict[int, tuple[str, float]]:
    """Thread id -> (name, CPU seconds so far) of process ``pid``."""
    tick = os.sysconf("SC_CLK_TCK")
    found = {}
    for task in os.listdir(f"/proc/{pid}/task"):
        try:
            stat = Path(f"/proc/{pid}/task/{task}/stat").read_text()
        except FileNotFoundError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        found[int(task)] = (stat[stat.index("(") + 1:stat.rindex(")")], (int(fields[11]) + int(fields[12])) / tick)
    return found


def serve(data: str, port: int, tokens: str, out: str) -> None:
    """The child: the service with its Prolog calls timed; SIGUSR2 starts counting, SIGUSR1 writes."""
    import uvicorn
    from qsn3d.kb import prolog
    from qsn3d.server import app as application

    spent: dict[str, float] = {}
    lock = threading.Lock()

    def timed(function):  # type: ignore[no-untyped-def]
        def call(*args, **kwargs):  # type: ignore[no-untyped-def]
            started = time.thread_time()
            try:
                return function(*args, **kwargs)
            finally:
                goal = str(args[1] if function is original_call else args[0]).split("(")[0][:50]
                with lock:
                    spent[goal] = spent.get(goal, 0.0) + time.thread_time() - started
        return call

    original_call = prolog._call
    prolog._call = timed(original_call)
    prolog.query_all = timed(prolog.query_all)
    app = application.create_app(data, token_file=tokens)

    def write(*_: object) -> None:
        roles = {t.native_id: t.name for t in threading.enumerate()}
        roles[os.getpid()] = "loop"
        Path(out).write_text(json.dumps({"roles": {str(k): v for k, v in roles.items()}, "spent": spent}))

    signal.signal(signal.SIGUSR1, write)
    signal.signal(signal.SIGUSR2, lambda *_: spent.clear())
    uvicorn.run(app, host=bench.HOST, port=port, log_level="warning", access_log=False)


def main() -> int:
    kind = sys.argv[1] if len(sys.argv) > 1 else "ask"
    total = int(sys.argv[2]) if len(sys.argv) > 2 else 1000
    bench.TOKEN = "bench-token-0123456789abcdef"
    scene = json.loads((bench.ROOT / "scenes" / "living-room.json").read_text())
    with tempfile.TemporaryDirectory(prefix="qsn3d-bench-cpu-") as directory:
        tokens = Path(directory) / "tokens"
        tokens.write_text(f"{bench.TOKEN} write\n")
        tokens.chmod(0o600)
        port, out = bench.free_port(), str(Path(directory) / "threads.json")
        import subprocess

        server = subprocess.Popen([sys.executable, __file__, "--serve", str(Path(directory) / "data"), str(port),
                                   str(tokens), out])
        try:
            deadline = time.monotonic() + 90
            while True:
                try:
                    socket.create_connection((bench.HOST, port), timeout=1).close()
                    break
                except OSError:
                    if time.monotonic() > deadline or server.poll() is not None:
                        raise RuntimeError("the server did not start") from None
                    time.sleep(0.1)
            bodies = asyncio.run(bench.load(port, 1, 8, lambda n: ("POST", "/scenes", json.dumps(scene).encode())))[2]
            ids = [json.loads(body)["id"] for body in bodies]

            def make(n: int) -> tuple[str, str, bytes]:
                if kind == "list":
                    return "GET", "/scenes?limit=1", b""
                if kind == "goal" or (kind == "ask" and n % 2):
                    body = {"query": bench.ASK_GOALS[n % len(bench.ASK_GOALS)], "scene": ids[n % len(ids)]}
                else:
                    body = {"question": bench.ASK_QUESTIONS[n % len(bench.ASK_QUESTIONS)], "scene": ids[n % len(ids)]}
                return "POST", "/ask", json.dumps(body).encode()

            for _ in range(2):
                asyncio.run(bench.load(port, 16, 300, make))
            server.send_signal(signal.SIGUSR2)
            time.sleep(0.3)
            before = threads(server.pid)
            elapsed, _, _ = asyncio.run(bench.load(port, 16, total, make))
            after = threads(server.pid)
            server.send_signal(signal.SIGUSR1)
            time.sleep(1.0)
            info = json.loads(Path(out).read_text())
        finally:
            server.terminate()
            server.wait(timeout=30)
    roles = {int(k): v for k, v in info["roles"].items()}
    groups: dict[str, float] = {}
    for tid, (name, cpu) in after.items():
        role = roles.get(tid)
        group = ("event loop (main thread)" if role == "loop" else "route threads (anyio)" if role and "AnyIO" in role
                 else f"other Python thread {role}" if role else "Prolog's own threads (sandbox workers, gc)")
        groups[group] = groups.get(group, 0.0) + cpu - before.get(tid, (name, 0.0))[1]
    print(f"{kind}: {total} requests in {elapsed:.2f} s = {total / elapsed:.0f}/s (one worker)")
    for group, cpu in sorted(groups.items(), key=lambda item: -item[1]):
        if cpu > 0:
            print(f"  {group:45s} {1000 * cpu / total:6.2f} ms a request")
    print(f"  {'all':45s} {1000 * sum(groups.values()) / total:6.2f} ms a request "
          f"({sum(groups.values()) / elapsed:.2f} cores)")
    for goal, seconds in sorted(info["spent"].items(), key=lambda item: -item[1]):
        print(f"    of the route threads, Prolog in {goal:40s} {1000 * seconds / total:6.2f} ms a request")
    return 0


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--serve":
        serve(*sys.argv[2:6])
        sys.exit(0)
    sys.exit(main())
