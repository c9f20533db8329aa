"""Throughput and latency of the HTTP service (a real `qsn3d serve` on 127.0.0.1, a subprocess).

    .venv/bin/python bench/bench_service.py [--clients 16] [--describes 5000] [--posts 1000]

Targets: GET /scenes/{id}/describe >= 500 requests/s with 16 concurrent clients and p99 < 50 ms;
POST /scenes (scene JSON) >= 200/s.  The client is a small asyncio HTTP/1.1 keep-alive client
(one connection per simulated client), so that the figures measure the server, not httpx.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HOST = "127.0.0.1"        # loopback only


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


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clients", type=int, default=16)
    parser.add_argument("--describes", type=int, default=5000)
    parser.add_argument("--posts", type=int, default=1000)
    args = parser.parse_args()
    scene = json.loads((ROOT / "scenes" / "living-room.json").read_text())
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
