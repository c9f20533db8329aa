"""The scene store (server/store.py): round trips, ids, crashes, torn and damaged records."""

from __future__ import annotations

import os
import sqlite3
import subprocess
import sys
import textwrap
from pathlib import Path

from qsn3d.server.store import SceneStore, inspect_wal

ROOT = Path(__file__).resolve().parent.parent


def scene(n: int) -> dict:
    return {"id": f"scene{n}", "name": f"room {n}", "tags": ["test", f"n{n}"], "params": {"close_distance": 1.5},
            "objects": [{"id": "stool", "category": "stool", "centre": [0.1 * n, 0.7, 2.0], "size": [0.4, 0.5, 0.4],
                         "facing": None}]}


def test_round_trip_and_reopen(tmp_path: Path) -> None:
    store = SceneStore.open(tmp_path)
    first = store.add(scene(1), time_stamp=1000.0)
    second = store.add(scene(2))
    assert (first.id, second.id) == ("s1", "s2")
    assert store.get("s1").scene == {"id": "s1", "objects": scene(1)["objects"], "params": {"close_distance": 1.5},
                                     "name": "room 1", "tags": ["test", "n1"]}
    assert store.delete("s1") and not store.delete("s1") and not store.delete("nonsense")
    store.close()
    reopened = SceneStore.open(tmp_path)
    assert [s.id for s in reopened.all()] == ["s2"]
    assert reopened.get("s2") == second
    assert reopened.add(scene(3)).id == "s3"          # ids are never reused, even after a delete
    assert reopened.report.dropped == []
    reopened.close()


def test_add_many_is_one_transaction(tmp_path: Path) -> None:
    store = SceneStore.open(tmp_path)
    stored = store.add_many([scene(n) for n in range(50)])
    assert [s.id for s in stored] == [f"s{n}" for n in range(1, 51)]
    assert store.latest().id == "s50" and len(store) == 50
    store.close()


def _write_then_die(data: Path, count: int) -> list[str]:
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


def test_kill_9_loses_no_acknowledged_scene(tmp_path: Path) -> None:
    ids = _write_then_die(tmp_path, 20)
    store = SceneStore.open(tmp_path)
    assert [s.id for s in store.all()] == ids
    assert [s.objects[0]["centre"][0] for s in store.all()] == list(range(20))
    assert store.report.dropped == []
    store.close()


def test_row_with_wrong_checksum_is_skipped_and_reported(tmp_path: Path) -> None:
    store = SceneStore.open(tmp_path)
    store.add_many([scene(n) for n in range(3)])
    store.close()
    connection = sqlite3.connect(tmp_path / "scenes.db")
    connection.execute("UPDATE scenes SET objects = '[{\"damaged\": 1' WHERE seq = 2")
    connection.commit()
    connection.close()
    reopened = SceneStore.open(tmp_path)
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
