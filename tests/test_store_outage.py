"""A store that goes away under a running service: PostgreSQL stopped with pg_ctl (a real server,
tests/postgres_support.py), the SQLite file moved away or replaced by garbage.  Every request that needs
the store is answered 503 with a JSON reason and Retry-After, at once, never a traceback or a hang; /health
still answers; when the database is back the service serves it again, writes included.  Over real HTTP
on loopback, every wait bounded."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path

import httpx
import pytest

from tests.postgres_support import start_or_skip
from tests.support import ROOT, Server

SCENE = json.loads((ROOT / "scenes" / "living-room.json").read_text())
ANSWER_WITHIN = 10.0     # seconds: a request while the store is down is answered in this time, never hangs
FRESH = 8                # fresh connections per check: with two workers the kernel hands them to either


def fresh(server: Server, method: str, path: str, **extra: object) -> httpx.Response:
    with httpx.Client(base_url=server.url, timeout=30) as client:
        started = time.monotonic()
        response = client.request(method, path, **extra)  # type: ignore[arg-type]
        assert time.monotonic() - started < ANSWER_WITHIN, f"{method} {path} took {time.monotonic() - started:.1f} s"
        return response


def wait_until(condition: Callable[[], bool], timeout: float = 60) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "gave up waiting"
        time.sleep(0.2)


def down_answers(server: Server, scene_id: str) -> None:
    """Every store route 503 with a reason and Retry-After, through every worker; /health 200."""
    requests = [("GET", "/scenes", {}), ("GET", f"/scenes/{scene_id}/describe", {}),
                ("POST", "/ask", {"json": {"question": "where is the stool?", "scene": scene_id}}),
                ("POST", "/scenes", {"json": SCENE}), ("DELETE", f"/scenes/{scene_id}", {})]
    for method, path, extra in requests * 2:
        response = fresh(server, method, path, **extra)
        assert response.status_code == 503, (method, path, response.status_code, response.text[:300])
        body = response.json()
        assert body["kind"] == "store_unavailable" and body["detail"].startswith("the scene store is unavailable")
        assert response.headers["retry-after"].isdigit()
    for _ in range(FRESH):
        assert fresh(server, "GET", "/health").status_code == 200


def all_down(server: Server) -> bool:
    return all(fresh(server, "GET", "/scenes").status_code == 503 for _ in range(FRESH))


def all_back(server: Server, scene_id: str) -> bool:
    for _ in range(FRESH):
        response = fresh(server, "GET", "/scenes")
        if response.status_code != 200 or scene_id not in {s["id"] for s in response.json()["scenes"]}:
            return False
    return True


def no_traceback(server: Server) -> None:
    log = server.log.read_text()
    assert "Traceback" not in log, log[-3000:]


def test_postgresql_stopped_under_the_service_is_503_and_it_recovers(tmp_path: Path) -> None:
    postgres = start_or_skip()
    server = None
    try:
        server = Server(tmp_path / "data", "--store", postgres.database(), "--workers", "2")
        stored = fresh(server, "POST", "/scenes", json=SCENE)
        assert stored.status_code == 201, stored.text
        scene_id = stored.json()["id"]
        wait_until(lambda: all_back(server, scene_id))
        postgres.pause()
        wait_until(lambda: all_down(server))
        down_answers(server, scene_id)
        postgres.resume()
        wait_until(lambda: all_back(server, scene_id))
        again = fresh(server, "POST", "/scenes", json=SCENE)
        assert again.status_code == 201, again.text
        new_id = again.json()["id"]
        wait_until(lambda: all_back(server, new_id))      # every worker sees the write after the outage
        for _ in range(FRESH):
            assert fresh(server, "GET", f"/scenes/{new_id}/describe").status_code == 200
        no_traceback(server)
    finally:
        if server is not None:
            server.stop()
        postgres.stop()


@pytest.mark.parametrize("workers", ["1", "2"])
def test_the_sqlite_file_gone_or_garbage_is_503_and_it_recovers(tmp_path: Path, workers: str) -> None:
    data = tmp_path / "data"
    server = Server(data, "--workers", workers)
    try:
        stored = fresh(server, "POST", "/scenes", json=SCENE)
        assert stored.status_code == 201, stored.text
        scene_id = stored.json()["id"]
        database = data / "scenes.db"
        files = [database, data / "scenes.db-wal", data / "scenes.db-shm"]    # as one moves a database away
        moved = [(path, tmp_path / f"{path.name}.away") for path in files if path.exists()]
        for path, away in moved:
            path.rename(away)
        # A write looks at the file before it writes: refused at once, nothing acknowledged into a lost file.
        refused = fresh(server, "POST", "/scenes", json=SCENE)
        assert refused.status_code == 503, refused.text
        wait_until(lambda: all_down(server))        # reads: within a second (the periodic look at the file)
        down_answers(server, scene_id)
        database.write_bytes(b"this is not a database " * 200)    # garbage where the file was
        time.sleep(1.5)
        down_answers(server, scene_id)
        database.unlink()
        for path, away in moved:
            away.rename(path)
        wait_until(lambda: all_back(server, scene_id))
        again = fresh(server, "POST", "/scenes", json=SCENE)
        assert again.status_code == 201, again.text
        new_id = again.json()["id"]
        wait_until(lambda: all_back(server, new_id))
        no_traceback(server)
    finally:
        server.stop()
    # What was written after the outage is in the file: a new service loads both scenes.
    server = Server(data)
    try:
        ids = {s["id"] for s in fresh(server, "GET", "/scenes").json()["scenes"]}
        assert {scene_id, new_id} <= ids
    finally:
        server.stop()
