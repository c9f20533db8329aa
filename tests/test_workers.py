"""`qsn3d serve --workers N`: several uvicorn worker processes over one store, each following it
(server/store.py's refresh) before it answers; every test runs over both back ends, a SQLite directory and
a database on a real PostgreSQL server (tests/postgres_support.py). Over real HTTP on loopback; loops
bounded in count and time."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from tests.support import ROOT, Server

SCENE = json.loads((ROOT / "scenes" / "living-room.json").read_text())
WRITE = "worker-test-write-token-0123"
READ = "worker-test-read-token-01234"
FRESH = 24          # fresh connections per check: the kernel hands them to either worker


def workers_of(server: Server) -> list[int]:
    """The pids of the uvicorn workers (multiprocessing's spawned children) of the server."""
    pid = server.process.pid
    children = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    return [int(child) for child in children
            if b"spawn_main" in Path(f"/proc/{child}/cmdline").read_bytes()]


def wait_for_workers(server: Server, count: int, timeout: float = 60) -> list[int]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        pids = workers_of(server)
        if len(pids) == count and all(fresh(server, "GET", "/health").status_code == 200 for _ in range(count * 4)):
            return pids
        time.sleep(0.2)
    raise AssertionError(f"the server did not run {count} workers: {server.log.read_text()}")


def fresh(server: Server, method: str, path: str, token: str = WRITE, **extra: object) -> httpx.Response:
    """One request on a connection of its own."""
    with httpx.Client(base_url=server.url, timeout=30) as client:
        return client.request(method, path, headers={"Authorization": f"Bearer {token}"}, **extra)  # type: ignore[arg-type]


def store_args(request: pytest.FixtureRequest, kind: str) -> tuple[str, ...]:
    """The options of `serve` for a fresh store of ``kind``: none for SQLite (the server's data
    directory), ``--store URL`` of a new database for PostgreSQL."""
    return () if kind == "sqlite" else ("--store", request.getfixturevalue("postgres").database())


def token_file(directory: Path) -> Path:
    path = directory / "tokens"
    path.write_text(f"{WRITE} write\n{READ} read\n")
    path.chmod(0o600)
    return path


@pytest.fixture(scope="module", params=["sqlite", "postgresql"])
def two(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    directory = tmp_path_factory.mktemp("workers")
    running = Server(directory / "data", "--token-file", str(token_file(directory)), "--workers", "2",
                     *store_args(request, request.param), host="127.0.0.2")
    try:
        wait_for_workers(running, 2)
        yield running
    finally:
        running.stop()


def test_every_worker_sees_a_stored_scene_and_its_delete_at_once(two: Server) -> None:
    for _ in range(3):
        created = fresh(two, "POST", "/scenes", json=SCENE)
        assert created.status_code == 201
        identifier = created.json()["id"]
        answers = [fresh(two, "GET", f"/scenes/{identifier}/describe", READ) for _ in range(FRESH)]
        assert [a.status_code for a in answers] == [200] * FRESH
        assert len({a.text for a in answers}) == 1
        listed = [identifier in {s["id"] for s in fresh(two, "GET", "/scenes", READ).json()["scenes"]}
                  for _ in range(FRESH)]
        assert all(listed)
        assert fresh(two, "DELETE", f"/scenes/{identifier}").status_code == 200
        gone = [fresh(two, "GET", f"/scenes/{identifier}/describe", READ).status_code for _ in range(FRESH)]
        assert gone == [404] * FRESH
        again = [fresh(two, "DELETE", f"/scenes/{identifier}").status_code for _ in range(4)]
        assert again == [404] * 4


def test_the_newest_scene_is_the_newest_for_every_worker(two: Server) -> None:
    ids = [fresh(two, "POST", "/scenes", json=SCENE).json()["id"] for _ in range(4)]
    for _ in range(FRESH // 2):
        answer = fresh(two, "POST", "/ask", READ, json={"query": "is_categorized(O, stool)"})
        assert answer.status_code == 200
        listing = fresh(two, "GET", "/scenes", READ).json()["scenes"]
        assert [s["id"] for s in listing][-4:] == ids


@pytest.mark.parametrize("kind", ["sqlite", "postgresql"])
def test_kill_9_of_one_worker_mid_write_loses_no_acknowledged_scene(request: pytest.FixtureRequest, kind: str,
                                                                     tmp_path: Path) -> None:
    data = tmp_path / "data"
    store = store_args(request, kind)
    server = Server(data, "--token-file", str(token_file(tmp_path)), "--workers", "2", *store, host="127.0.0.2")
    acknowledged: dict[str, list] = {}
    stop = threading.Event()
    try:
        victim = wait_for_workers(server, 2)[0]

        def writer(number: int) -> None:
            for n in range(2000):
                if stop.is_set():
                    return
                scene = json.loads(json.dumps(SCENE))
                scene["objects"][3]["centre"] = [number + n / 1000, 0.77, 2.2]
                try:
                    response = fresh(server, "POST", "/scenes", json=scene)
                except httpx.HTTPError:
                    continue                    # its worker died under it: not acknowledged
                if response.status_code == 201:
                    acknowledged[response.json()["id"]] = response.json()["objects"]

        threads = [threading.Thread(target=writer, args=(w,)) for w in range(4)]
        for thread in threads:
            thread.start()
        deadline = time.monotonic() + 120           # bounded, and counted in scenes: the machine may be slow
        while len(acknowledged) < 8 and time.monotonic() < deadline:
            time.sleep(0.05)
        os.kill(victim, signal.SIGKILL)             # kill -9 one worker, mid-stream
        before = len(acknowledged)
        while len(acknowledged) < before + 6 and time.monotonic() < deadline:
            time.sleep(0.05)                        # the other worker goes on storing
        stop.set()
        for thread in threads:
            thread.join(timeout=60)
        assert len(acknowledged) >= 14
        wait_for_workers(server, 2)                 # uvicorn started a new worker in its place
        for _ in range(8):
            present = {s["id"] for s in fresh(server, "GET", "/scenes", READ, params={"limit": 100_000}
                                               ).json()["scenes"]}
            assert set(acknowledged) <= present
    finally:
        stop.set()
        server.stop()
    again = Server(data, "--token-file", str(tmp_path / "tokens"), *store)
    try:
        with httpx.Client(base_url=again.url, timeout=30, headers={"Authorization": f"Bearer {READ}"}) as client:
            for identifier, objects in acknowledged.items():
                assert client.get(f"/scenes/{identifier}").json()["objects"] == objects
    finally:
        again.stop()


@pytest.mark.parametrize("kind", ["sqlite", "postgresql"])
def test_two_stores_over_one_store_follow_each_other(request: pytest.FixtureRequest, kind: str,
                                                     tmp_path: Path) -> None:
    from qsn3d.server.store import SceneStore

    location = str(tmp_path) if kind == "sqlite" else store_args(request, kind)[1]
    first, second = SceneStore.open(location), SceneStore.open(location)
    try:
        assert second.refresh() == []                          # nothing changed: nothing read
        mine = second.add(SCENE)                               # a row of its own, before the other's
        theirs = [first.add(SCENE) for _ in range(3)]
        assert second.refresh() == [] and [s.id for s in second.all()] == [mine.id] + [s.id for s in theirs]
        assert second.latest().id == theirs[-1].id
        assert first.refresh() == [] and len(first) == 4 and first.latest().id == theirs[-1].id
        assert first.delete(mine.id) and not first.delete(mine.id)
        assert second.refresh() == [mine.id] and mine.id not in second and len(second) == 3
        assert second.delete(theirs[0].id)
        assert first.refresh() == [theirs[0].id] and len(first) == 2
        assert first.get(theirs[1].id) == second.get(theirs[1].id)
    finally:
        first.close()
        second.close()
    reopened = SceneStore.open(location)
    try:
        assert [s.id for s in reopened.all()] == [s.id for s in theirs[1:]]
        assert reopened.add(SCENE).id == f"s{len(theirs) + 2}"   # ids never reused
    finally:
        reopened.close()


def listening_sockets(port: int) -> set[int]:
    """The inodes of the TCP sockets listening on ``port`` (IPv4, /proc/net/tcp: state 0A)."""
    inodes = set()
    for line in Path("/proc/net/tcp").read_text().splitlines()[1:]:
        fields = line.split()
        if fields[3] == "0A" and int(fields[1].split(":")[1], 16) == port:
            inodes.add(int(fields[9]))
    return inodes


def sockets_held(pid: int, inodes: set[int]) -> set[int]:
    held = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:[") and int(target[8:-1]) in inodes:
            held.add(int(target[8:-1]))
    return held


def test_each_worker_listens_on_a_socket_of_its_own_and_a_replacement_gets_a_new_one(
        tmp_path: Path) -> None:
    """server/workers.py: SO_REUSEPORT sockets, one per worker, so that the kernel spreads connections over the
    workers (one shared socket let the first worker woken accept a whole burst). The parent holds none: a
    worker killed takes its socket with it, and no connection is queued where nobody accepts."""
    server = Server(tmp_path / "data", "--token-file", str(token_file(tmp_path)), "--workers", "2", host="127.0.0.2")
    try:
        pids = wait_for_workers(server, 2)
        inodes = listening_sockets(server.port)
        held = [sockets_held(pid, inodes) for pid in pids]
        assert len(inodes) == 2 and all(len(h) == 1 for h in held) and held[0] != held[1], (inodes, held)
        assert not sockets_held(server.process.pid, inodes)
        os.kill(pids[0], signal.SIGKILL)
        deadline = time.monotonic() + 60
        while pids[0] in workers_of(server) and time.monotonic() < deadline:
            time.sleep(0.1)
        replacement = [pid for pid in wait_for_workers(server, 2) if pid != pids[1]]
        assert len(replacement) == 1
        inodes = listening_sockets(server.port)
        assert len(inodes) == 2 and held[1] <= inodes and not held[0] & inodes
        assert len(sockets_held(replacement[0], inodes)) == 1
        assert all(fresh(server, "GET", "/scenes", READ).status_code == 200 for _ in range(FRESH))
    finally:
        server.stop()


def test_a_second_service_on_the_port_is_refused(tmp_path: Path) -> None:
    """A SO_REUSEPORT socket could share a port with another service of the same user: serve refuses."""
    server = Server(tmp_path / "data", "--workers", "2")
    try:
        wait_for_workers(server, 2)
        result = subprocess.run([sys.executable, "-m", "qsn3d.server.cli", "serve", "--port", str(server.port),
                                 "--data", str(tmp_path / "other"), "--workers", "2"],
                                capture_output=True, text=True, timeout=60, cwd=ROOT)
        assert result.returncode == 2 and "in use" in result.stderr, result.stderr
        assert len(listening_sockets(server.port)) == 2
    finally:
        server.stop()
