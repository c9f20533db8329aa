"""The scene store in PostgreSQL (``--store postgresql://...``), through psycopg 3: the same rows,
checksums and semantics as the SQLite store (server/store.py), for several service machines that
share one database.

Every acknowledged write is one transaction, committed with ``synchronous_commit=on``: ``add``
returns once the commit record is flushed to the server's write-ahead log.  Ids are ``s`` and the
value of an identity column, never reused (a sequence never goes back, not even after a crash or a
rolled-back insert: a write that was never acknowledged leaves a gap).

Following other processes: every write transaction first bumps the one row of ``qsn3d_version``.
That row lock serialises writers and PostgreSQL makes a commit visible before it releases the
transaction's locks, so sequence numbers and deletion numbers become visible in the order they were
given: a reader that has read every row up to ``seq`` N can never later find a smaller one.
:meth:`PostgresStore.refresh` reads the version (one round trip) and, when it moved, the new rows
and deletions in one ``REPEATABLE READ`` snapshot.  A process's own write moves the version too; when
nobody else wrote since the last look, the write itself brings the known version along, so the next
request needs no second read.

This module knows nothing of Prolog or HTTP.
"""

from __future__ import annotations

import re
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import psycopg
from qsn3d.server.stored_scenes import (
    ROW_COLUMNS,
    SCHEMA_VERSION,
    SceneStore,
    Statements,
    StoredScene,
    StoreError,
    StoreUnavailable,
    _seq,
)

# Tables prefixed with qsn3d_: the database may hold other applications' tables too.
_SCHEMA = [
    """CREATE TABLE IF NOT EXISTS qsn3d_scenes (
        seq      bigint GENERATED ALWAYS AS IDENTITY PRIMARY KEY,  -- the id is 's' || seq; never reused
        time     double precision NOT NULL,                          -- seconds since the epoch (UTC)
        name     text,
        tags     text NOT NULL,                                      -- JSON list of strings
        params   text NOT NULL,                                      -- JSON object of parameter overrides
        objects  text NOT NULL,                                      -- JSON list of perceived objects
        checksum text NOT NULL                                       -- SHA-256 of the five fields above
    )""",
    "CREATE TABLE IF NOT EXISTS qsn3d_meta (key text PRIMARY KEY, value text NOT NULL)",
    """CREATE TABLE IF NOT EXISTS qsn3d_deletions (   -- every delete, for the other processes to follow
        change   bigint PRIMARY KEY,                 -- the version the deleting transaction gave
        seq      bigint NOT NULL
    )""",
    """CREATE TABLE IF NOT EXISTS qsn3d_version (     -- one row: bumped by every write transaction
        one      boolean PRIMARY KEY DEFAULT true CHECK (one),
        version  bigint NOT NULL
    )""",
    "INSERT INTO qsn3d_version VALUES (true, 0) ON CONFLICT DO NOTHING",
    """CREATE TABLE IF NOT EXISTS qsn3d_clusters (    -- what a scene perceived in a cloud kept of it
        seq      bigint PRIMARY KEY,                 -- the scene's; written in the scene's transaction
        model    text,                               -- the model that perceived it (NULL: the bundled one)
        clusters text NOT NULL,                      -- JSON list of cluster records (server/teaching.py)
        checksum text NOT NULL                       -- SHA-256 of clusters
    )""",
    """CREATE TABLE IF NOT EXISTS qsn3d_cluster_labels (   -- the user's labels of those clusters
        seq      bigint NOT NULL,
        n        integer NOT NULL,
        label    text NOT NULL,
        PRIMARY KEY (seq, n)
    )""",
]
# Seconds between attempts to connect while the database cannot be reached.
RECONNECT_AFTER = 1.0
# pg_advisory_xact_lock key for creating the tables: workers that start together take turns.
_SCHEMA_LOCK = 0x7173_6E33_6400   # "qsn3d"


def redacted(url: str) -> str:
    """``url`` without its password, for messages and logs."""
    url = re.sub(r"^(postgres(?:ql)?://[^/?#@:]*):[^/?#@]*@", r"\1@", url)
    return re.sub(r"([?&]password=)[^&]*", r"\1***", url)


class PostgresStore(SceneStore):
    """Scenes kept in the PostgreSQL database named by a ``postgresql://`` URL (libpq's syntax:
    ``postgresql://user@host/db``, ``postgresql:///db?host=/run/postgresql`` for a Unix socket)."""

    def __init__(self, url: str) -> None:
        super().__init__()
        self.url = url
        self.location = redacted(url)
        self._connection: psycopg.Connection[Any] | None = None
        self._reader: psycopg.Connection[Any] | None = None
        self._version: int | None = None        # the version the copy in memory is up to date with
        self._closed = False
        # After a failed connect, the next attempt waits this long: a service whose database is down answers
        # 503 at once instead of trying (up to connect_timeout) for every request.
        self._retry_at = 0.0
        self._unreachable = ""

    def _connect(self, snapshots: bool = False) -> psycopg.Connection[Any]:
        """A connection in autocommit (a transaction only where one is opened); with ``snapshots``,
        its transactions are REPEATABLE READ: one snapshot for all they read.  Writers stay READ
        COMMITTED, so that a writer that waited for the version row's lock updates the row as the
        previous writer left it."""
        if self._closed:
            raise StoreError("the store is closed")
        if time.monotonic() < self._retry_at:
            raise StoreUnavailable(self._unreachable)
        try:
            connection = psycopg.connect(self.url, autocommit=True, application_name="qsn3d", connect_timeout=5,
                                         keepalives=1, keepalives_idle=10, keepalives_interval=5, keepalives_count=3)
            connection.execute("SET synchronous_commit TO on")      # whatever the server's default
        except psycopg.Error as error:
            self._unreachable = " ".join(f"cannot connect to {self.location}: {error}".split())
            self._retry_at = time.monotonic() + RECONNECT_AFTER
            raise StoreUnavailable(self._unreachable) from None
        if snapshots:
            connection.isolation_level = psycopg.IsolationLevel.REPEATABLE_READ
        return connection

    # -- opening -----------------------------------------------------------------------------

    def _open(self) -> None:
        self._connection = self._connect()
        try:
            with self._connection.transaction():
                self._connection.execute("SELECT pg_advisory_xact_lock(%s)", (_SCHEMA_LOCK,))
                for statement in _SCHEMA:
                    self._connection.execute(statement)
                self._connection.execute("INSERT INTO qsn3d_meta VALUES ('schema_version', %s) ON CONFLICT DO NOTHING",
                                         (str(SCHEMA_VERSION),))
            self._reader = self._connect(snapshots=True)
            with self._reader.transaction():       # the load and where it stands: one snapshot
                version = self._reader.execute("SELECT version FROM qsn3d_version").fetchone()
                rows = self._reader.execute(f"SELECT {ROW_COLUMNS} FROM qsn3d_scenes ORDER BY seq").fetchall()
                change = self._reader.execute("SELECT coalesce(max(change), 0) FROM qsn3d_deletions").fetchone()
        except psycopg.Error as error:
            self.close()
            raise StoreUnavailable(f"cannot open the store in {self.location}: {error}".strip()) from None
        self._load_rows(rows)
        self._version = version[0]
        self._read_change = change[0]

    def close(self) -> None:
        with self._lock, self._follow_lock:
            for connection in (self._connection, self._reader):
                if connection is not None:
                    connection.close()
            self._connection = self._reader = None
            self._closed = True

    # -- following other processes -----------------------------------------------------------

    def refresh(self) -> list[str]:
        with self._follow_lock:
            reader = self._reader = self._reader if self._reader is not None else self._connect(snapshots=True)
            try:
                version = reader.execute("SELECT version FROM qsn3d_version").fetchone()[0]
                if version == self._version:
                    return []
                with self._lock:        # no write of this process in between
                    with reader.transaction():
                        version = reader.execute("SELECT version FROM qsn3d_version").fetchone()[0]
                        rows = reader.execute(f"SELECT {ROW_COLUMNS} FROM qsn3d_scenes WHERE seq > %s ORDER BY seq",
                                              (self._read_seq,)).fetchall()
                        deletions = reader.execute("SELECT change, seq FROM qsn3d_deletions WHERE change > %s "
                                                   "ORDER BY change", (self._read_change,)).fetchall()
                    self._version = version
                    return self._follow(rows, deletions)
            except (psycopg.OperationalError, psycopg.InterfaceError) as error:
                self._reader = None
                reader.close()
                with self._lock:    # the writing connection is as lost: the next write connects afresh
                    if self._connection is not None:
                        self._connection.close()
                        self._connection = None
                raise StoreUnavailable(f"lost the connection to {self.location}: {error}".strip()) from None

    def _bump(self, connection: psycopg.Connection[Any]) -> int:
        """Take the writers' turn (the version row's lock, held until commit); the new version."""
        return connection.execute("UPDATE qsn3d_version SET version = version + 1 RETURNING version").fetchone()[0]

    def _caught_up(self, version: int) -> None:
        """This process's write moved the version to ``version``: when it was the only change since
        the last look, the copy in memory is up to date with it."""
        if self._version == version - 1:
            self._version = version

    # -- writing and reading (the bodies are SceneStore's: server/stored_scenes.py) ----------------------

    statements = Statements(
        insert_scene="INSERT INTO qsn3d_scenes (time, name, tags, params, objects, checksum) "
                     "VALUES (%s, %s, %s, %s, %s, %s) RETURNING seq",
        insert_clusters="INSERT INTO qsn3d_clusters VALUES (%s, %s, %s, %s)",
        delete_scene="DELETE FROM qsn3d_scenes WHERE seq = %s",
        delete_clusters="DELETE FROM qsn3d_clusters WHERE seq = %s",
        delete_labels="DELETE FROM qsn3d_cluster_labels WHERE seq = %s",
        select_clusters="SELECT model, clusters, checksum FROM qsn3d_clusters WHERE seq = %s",
        select_labels="SELECT n, label FROM qsn3d_cluster_labels WHERE seq = %s",
        select_for_label="SELECT clusters FROM qsn3d_clusters WHERE seq = %s FOR UPDATE",
        delete_label="DELETE FROM qsn3d_cluster_labels WHERE seq = %s AND n = %s",
        put_label="INSERT INTO qsn3d_cluster_labels VALUES (%s, %s, %s) ON CONFLICT (seq, n) "
                  "DO UPDATE SET label = excluded.label",
        labelled_rows="SELECT seq, model, clusters, checksum FROM qsn3d_clusters WHERE seq IN "
                      "(SELECT seq FROM qsn3d_cluster_labels) ORDER BY seq",
        all_labels="SELECT seq, n, label FROM qsn3d_cluster_labels ORDER BY seq, n")

    @contextmanager
    def _in_transaction(self, write: bool, snapshot: bool = False) -> Iterator[psycopg.Connection[Any]]:
        connection = self._require()
        try:
            with connection.transaction():
                if snapshot:
                    connection.execute("SET TRANSACTION ISOLATION LEVEL REPEATABLE READ")
                yield connection
        except psycopg.OperationalError as error:
            self._lost(error)

    def _inserted_seq(self, cursor: psycopg.Cursor[Any]) -> int:
        return int(cursor.fetchone()[0])

    def _adding(self, connection: psycopg.Connection[Any]) -> int:
        return self._bump(connection)

    def _added(self, version: int, stored: list[StoredScene]) -> None:
        if self._version == version - 1:
            self._read_seq = max([self._read_seq, *(_seq(item.id) or 0 for item in stored)])
        self._caught_up(version)

    def _log_deletion(self, connection: psycopg.Connection[Any], seq: int) -> int:
        version = self._bump(connection)
        connection.execute("INSERT INTO qsn3d_deletions VALUES (%s, %s)", (version, seq))
        return version

    def _deleted(self, version: int) -> None:
        if self._version == version - 1:
            self._read_change = max(self._read_change, version)
        self._caught_up(version)

    def _require(self) -> psycopg.Connection[Any]:
        if self._connection is None:
            self._connection = self._connect()
        return self._connection

    def _lost(self, error: psycopg.OperationalError) -> None:
        """The connection broke during a write (not acknowledged): connect again on the next one."""
        if self._connection is not None:
            self._connection.close()
        self._connection = None
        raise StoreUnavailable(f"lost the connection to {self.location}; the write was not "
                               f"acknowledged: {error}".strip()) from None
