"""Throughput and latency of the HTTP service (a real `qsn3d serve` on 127.0.0.1, a subprocess).

    .venv/bin/python bench/bench_service.py [--clients 16] [--describes 5000] [--posts 1000]
    .venv/bin/python bench/bench_service.py --workers 1,2,4 [--clients 16] [--asks 600] [--rounds 2] [--store URL]
        [--baseline DIR]

Targets: GET /scenes/{id}/describe >= 500 requests/s with 16 concurrent clients and p99 < 50 ms;
POST /scenes (scene JSON) >= 200/s.  With ``--workers``: the throughput of describe and of uncached
``POST /ask`` of ``qsn3d serve --workers N`` for each N, the servers measured in turn, round after
round (the machine is shared: the rounds show the noise); target: 2 workers >= 1.3x the ask
throughput of 1.  Each measurement also says how many cores the server's processes and the client
used (from /proc) and how idle the machine was: on a machine that other work keeps busy, the
kernel's fair share per session (autogroup) gives the bench one share however many workers it
runs, and the ratio says nothing about scaling.  ``POST /ask`` is never cached by the service.
The client is a small asyncio HTTP/1.1 keep-alive client (one connection per simulated client,
about 0.4 ms of CPU a request), so that the figures measure the server, not httpx.  ``--baseline DIR``
(another checkout, e.g. ``git worktree add /tmp/base HEAD~3``) also serves that tree's code, measured
in turn with this one's, round after round: before and after, side by side on the same machine.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HOST = "127.0.0.1"        # loopback only
TOKEN = ""                # sent when set (the scaling runs serve with a token file, as a fleet would)


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind((HOST, 0))
        return sock.getsockname()[1]


class Connection:
    def __init__(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        self.reader, self.writer = reader, writer

    @classmethod
    async def open(cls, port: int) -> Connection:
        return cls(*await asyncio.open_connection(HOST, port))

    async def request(self, method: str, path: str, body: bytes = b"", content_type: str = "application/json"
                      ) -> tuple[int, bytes]:
        head = f"{method} {path} HTTP/1.1\r\nHost: {HOST}\r\n"
        if TOKEN:
            head += f"Authorization: Bearer {TOKEN}\r\n"
        if body or method == "POST":
            head += f"Content-Type: {content_type}\r\nContent-Length: {len(body)}\r\n"
        self.writer.write(head.encode() + b"\r\n" + body)
        await self.writer.drain()
        header = await self.reader.readuntil(b"\r\n\r\n")
        lines = header.decode("latin-1").split("\r\n")
        status = int(lines[0].split()[1])
        length = next(int(line.split(":", 1)[1]) for line in lines if line.lower().startswith("content-length:"))
        return status, await self.reader.readexactly(length)

    def close(self) -> None:
        self.writer.close()


async def load(port: int, clients: int, total: int, make: object) -> tuple[float, list[float], list[bytes]]:
    """``total`` requests from ``clients`` concurrent connections; (seconds, latencies, bodies)."""
    connections = [await Connection.open(port) for _ in range(clients)]
    latencies: list[float] = []
    bodies: list[bytes] = []
    counter = iter(range(total))

    async def client(connection: Connection) -> None:
        for n in counter:
            method, path, body = make(n)
            started = time.perf_counter()
            status, payload = await connection.request(method, path, body)
            latencies.append(time.perf_counter() - started)
            if status >= 300:
                raise RuntimeError(f"{method} {path}: {status} {payload[:200]!r}")
            bodies.append(payload)

    started = time.perf_counter()
    await asyncio.gather(*(client(c) for c in connections))
    elapsed = time.perf_counter() - started
    for connection in connections:
        connection.close()
    return elapsed, latencies, bodies


def percentile(values: list[float], share: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(share * len(ordered)))]


def report(name: str, total: int, elapsed: float, latencies: list[float]) -> float:
    rate = total / elapsed
    p50, p99, worst = (1000 * percentile(latencies, 0.5), 1000 * percentile(latencies, 0.99), 1000 * max(latencies))
    print(f"{name}: {total} requests in {elapsed:.2f} s = {rate:.0f}/s; "
          f"latency p50 {p50:.1f} ms, p99 {p99:.1f} ms, max {worst:.1f} ms")
    return rate


def tree_cpu_seconds(pid: int) -> float:
    """CPU seconds (user + system) used so far by process ``pid`` and all its descendants."""
    total, pending, seen = 0.0, [pid], set()
    tick = os.sysconf("SC_CLK_TCK")
    while pending:
        current = pending.pop()
        if current in seen:
            continue
        seen.add(current)
        try:
            fields = Path(f"/proc/{current}/stat").read_text().rsplit(")", 1)[1].split()
            total += (int(fields[11]) + int(fields[12])) / tick
            for task in os.listdir(f"/proc/{current}/task"):
                pending += [int(c) for c in Path(f"/proc/{current}/task/{task}/children").read_text().split()]
        except (FileNotFoundError, ProcessLookupError):
            pass
    return total


def machine_idle() -> tuple[float, float]:
    """(idle, total) jiffies of all cores so far (/proc/stat), to tell how idle the machine was."""
    fields = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    return float(fields[3] + fields[4]), float(sum(fields[:8]))


def measured(port: int, pid: int, clients: int, total: int, make: object) -> tuple[float, list[float], str]:
    """``load`` with what it cost: (seconds, latencies, 'server X cores (W ms a request), client Y cores,
    machine Z % idle')."""
    server_before, client_before = tree_cpu_seconds(pid), time.process_time()
    idle_before, all_before = machine_idle()
    elapsed, latencies, _ = asyncio.run(load(port, clients, total, make))
    server = (tree_cpu_seconds(pid) - server_before) / elapsed
    client = (time.process_time() - client_before) / elapsed
    idle_after, all_after = machine_idle()
    idle = (idle_after - idle_before) / max(1.0, all_after - all_before)
    per_request = 1000 * server * elapsed / total
    return elapsed, latencies, (f"server {server:.2f} cores ({per_request:.2f} ms CPU a request), client {client:.2f} "
                                f"cores, machine {100 * idle:.0f} % idle")


def tree_environment(tree: Path, shim: Path) -> dict[str, str]:
    """The environment that runs ``tree``'s code with this virtualenv: ``shim/qsn3d/{kb,server,perception}``
    link to the tree's folders, first on PYTHONPATH (before the editable install of this checkout)."""
    package = shim / "qsn3d"
    package.mkdir(parents=True, exist_ok=True)
    for folder in ("kb", "server", "perception"):
        link = package / folder
        if not link.exists():
            link.symlink_to(tree / folder)
    return {**os.environ, "PYTHONPATH": os.pathsep.join([str(shim), str(tree), os.environ.get("PYTHONPATH", "")])}


def start_server(data: str, *args: str, tree: Path = ROOT, env: dict[str, str] | None = None
                 ) -> tuple[subprocess.Popen[bytes], int]:
    port = free_port()
    server = subprocess.Popen([sys.executable, "-m", "qsn3d.server.cli", "serve", "--host", HOST,
                               "--port", str(port), "--data", data, *args], cwd=tree, env=env)
    deadline = time.monotonic() + 90
    while True:
        try:
            socket.create_connection((HOST, port), timeout=1).close()
            return server, port
        except OSError:
            if time.monotonic() > deadline or server.poll() is not None:
                server.terminate()
                raise RuntimeError("the server did not start") from None
            time.sleep(0.1)


ASK_GOALS = ["location_wrt_observer(O, L), is_categorized(O, C)", "close_object(A, B)",
             "distance_wrt_observer(O, D)", "is_oriented(yes, O, F)"]
ASK_QUESTIONS = ["where is the stool?", "what is on the left?", "is the bin in the foreground?"]


def scaling(args: argparse.Namespace, scene: dict[str, object]) -> int:
    """Describe and uncached ask throughput of ``--workers N`` for each N, servers measured in turn."""
    global TOKEN
    counts = [int(n) for n in args.workers.split(",")]
    TOKEN = "bench-token-0123456789abcdef"
    trees = [("", ROOT)] + ([("baseline ", Path(args.baseline).resolve())] if args.baseline else [])
    keys = [(label, n) for label, _ in trees for n in counts]
    rates: dict[tuple[str, int], list[float]] = {key: [] for key in keys}
    idle_shares: list[float] = []
    with tempfile.TemporaryDirectory(prefix="qsn3d-bench-workers-") as directory:
        tokens = Path(directory) / "tokens"
        tokens.write_text(f"{TOKEN} write\n")
        tokens.chmod(0o600)
        servers = {}
        for label, tree in trees:
            env = tree_environment(tree, Path(directory) / "shim") if tree != ROOT else None
            data = args.store or str(Path(directory) / f"data{len(servers)}")
            for n in counts:
                servers[(label, n)] = start_server(data, "--workers", str(n), "--token-file", str(tokens),
                                                   tree=tree, env=env)
        try:
            ids: dict[str, list[str]] = {}
            for label, _ in trees:
                port = servers[(label, counts[0])][1]
                bodies = asyncio.run(load(port, 1, 8, lambda n: ("POST", "/scenes", json.dumps(scene).encode())))[2]
                ids[label] = [json.loads(body)["id"] for body in bodies]

            def describe_of(label: str) -> object:
                def describe(n: int) -> tuple[str, str, bytes]:
                    saliency = ("both", "size", "proximity")[n % 3]
                    return "GET", f"/scenes/{ids[label][n % len(ids[label])]}/describe?saliency={saliency}", b""
                return describe

            def ask_of(label: str) -> object:
                def ask(n: int) -> tuple[str, str, bytes]:
                    scene_id = ids[label][n % len(ids[label])]
                    if n % 2:
                        body = {"query": ASK_GOALS[n % len(ASK_GOALS)], "scene": scene_id}
                    else:
                        body = {"question": ASK_QUESTIONS[n % len(ASK_QUESTIONS)], "scene": scene_id}
                    return "POST", "/ask", json.dumps(body).encode()
                return ask

            for label, n in keys:    # warm every worker: Prolog engines, the grammar, the caches
                for _ in range(2):
                    asyncio.run(load(servers[(label, n)][1], args.clients, 40 * n, ask_of(label)))
                    asyncio.run(load(servers[(label, n)][1], args.clients, len(ids[label]) * 3 * n,
                                     describe_of(label)))
            for round_number in range(1, args.rounds + 1):
                before = machine_idle()         # how idle the machine is with the bench quiet
                time.sleep(1.0)
                after = machine_idle()
                idle_shares.append((after[0] - before[0]) / max(1.0, after[1] - before[1]))
                print(f"round {round_number}: the machine is {100 * idle_shares[-1]:.0f} % idle with the bench quiet")
                # Alternate the order, so that neither count is always measured first after a pause.
                for label, n in (keys if round_number % 2 else keys[::-1]):
                    server, port = servers[(label, n)]
                    if args.describes:
                        elapsed, latencies, cost = measured(port, server.pid, args.clients, args.describes,
                                                            describe_of(label))
                        report(f"round {round_number}, {label}{n} worker(s): GET describe (cached, {args.clients} "
                               f"clients; {cost})", args.describes, elapsed, latencies)
                    elapsed, latencies, cost = measured(port, server.pid, args.clients, args.asks, ask_of(label))
                    rates[(label, n)].append(report(
                        f"round {round_number}, {label}{n} worker(s): POST /ask (uncached, half goals, half questions, "
                        f"{args.clients} clients; {cost})", args.asks, elapsed, latencies))
        finally:
            for server, _ in servers.values():
                server.terminate()
                server.wait(timeout=30)
    best = {key: max(values) for key, values in rates.items()}
    median = {key: statistics.median(values) for key, values in rates.items()}
    for label, n in keys:
        first = (label, counts[0])
        print(f"{label}POST /ask with {n} worker(s): best {best[(label, n)]:.0f}/s "
              f"({best[(label, n)] / best[first]:.2f}x of {counts[0]}), median {median[(label, n)]:.0f}/s "
              f"({median[(label, n)] / median[first]:.2f}x)")
    print(f"the machine with the bench quiet: {', '.join(f'{100 * share:.0f}' for share in idle_shares)} % idle")
    if statistics.median(idle_shares) < 0.8:
        print(f"note: the machine was only {100 * statistics.median(idle_shares):.0f} % idle with the bench quiet "
              "(median): other work took the cores, so these ratios do not measure how the workers scale")
    if ("", 1) in best and ("", 2) in best:
        ok = best[("", 2)] >= 1.3 * best[("", 1)]
        print(f"target (2 workers >= 1.3x the ask throughput of 1): {'met' if ok else 'NOT met'}")
        return 0 if ok else 1
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clients", type=int, default=16)
    parser.add_argument("--describes", type=int, default=5000)
    parser.add_argument("--posts", type=int, default=1000)
    parser.add_argument("--workers", metavar="N,N,...", default=None,
                        help="measure describe and ask throughput of `serve --workers N` for each N instead")
    parser.add_argument("--asks", type=int, default=600, help="POST /ask requests a measurement (with --workers)")
    parser.add_argument("--rounds", type=int, default=2, help="rounds over the servers (with --workers)")
    parser.add_argument("--store", metavar="URL", default=None,
                        help="with --workers: serve this store (e.g. a postgresql:// URL) instead of a fresh directory")
    parser.add_argument("--baseline", metavar="DIR", default=None,
                        help="with --workers: also measure the code of this checkout, in turn with this one's")
    args = parser.parse_args()
    scene = json.loads((ROOT / "scenes" / "living-room.json").read_text())
    if args.workers:
        return scaling(args, scene)
    with tempfile.TemporaryDirectory(prefix="qsn3d-bench-service-") as data:
        port = free_port()
        server = subprocess.Popen([sys.executable, "-m", "qsn3d.server.cli", "serve", "--host", HOST,
                                   "--port", str(port), "--data", data], cwd=ROOT)
        try:
            deadline = time.monotonic() + 60
            while True:
                try:
                    socket.create_connection((HOST, port), timeout=1).close()
                    break
                except OSError:
                    if time.monotonic() > deadline or server.poll() is not None:
                        raise RuntimeError("the server did not start") from None
                    time.sleep(0.1)

            def post(n: int) -> tuple[str, str, bytes]:
                variant = json.loads(json.dumps(scene))
                variant["objects"][3]["centre"][0] = n / 1000     # every scene a little different
                return "POST", "/scenes", json.dumps(variant).encode()

            asyncio.run(load(port, 1, 5, post))          # warm up: Prolog engines, the grammar
            elapsed, latencies, bodies = asyncio.run(load(port, args.clients, args.posts, post))
            post_rate = report(f"POST /scenes (scene JSON, {args.clients} clients)", args.posts, elapsed, latencies)
            ids = [json.loads(body)["id"] for body in bodies]
            saliencies = ["both", "size", "proximity"]

            def describe(n: int) -> tuple[str, str, bytes]:
                return "GET", f"/scenes/{ids[n % len(ids)]}/describe?saliency={saliencies[n % 3]}", b""

            asyncio.run(load(port, args.clients, len(ids) * 3, describe))    # fill the cache once
            elapsed, latencies, _ = asyncio.run(load(port, args.clients, args.describes, describe))
            describe_rate = report(f"GET /scenes/{{id}}/describe (cached, {args.clients} clients)", args.describes,
                                   elapsed, latencies)
            p99 = percentile(latencies, 0.99)
        finally:
            server.terminate()
            server.wait(timeout=20)
    ok = describe_rate >= 500 and p99 < 0.05 and post_rate >= 200
    print(f"targets (describe >= 500/s, p99 < 50 ms; POST >= 200/s): {'met' if ok else 'NOT met'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
