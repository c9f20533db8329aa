"""The stored scenes as both store back ends share them (server/store.py: SQLite and the choice of
back end; server/store_postgres.py: PostgreSQL): a stored scene, its row and checksum, the copy in
memory that every read is answered from, and what following other processes does with the rows
it read.  This module knows nothing of Prolog or HTTP, nor of any database.
"""

from __future__ import annotations

import hashlib
import json
import os
import threading
import time
from collections.abc import Callable, Iterable
from contextlib import AbstractContextManager
from dataclasses import dataclass, field
from typing import Any, ClassVar

SCHEMA_VERSION = 1


def scene_id(seq: int) -> str:
    return f"s{seq}"


def _seq(identifier: str) -> int | None:
    if len(identifier) < 2 or identifier[0] != "s" or not identifier[1:].isdigit() or len(identifier) > 20:
        return None
    return int(identifier[1:])


def _checksum(time_stamp: float, name: str | None, tags: str, params: str, objects: str) -> str:
    digest = hashlib.sha256()
    for part in (repr(float(time_stamp)), name if name is not None else "\0", tags, params, objects):
        digest.update(part.encode("utf-8"))
        digest.update(b"\x1f")
    return digest.hexdigest()


def _dumps(value: Any) -> str:
    return json.dumps(value, separators=(",", ":"), ensure_ascii=False, allow_nan=False)


@dataclass(frozen=True)
class StoredScene:
    """One stored scene; ``scene`` is the dict the knowledge base takes (the scene format)."""

    id: str
    time: float
    name: str | None
    tags: list[str]
    params: dict[str, Any]
    objects: list[dict[str, Any]]

    @property
    def scene(self) -> dict[str, Any]:
        scene: dict[str, Any] = {"id": self.id, "objects": self.objects}
        if self.params:
            scene["params"] = self.params
        if self.name is not None:
            scene["name"] = self.name
        if self.tags:
            scene["tags"] = self.tags
        return scene


@dataclass
class OpenReport:
    """What opening the store found: how many scenes it loaded and what it had to drop."""

    loaded: int = 0
    seconds: float = 0.0
    dropped: list[str] = field(default_factory=list)


class StoreError(ValueError):
    """A scene the store cannot hold (e.g. not JSON-serialisable)."""


class StoreUnavailable(ConnectionError):
    """The database cannot be used just now (PostgreSQL unreachable, the SQLite file gone, replaced or
    unreadable): nothing was written; the next call tries again (the service answers 503)."""


ROW_COLUMNS = "seq, time, name, tags, params, objects, checksum"    # a row as both back ends read it
Row = tuple[Any, ...]


@dataclass(frozen=True)
class SceneClusters:
    """What perception kept of the cloud a scene was perceived in (issue 16, part 4): the name of the model
    that perceived it (None: the bundled one) and its clusters (server/teaching.py's records: each a JSON
    object with ``n``, its points downsampled and bounded in size).  Stored beside the scene's row, in a
    side table written in the same transaction; read from the database when asked for (not kept in memory),
    with the labels the user gave (``{n: category}``, ``clutter`` the background class)."""

    model: str | None
    clusters: list[dict[str, Any]]
    labels: dict[int, str] = field(default_factory=dict)


def clusters_row(extra: SceneClusters) -> tuple[str | None, str, str]:
    """``(model, clusters JSON, checksum)``: the side table's columns after ``seq``."""
    try:
        text = _dumps(list(extra.clusters))
    except (TypeError, ValueError) as error:
        raise StoreError(f"the clusters cannot be stored: {error}") from None
    return extra.model, text, hashlib.sha256(text.encode("utf-8")).hexdigest()


def clusters_from_row(model: str | None, text: str, checksum: str, labels: Iterable[tuple[int, str]]
                      ) -> SceneClusters | None:
    """The clusters of a side-table row; None when the row does not match its checksum (damaged)."""
    if hashlib.sha256(text.encode("utf-8")).hexdigest() != checksum:
        return None
    return SceneClusters(model, json.loads(text), {int(n): str(label) for n, label in labels})


def labelled_of(rows: Iterable[Row], labels: Iterable[tuple[int, int, str]]) -> list[tuple[str, dict[str, Any], str]]:
    """``(scene id, cluster record, label)`` of the side table's rows ``(seq, model, clusters, checksum)``
    and the labels ``(seq, n, label)`` read in the same snapshot (damaged rows left out)."""
    by_scene: dict[int, dict[int, str]] = {}
    for seq, n, label in labels:
        by_scene.setdefault(int(seq), {})[int(n)] = str(label)
    found = []
    for seq, model, text, checksum in rows:
        kept = clusters_from_row(model, text, checksum, by_scene.get(int(seq), {}).items())
        if kept is None:
            continue
        for record in kept.clusters:
            label = kept.labels.get(record.get("n"))
            if label is not None:
                found.append((scene_id(int(seq)), record, label))
    return found


@dataclass(frozen=True)
class Statements:
    """A back end's SQL for the writes and reads :class:`SceneStore` does the same way on both, with the
    back end's parameters (``?`` or ``%s``) and table names."""

    insert_scene: str           # (time, name, tags, params, objects, checksum); the seq: _inserted_seq
    insert_clusters: str        # (seq, model, clusters, checksum)
    delete_scene: str           # (seq,)
    delete_clusters: str        # (seq,)
    delete_labels: str          # (seq,)
    select_clusters: str        # (seq,) -> model, clusters, checksum
    select_labels: str          # (seq,) -> n, label
    select_for_label: str       # (seq,) -> clusters, held against other writers until the commit
    delete_label: str           # (seq, n)
    put_label: str              # (seq, n, label), replacing a label there is
    labelled_rows: str          # -> seq, model, clusters, checksum of the scenes with a label, in seq order
    all_labels: str             # -> seq, n, label, in seq and n order


class SceneStore:
    """The stored scenes, in memory and in a database: open with :meth:`open`, then add, get, delete.

    The back ends (:class:`SQLiteStore`, store_postgres.PostgresStore) connect, follow other processes
    and say how (their :class:`Statements`, a transaction, the hooks below); this class keeps the copy in
    memory that every read is answered from and writes and reads the database the same way for both.
    """

    location: str           # where the database is, for messages (a path; a URL without its password)
    statements: ClassVar[Statements]

    def __init__(self) -> None:
        self.report = OpenReport()
        self._scenes: dict[str, StoredScene] = {}   # insertion order = seq order
        self._lock = threading.Lock()                # the writing connection and the copy in memory
        # Following the other processes' writes (refresh): a connection of its own, and how far it read.
        self._follow_lock = threading.Lock()
        self._read_seq = 0          # the highest sequence number read from the database
        self._read_change = 0       # the last deletion read

    # Which class opens a location (server/store.py sets it: this module knows no back end, so
    # that each can build on it).
    choose_back_end: ClassVar[Callable[[str | os.PathLike[str]], type[SceneStore]] | None] = None

    @classmethod
    def open(cls, location: str | os.PathLike[str]) -> SceneStore:
        """The store at ``location``: a ``postgresql://`` URL opens PostgreSQL, anything else is the
        directory of a SQLite store (created when missing).  Loads every stored scene."""
        if cls is SceneStore:
            if SceneStore.choose_back_end is None:
                raise StoreError("no store back end: import qsn3d.server.store")
            cls = SceneStore.choose_back_end(location)
        store = cls(location)   # type: ignore[call-arg]
        started = time.perf_counter()
        store._open()
        store.report.loaded = len(store._scenes)
        store.report.seconds = time.perf_counter() - started
        return store

    # -- what a back end provides ----------------------------------------------------------------

    def _open(self) -> None:
        """Connect, create the tables when missing, and load every row (:meth:`_load_rows`)."""
        raise NotImplementedError

    def close(self) -> None:
        raise NotImplementedError

    def refresh(self) -> list[str]:
        """Read what other processes stored or deleted since the last look; the ids deleted."""
        raise NotImplementedError

    def _in_transaction(self, write: bool, snapshot: bool = False) -> AbstractContextManager[Any]:
        """One transaction on the writing connection, committed when the block ends, rolled back when it
        raises (the database's failures raised as StoreUnavailable); ``write``: it will write (SQLite takes
        the write lock at once); ``snapshot``: all it reads from one snapshot."""
        raise NotImplementedError

    def _inserted_seq(self, cursor: Any) -> int:
        """The seq of the row the cursor of ``statements.insert_scene`` inserted."""
        raise NotImplementedError

    def _log_deletion(self, connection: Any, seq: int) -> Any:
        """Log the deletion of ``seq`` for the other processes, in the deleting transaction; what
        :meth:`_deleted` is handed."""
        raise NotImplementedError

    def _adding(self, connection: Any) -> Any:
        """Called first in a transaction that adds scenes; what :meth:`_added` is handed."""
        return None

    def _added(self, token: Any, stored: list[StoredScene]) -> None:
        """Called after a transaction that added ``stored`` committed, holding ``_lock``."""

    def _deleted(self, token: Any) -> None:
        """Called after a transaction that deleted a scene committed, holding ``_lock``."""

    # -- writing and reading the database, the same on both back ends --------------------------

    def add_many(self, scenes: Iterable[dict[str, Any]], time_stamps: Iterable[float | None] | None = None,
                 clusters: Iterable[SceneClusters | None] | None = None) -> list[StoredScene]:
        """Store several scenes (each with its clusters, when given) in one transaction (imports and
        benchmarks); returns once it is durable."""
        scenes = list(scenes)
        rows = self._rows(scenes, time_stamps)
        extras = [None if extra is None else clusters_row(extra) for extra in self._extras(scenes, clusters)]
        statements = self.statements
        with self._lock:
            with self._in_transaction(write=True) as connection:
                token = self._adding(connection)
                stored = []
                for row, extra in zip(rows, extras, strict=True):
                    seq = self._inserted_seq(connection.execute(statements.insert_scene, row))
                    if extra is not None:
                        connection.execute(statements.insert_clusters, (seq, *extra))
                    stored.append(self._written(seq, row))
            self._added(token, stored)
            for item in stored:
                self._scenes[item.id] = item
        return stored

    def delete(self, identifier: str) -> bool:
        """Remove a scene (with its clusters and their labels); False when there is none with that id."""
        seq = _seq(identifier)
        if seq is None:
            return False
        statements = self.statements
        with self._lock:
            with self._in_transaction(write=True) as connection:
                # The database decides, not the copy in memory: another process may have stored or
                # deleted it a moment ago.
                found = connection.execute(statements.delete_scene, (seq,)).rowcount > 0
                token = self._log_deletion(connection, seq) if found else None
                connection.execute(statements.delete_clusters, (seq,))
                connection.execute(statements.delete_labels, (seq,))
            if found:
                self._deleted(token)
            self._scenes.pop(identifier, None)
        return found

    # -- the clusters kept with scenes (read from the database: another process may have labelled them) --

    def clusters(self, identifier: str) -> SceneClusters | None:
        """The clusters kept with a scene and their labels (None: no such scene, or none kept)."""
        seq = _seq(identifier)
        if seq is None:
            return None
        with self._lock:
            with self._in_transaction(write=False) as connection:
                row = connection.execute(self.statements.select_clusters, (seq,)).fetchone()
                labels = connection.execute(self.statements.select_labels, (seq,)).fetchall()
        return None if row is None else clusters_from_row(*row, labels)

    def set_label(self, identifier: str, n: int, label: str | None) -> bool:
        """Give cluster ``n`` of a scene a label (None: take it back), in one transaction; False when the
        scene has no cluster ``n``."""
        seq = _seq(identifier)
        if seq is None:
            return False
        statements = self.statements
        with self._lock:
            with self._in_transaction(write=True) as connection:
                row = connection.execute(statements.select_for_label, (seq,)).fetchone()
                found = row is not None and any(item.get("n") == n for item in json.loads(row[0]))
                if found and label is None:
                    connection.execute(statements.delete_label, (seq, n))
                elif found:
                    connection.execute(statements.put_label, (seq, n, label))
        return found

    def labelled_clusters(self) -> list[tuple[str, dict[str, Any], str]]:
        """Every labelled cluster of every stored scene: ``(scene id, cluster record, label)``, in scene and
        cluster order."""
        with self._lock:
            with self._in_transaction(write=False, snapshot=True) as connection:
                rows = connection.execute(self.statements.labelled_rows).fetchall()
                labels = connection.execute(self.statements.all_labels).fetchall()
        return labelled_of(rows, labels)

    @staticmethod
    def _extras(scenes: list[Any], clusters: Iterable[SceneClusters | None] | None) -> list[SceneClusters | None]:
        return list(clusters) if clusters is not None else [None] * len(scenes)

    # -- shared by the back ends -----------------------------------------------------------------

    def add(self, scene: dict[str, Any], time_stamp: float | None = None, clusters: SceneClusters | None = None
            ) -> StoredScene:
        """Store ``scene`` (a validated scene dict) and, when given, the clusters it was perceived from, in
        one transaction; returns once it is durable."""
        return self.add_many([scene], [time_stamp], None if clusters is None else [clusters])[0]

    @staticmethod
    def _row(scene: dict[str, Any], time_stamp: float | None) -> tuple[Any, ...]:
        """The columns after ``seq`` of a row holding ``scene``: time, name, tags, params, objects, checksum."""
        stamp = float(time.time() if time_stamp is None else time_stamp)
        name = scene.get("name")
        try:
            tags = _dumps(list(scene.get("tags") or []))
            params = _dumps(dict(scene.get("params") or {}))
            objects = _dumps(list(scene["objects"]))
        except (TypeError, ValueError, KeyError) as error:
            raise StoreError(f"the scene cannot be stored: {error}") from None
        return stamp, name, tags, params, objects, _checksum(stamp, name, tags, params, objects)

    @staticmethod
    def _rows(scenes: Iterable[dict[str, Any]], time_stamps: Iterable[float | None] | None
              ) -> list[tuple[Any, ...]]:
        scenes = list(scenes)
        stamps = list(time_stamps) if time_stamps is not None else [None] * len(scenes)
        return [SceneStore._row(scene, stamp) for scene, stamp in zip(scenes, stamps, strict=True)]

    @staticmethod
    def _written(seq: int, row: tuple[Any, ...]) -> StoredScene:
        """The stored scene of a row this process has just written as ``seq``."""
        return StoredScene(scene_id(seq), row[0], row[1], json.loads(row[2]), json.loads(row[3]), json.loads(row[4]))

    def _load_rows(self, rows: Iterable[Row]) -> None:
        """The start-up load: every row, in seq order, checked against its checksum."""
        for row in rows:
            self._load_row(row)
            self._read_seq = max(self._read_seq, row[0])

    def _load_row(self, row: Row) -> None:
        seq, time_stamp, name, tags, params, objects, checksum = row
        identifier = scene_id(seq)
        try:
            if checksum != _checksum(time_stamp, name, tags, params, objects):
                raise ValueError("its checksum does not match its content")
            stored = StoredScene(identifier, float(time_stamp), name, json.loads(tags), json.loads(params),
                                 json.loads(objects))
        except (ValueError, TypeError) as error:
            self.report.dropped.append(f"{identifier}: {error}; left in the database, not loaded")
            return
        self._scenes[identifier] = stored

    def _replace_all(self, rows: Iterable[Row]) -> list[str]:
        """The copy in memory made that of ``rows`` (every row, seq order: the database opened again, perhaps
        another file); the ids whose scene went or changed.  Called holding ``_lock``."""
        old = self._scenes
        self._scenes = {}
        self._read_seq = 0
        self._load_rows(rows)
        return [identifier for identifier, stored in old.items() if self._scenes.get(identifier) != stored]

    def _follow(self, rows: list[Row], deletions: list[tuple[int, int]]) -> list[str]:
        """Take in the rows (seq order) and deletions ``(change, seq)`` another process wrote, read in
        one snapshot; the ids deleted.  Called holding ``_lock``."""
        newest = _seq(next(reversed(self._scenes), "s0")) or 0
        for row in rows:
            if scene_id(row[0]) not in self._scenes:
                self._load_row(row)
        if rows:
            self._read_seq = max(self._read_seq, rows[-1][0])
            if rows[0][0] < newest:     # another process's older rows after ours: keep seq order
                self._scenes = dict(sorted(self._scenes.items(), key=lambda item: _seq(item[0]) or 0))
        deleted = []
        for change, seq in deletions:
            self._read_change = max(self._read_change, change)
            if self._scenes.pop(scene_id(seq), None) is not None:
                deleted.append(scene_id(seq))
        return deleted

    # -- reading (from memory) ---------------------------------------------------------------

    def get(self, identifier: str) -> StoredScene | None:
        return self._scenes.get(identifier)

    def __contains__(self, identifier: object) -> bool:
        return identifier in self._scenes

    def __len__(self) -> int:
        return len(self._scenes)

    def all(self) -> list[StoredScene]:
        """Every stored scene, oldest first."""
        with self._lock:
            return list(self._scenes.values())

    def latest(self) -> StoredScene | None:
        with self._lock:
            return next(reversed(self._scenes.values()), None)
