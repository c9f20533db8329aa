"""The scene store (server/store.py, server/store_postgres.py): round trips, ids, crashes, torn and
damaged records.  The tests that take ``location`` run against both back ends: a SQLite directory and
a database of a real PostgreSQL server (tests/postgres_support.py); the rest are about SQLite's files."""

from __future__ import annotations

import os
import sqlite3
import subprocess
import sys
import textwrap
import threading
from pathlib import Path

import psycopg
import pytest
from qsn3d.server.store import SceneStore, inspect_wal, is_postgres_url

from tests.postgres_support import PostgresServer

ROOT = Path(__file__).resolve().parent.parent


def scene(n: int) -> dict:
    return {"id": f"scene{n}", "name": f"room {n}", "tags": ["test", f"n{n}"], "params": {"close_distance": 1.5},
            "objects": [{"id": "stool", "category": "stool", "centre": [0.1 * n, 0.7, 2.0], "size": [0.4, 0.5, 0.4],
                         "facing": None}]}


@pytest.fixture(params=["sqlite", "postgresql"])
def location(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    """Where a fresh store is: a directory, or a new database on the session's PostgreSQL server."""
    if request.param == "sqlite":
        return str(tmp_path / "data")
    return request.getfixturevalue("postgres").database()


def test_both_back_ends_are_chosen_by_the_location(location: str) -> None:
    store = SceneStore.open(location)
    assert type(store).__name__ == ("PostgresStore" if is_postgres_url(location) else "SQLiteStore")
    store.close()


def test_round_trip_and_reopen(location: str) -> None:
    store = SceneStore.open(location)
    first = store.add(scene(1), time_stamp=1000.0)
    second = store.add(scene(2))
    assert (first.id, second.id) == ("s1", "s2")
    assert store.get("s1").scene == {"id": "s1", "objects": scene(1)["objects"], "params": {"close_distance": 1.5},
                                     "name": "room 1", "tags": ["test", "n1"]}
    assert store.delete("s1") and not store.delete("s1") and not store.delete("nonsense")
    store.close()
    reopened = SceneStore.open(location)
    assert [s.id for s in reopened.all()] == ["s2"]
    assert reopened.get("s2") == second
    assert reopened.add(scene(3)).id == "s3"          # ids are never reused, even after a delete
    assert reopened.report.dropped == []
    reopened.close()


def test_add_many_is_one_transaction(location: str) -> None:
    store = SceneStore.open(location)
    stored = store.add_many([scene(n) for n in range(50)])
    assert [s.id for s in stored] == [f"s{n}" for n in range(1, 51)]
    assert store.latest().id == "s50" and len(store) == 50
    other = SceneStore.open(location)
    try:
        store.add_many([scene(1), {"objects": [{"unserialisable": {1, 2}}]}])   # refused: neither is stored
    except ValueError:
        pass
    else:
        raise AssertionError("a scene that is not JSON was stored")
    assert other.refresh() == [] and len(other) == 50 and len(store) == 50
    store.close()
    other.close()
    assert len(SceneStore.open(location).all()) == 50


def _write_then_die(data: Path | str, count: int) -> list[str]:
    """A child process stores ``count`` scenes, prints their ids, and is killed with SIGKILL
    before it can close (or checkpoint) the database."""
    program = textwrap.dedent(f"""
        import os, signal, sys
        sys.path.insert(0, {str(ROOT)!r})
        from qsn3d.server.store import SceneStore
        store = SceneStore.open({str(data)!r})
        for n in range({count}):
            s = store.add({{"objects": [{{"id": "o", "category": "stool", "centre": [n, 0, 2], "size": [1, 1, 1],
                                          "facing": None}}]}})
            print(s.id, flush=True)
        os.kill(os.getpid(), signal.SIGKILL)
    """)
    result = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True, timeout=60)
    assert result.returncode == -9, result.stderr
    return result.stdout.split()


def test_torn_last_record_is_dropped_and_reported(tmp_path: Path) -> None:
    ids = _write_then_die(tmp_path, 5)
    wal = tmp_path / "scenes.db-wal"
    size = wal.stat().st_size
    assert size > 32 and inspect_wal(wal).discarded_bytes == 0
    # Tear the last write: cut the log in the middle of its last frame.
    with open(wal, "r+b") as handle:
        handle.truncate(size - 1000)
    report = inspect_wal(wal)
    assert report.discarded_bytes > 0
    store = SceneStore.open(tmp_path)
    assert [s.id for s in store.all()] == ids[:4]
    assert any("write-ahead log" in line for line in store.report.dropped)
    assert store.add(scene(9)).id == "s5"      # the torn write never happened: its id is free
    store.close()


def test_garbage_after_the_last_commit_is_reported_and_nothing_lost(tmp_path: Path) -> None:
    ids = _write_then_die(tmp_path, 3)
    with open(tmp_path / "scenes.db-wal", "ab") as handle:
        handle.write(os.urandom(700))
    store = SceneStore.open(tmp_path)
    assert [s.id for s in store.all()] == ids
    assert any("700 bytes" in line for line in store.report.dropped)
    store.close()


def test_kill_9_loses_no_acknowledged_scene(location: str) -> None:
    ids = _write_then_die(location, 20)
    store = SceneStore.open(location)
    assert [s.id for s in store.all()] == ids
    assert [s.objects[0]["centre"][0] for s in store.all()] == list(range(20))
    assert store.report.dropped == []
    store.close()


def test_row_with_wrong_checksum_is_skipped_and_reported(location: str) -> None:
    store = SceneStore.open(location)
    store.add_many([scene(n) for n in range(3)])
    store.close()
    damage = "UPDATE {}scenes SET objects = '[{{\"damaged\": 1' WHERE seq = 2"
    if is_postgres_url(location):
        with psycopg.connect(location, autocommit=True) as connection:
            connection.execute(damage.format("qsn3d_"))
    else:
        connection = sqlite3.connect(Path(location) / "scenes.db")
        connection.execute(damage.format(""))
        connection.commit()
        connection.close()
    reopened = SceneStore.open(location)
    assert [s.id for s in reopened.all()] == ["s1", "s3"]
    assert reopened.report.dropped and reopened.report.dropped[0].startswith("s2: ")
    reopened.close()


def test_damaged_database_file_starts_with_what_can_be_salvaged(tmp_path: Path) -> None:
    store = SceneStore.open(tmp_path)
    store.add_many([scene(n) for n in range(3)])
    store.close()
    with open(tmp_path / "scenes.db", "r+b") as handle:
        handle.write(b"this is not a database header!!!")
    reopened = SceneStore.open(tmp_path)
    assert reopened.report.dropped and "could not be read" in reopened.report.dropped[0]
    assert reopened.add(scene(7)).id.startswith("s")
    assert list(tmp_path.glob("scenes.db.damaged-*"))
    reopened.close()


def test_a_follower_misses_no_row_of_concurrent_writers(location: str) -> None:
    """Two writers (as two workers would) store at once while a third store follows them: it ends with
    every row and every deletion, in id order, although it reads while the others are mid-write."""
    writers = [SceneStore.open(location) for _ in range(2)]
    follower = SceneStore.open(location)
    written: list[list[str]] = [[], []]

    def write(number: int) -> None:
        for n in range(40):
            stored = writers[number].add(scene(n))
            written[number].append(stored.id)
            if n % 5 == 4:
                assert writers[number].delete(written[number][-2])

    threads = [threading.Thread(target=write, args=(number,)) for number in range(2)]
    try:
        for thread in threads:
            thread.start()
        deleted: list[str] = []
        while any(thread.is_alive() for thread in threads):
            deleted += follower.refresh()
        for thread in threads:
            thread.join()
        deleted += follower.refresh()
        kept = {identifier for ids in written for n, identifier in enumerate(ids) if n % 5 != 3}
        assert {s.id for s in follower.all()} == kept
        assert [s.id for s in follower.all()] == sorted(kept, key=lambda identifier: int(identifier[1:]))
        assert len(deleted) == len(set(deleted)) and set(deleted) <= set(written[0] + written[1]) - kept
    finally:
        for store in (*writers, follower):
            store.close()


def test_postgres_server_crash_mid_write_loses_no_acknowledged_scene(postgres: PostgresServer) -> None:
    """The database server itself dies (``pg_ctl -m immediate``: no shutdown checkpoint) while a
    client writes: after recovery every scene the client was told about is there, whole."""
    server = PostgresServer(postgres.bin_dir).start()     # a cluster of its own: the session's stays up
    try:
        url = server.database()
        program = textwrap.dedent(f"""
            import sys
            sys.path.insert(0, {str(ROOT)!r})
            from qsn3d.server.store import SceneStore
            store = SceneStore.open({url!r})
            for n in range(100_000):
                s = store.add({{"objects": [{{"id": "o", "category": "stool", "centre": [n, 0, 2],
                                              "size": [1, 1, 1], "facing": None}}]}})
                print(s.id, flush=True)
        """)
        writer = subprocess.Popen([sys.executable, "-c", program], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                  text=True)
        assert writer.stdout is not None
        acknowledged = [writer.stdout.readline().strip() for _ in range(30)]
        server.crash()
        rest, errors = writer.communicate(timeout=60)
        assert writer.returncode != 0 and "StoreUnavailable" in errors, errors[-2000:]
        acknowledged += rest.split()
        server.resume()
        store = SceneStore.open(url)
        assert store.report.dropped == []
        assert [s.id for s in store.all()][:len(acknowledged)] == acknowledged
        assert [s.objects[0]["centre"][0] for s in store.all()][:len(acknowledged)] == list(range(len(acknowledged)))
        assert int(store.add(scene(1)).id[1:]) > int(acknowledged[-1][1:])     # ids never reused
        store.close()
    finally:
        server.stop()


def test_the_commands_take_the_store_as_a_url(location: str) -> None:
    """`qsn3d ask --store` reads either back end; `--data` is the same option."""
    store = SceneStore.open(location)
    store.add(scene(1))
    store.close()
    for option in ("--store", "--data"):
        command = [sys.executable, "-m", "qsn3d.server.cli", "ask", "is there a stool?", option, location]
        result = subprocess.run(command, capture_output=True, text=True, timeout=120, cwd=ROOT)
        assert result.returncode == 0, result.stderr
        assert result.stdout.startswith("Yes"), result.stdout


def test_an_unreachable_database_is_one_line_and_exit_2_without_its_password(tmp_path: Path) -> None:
    url = f"postgresql://qsn3d:s3cret-pass@/qsn3d?host={tmp_path / 'no-server-here'}"
    result = subprocess.run([sys.executable, "-m", "qsn3d.server.cli", "serve", "--store", url, "--port", "1"],
                            capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert result.returncode == 2 and result.stdout == ""
    assert result.stderr.startswith("qsn3d: error: cannot connect to postgresql://qsn3d@/qsn3d")
    assert len(result.stderr.strip().splitlines()) == 1 and "s3cret" not in result.stderr
