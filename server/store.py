"""The scene store: stored scenes, one transaction per acknowledged write, in SQLite (here) or in
PostgreSQL (server/store_postgres.py), chosen by where :meth:`SceneStore.open` is pointed: a
directory holds ``scenes.db``, a ``postgresql://`` URL names a database.

A stored scene is its perceived objects, its parameter overrides, a time stamp and an optional
name and tags, under an id the store gives it (``s1``, ``s2``, ...; never reused).  The store
keeps every scene in memory too — the service reads from memory, the database is the durable copy —
so reads never touch the disk and start-up is one sequential scan.  Every row carries a SHA-256 of
its content: a row that does not match (damage below the database) is left there, skipped, and
reported, never fatal.  :class:`SceneStore` (server/stored_scenes.py) holds what both back ends
share: the copy in memory, reading, rows, checksums and what following other processes does with
the rows it read; this module adds the SQLite back end and the choice of back end (back_end).

Several processes may share one store (``qsn3d serve --workers N``; with PostgreSQL, several
machines): each keeps its own copy in memory and :meth:`SceneStore.refresh` brings it up to date
before a request is answered — a cheap version check when nothing changed, else the rows with a
sequence number above the last one read and the deletions logged since (table ``deletions``), in
one read transaction.  SQLite's version check is a change counter that every write bumps after it
commits (``DIR/scenes.db-changes``, 8 bytes every process maps into memory: reading it is a memory
load, no system call and no query), then ``PRAGMA data_version`` when the counter moved, and at
least once a second whatever it says (a writer that died between its commit and its bump, whose write
was never acknowledged, is followed within a second).

A database that cannot be used (the file gone, replaced, unreadable, a disk error) raises
:class:`StoreUnavailable` and drops the connections; the next :meth:`refresh` opens the file again
(never creating it) and reloads every row, so the copy in memory is the file's again when it comes back.

Durability (SQLite): the database runs in WAL mode with ``synchronous=FULL``, so ``add`` returns
only after the transaction's WAL frames are on disk; a scene the caller has been told about
survives ``kill -9`` and power loss.  A crash in the middle of a write leaves at most a torn tail
in the write-ahead log, which SQLite discards when it next opens the database (its frames carry
checksums); :func:`inspect_wal` reads the log before SQLite does, so that the store can say what
was dropped.

This module knows nothing of Prolog or HTTP.
"""

from __future__ import annotations

import fcntl
import mmap
import os
import sqlite3
import struct
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from qsn3d.server.stored_scenes import (
    ROW_COLUMNS,
    SCHEMA_VERSION,
    OpenReport,
    Row,
    SceneClusters,
    SceneStore,
    Statements,
    StoredScene,
    StoreError,
    StoreUnavailable,
    scene_id,
)

__all__ = ["DATABASE_NAME", "OpenReport", "SQLiteStore", "SceneClusters", "SceneStore", "StoreError",
           "StoreUnavailable", "StoredScene", "WalReport", "add_store_option", "default_data_dir", "inspect_wal",
           "is_postgres_url", "scene_id"]

DATABASE_NAME = "scenes.db"
CHANGES_NAME = "scenes.db-changes"      # the change counter every write bumps after its commit
FULL_CHECK_EVERY = 1.0                  # seconds: the file and data_version looked at, whatever the counter says

_SCHEMA = """
CREATE TABLE IF NOT EXISTS scenes (
    seq      INTEGER PRIMARY KEY AUTOINCREMENT,   -- the id is 's' || seq; AUTOINCREMENT: never reused
    time     REAL NOT NULL,                       -- seconds since the epoch (UTC)
    name     TEXT,
    tags     TEXT NOT NULL,                       -- JSON list of strings
    params   TEXT NOT NULL,                       -- JSON object of parameter overrides
    objects  TEXT NOT NULL,                       -- JSON list of perceived objects
    checksum TEXT NOT NULL                        -- SHA-256 of the four fields above
);
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS deletions (                -- every delete, for the other processes to follow
    change   INTEGER PRIMARY KEY AUTOINCREMENT,
    seq      INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS clusters (                 -- what a scene perceived in a cloud kept of it
    seq      INTEGER PRIMARY KEY,                     -- the scene's; written in the scene's transaction
    model    TEXT,                                    -- the model that perceived it (NULL: the bundled one)
    clusters TEXT NOT NULL,                           -- JSON list of cluster records (server/teaching.py)
    checksum TEXT NOT NULL                            -- SHA-256 of clusters
);
CREATE TABLE IF NOT EXISTS cluster_labels (           -- the user's labels of those clusters
    seq      INTEGER NOT NULL,
    n        INTEGER NOT NULL,
    label    TEXT NOT NULL,
    PRIMARY KEY (seq, n)
);
"""


def default_data_dir() -> Path:
    """$QSN3D_DATA, else $XDG_DATA_HOME/qsn3d, else ~/.local/share/qsn3d."""
    explicit = os.environ.get("QSN3D_DATA")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
    return Path(base) / "qsn3d"


def add_store_option(parser: Any, purpose: str = "") -> None:
    """The commands' option naming the store: ``--store DIR|URL`` (``--data`` is the older spelling)."""
    parser.add_argument("--store", "--data", dest="data", metavar="DIR|URL", default=None,
                        help=f"the scene store{purpose}: a directory (SQLite, DIR/{DATABASE_NAME}) or a "
                             f"postgresql://USER@HOST/DB URL (default {default_data_dir()})")


@dataclass
class WalReport:
    """What :func:`inspect_wal` found in a write-ahead log left by a crash."""

    frames: int = 0              # whole frames with valid checksums
    committed_frames: int = 0    # of which belong to committed transactions
    discarded_bytes: int = 0     # bytes after the last commit: a write that was never acknowledged

    def message(self) -> str | None:
        if not self.discarded_bytes:
            return None
        return (f"the write-ahead log ended in {self.discarded_bytes} bytes that are not a whole committed "
                f"transaction (a write cut off by a crash, never acknowledged); SQLite discarded them and kept "
                f"{self.committed_frames} committed frames")


def _wal_checksum(data: bytes, big_endian: bool, s0: int, s1: int) -> tuple[int, int]:
    words = struct.unpack((">" if big_endian else "<") + f"{len(data) // 4}I", data)
    mask = 0xFFFFFFFF
    for i in range(0, len(words), 2):
        s0 = (s0 + words[i] + s1) & mask
        s1 = (s1 + words[i + 1] + s0) & mask
    return s0, s1


def inspect_wal(path: str | os.PathLike[str]) -> WalReport:
    """Walk a SQLite write-ahead log as SQLite's recovery does (salts, cumulative checksums, commit
    frames) and report how much of it is a torn or uncommitted tail.  Does not change the file."""
    report = WalReport()
    try:
        data = Path(path).read_bytes()
    except OSError:
        return report
    if len(data) < 32:
        report.discarded_bytes = len(data)
        return report
    magic, _version, page_size, _checkpoint, salt1, salt2, c0, c1 = struct.unpack(">8I", data[:32])
    if magic not in (0x377F0682, 0x377F0683) or page_size < 512 or page_size & (page_size - 1):
        report.discarded_bytes = len(data)
        return report
    big_endian = bool(magic & 1)
    s0, s1 = _wal_checksum(data[:24], big_endian, 0, 0)
    if (s0, s1) != (c0, c1):
        report.discarded_bytes = len(data)
        return report
    # Frames of the current generation carry the header's salts; frames with other salts are left
    # over from before the log was last reset and are not a loss.  After the last commit frame,
    # frames with the current salts (whole or not, valid checksum or not) are a cut-off write.
    offset, committed_end, current_end, chain_valid = 32, 32, 32, True
    frame_size = 24 + page_size
    reached_end = True
    while offset + frame_size <= len(data):
        header = data[offset:offset + 24]
        _page, commit_size, fsalt1, fsalt2, f0, f1 = struct.unpack(">6I", header)
        if (fsalt1, fsalt2) != (salt1, salt2):
            reached_end = False
            break
        current_end = offset + frame_size
        if chain_valid:
            s0, s1 = _wal_checksum(header[:8], big_endian, s0, s1)
            s0, s1 = _wal_checksum(data[offset + 24:offset + frame_size], big_endian, s0, s1)
            chain_valid = (s0, s1) == (f0, f1)
            if chain_valid:
                report.frames += 1
                if commit_size:
                    report.committed_frames = report.frames
                    committed_end = current_end
        offset += frame_size
    tail = len(data) - offset if reached_end else 0
    report.discarded_bytes = current_end - committed_end + tail
    return report


def is_postgres_url(location: str | os.PathLike[str]) -> bool:
    """Whether ``location`` names a PostgreSQL database (``postgresql://...``) rather than a directory."""
    return isinstance(location, str) and location.startswith(("postgresql://", "postgres://"))


@contextmanager
def _transaction(connection: sqlite3.Connection, *, immediate: bool = False) -> Iterator[sqlite3.Connection]:
    """One transaction on an autocommit ``connection``: ``BEGIN`` (``BEGIN IMMEDIATE`` to take the write lock at
    once), ``COMMIT`` when the block ends, ``ROLLBACK`` when it raises."""
    connection.execute("BEGIN IMMEDIATE" if immediate else "BEGIN")
    try:
        yield connection
    except BaseException:
        connection.execute("ROLLBACK")
        raise
    connection.execute("COMMIT")


class SQLiteStore(SceneStore):
    """Scenes kept in ``DIR/scenes.db`` (SQLite, WAL, ``synchronous=FULL``)."""

    def __init__(self, data_dir: str | os.PathLike[str]) -> None:
        super().__init__()
        self.data_dir = Path(data_dir)
        self.path = self.data_dir / DATABASE_NAME
        self.location = str(self.path)
        self._connection: sqlite3.Connection | None = None
        self._reader: sqlite3.Connection | None = None
        self._data_version: int | None = None
        self._identity: tuple[int, int] | None = None   # (device, inode) of the file the connections opened
        self._closed = False
        self._lost = False              # a connection failed: refresh opens the file again and reloads
        self._changes: mmap.mmap | None = None
        self._changes_fd: int | None = None
        self._seen_change: int | None = None    # the counter when the copy in memory was last brought up to date
        self._checked_at = -FULL_CHECK_EVERY    # time.monotonic() of the last look at the file and data_version

    # -- opening -----------------------------------------------------------------------------

    def _connect(self) -> sqlite3.Connection:
        connection = sqlite3.connect(self.path, isolation_level=None, check_same_thread=False, timeout=30)
        connection.execute("PRAGMA journal_mode=WAL")
        connection.execute("PRAGMA synchronous=FULL")
        connection.execute("PRAGMA journal_size_limit=0")   # truncate the log when it is reset
        connection.executescript(_SCHEMA)
        connection.execute("INSERT OR IGNORE INTO meta VALUES ('schema_version', ?)", (str(SCHEMA_VERSION),))
        return connection

    def _open(self) -> None:
        self.data_dir.mkdir(parents=True, exist_ok=True)
        wal = inspect_wal(f"{self.path}-wal")
        if wal.message():
            self.report.dropped.append(wal.message())
        try:
            self._connection = self._connect()
            rows = self._connection.execute(f"SELECT {ROW_COLUMNS} FROM scenes ORDER BY seq").fetchall()
        except sqlite3.DatabaseError as error:
            rows = self._salvage(error)
        self._load_rows(rows)
        self._identity = _identity(self.path)
        self._open_changes()
        try:
            self._reader = sqlite3.connect(self.path, isolation_level=None, check_same_thread=False, timeout=30)
            self._read_change = self._reader.execute("SELECT coalesce(max(change), 0) FROM deletions").fetchone()[0]
            self._data_version = self._reader.execute("PRAGMA data_version").fetchone()[0]
        except sqlite3.DatabaseError as error:   # the next refresh tries again
            self.report.dropped.append(f"the store cannot follow other processes' writes yet: {error}")
            self._reader = None
            self._lost = True

    def _open_changes(self) -> None:
        """Map the change counter (created when missing); without it (a read-only directory) every refresh
        asks SQLite."""
        try:
            fd = os.open(self.data_dir / CHANGES_NAME, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError:
            return
        try:
            if os.fstat(fd).st_size < 8:
                os.ftruncate(fd, 8)         # to the same size is no change: a second process's is harmless
            self._changes = mmap.mmap(fd, 8)
            self._changes_fd = fd
        except OSError:
            os.close(fd)

    def _change_count(self) -> int | None:
        return None if self._changes is None else struct.unpack_from("<Q", self._changes)[0]

    def _bump(self) -> None:
        """Tell the other processes that a write committed (after the commit, before it is acknowledged)."""
        if self._changes_fd is None or self._changes is None:
            return
        fcntl.lockf(self._changes_fd, fcntl.LOCK_EX)
        try:
            struct.pack_into("<Q", self._changes, 0, (struct.unpack_from("<Q", self._changes)[0] + 1) % 2**64)
        finally:
            fcntl.lockf(self._changes_fd, fcntl.LOCK_UN)

    def _salvage(self, error: sqlite3.DatabaseError) -> list[Row]:
        """The database file itself is damaged: keep it aside, read what rows can still be read
        one by one, and start a fresh database holding them."""
        if self._connection is not None:
            self._connection.close()
            self._connection = None
        aside = self.path.with_name(f"{DATABASE_NAME}.damaged-{int(time.time())}")
        for suffix in ("", "-wal", "-shm"):
            source = Path(f"{self.path}{suffix}")
            if source.exists():
                source.rename(f"{aside}{suffix}")
        self.report.dropped.append(f"{self.path.name} could not be read ({error}); kept it as {aside.name} "
                                   "and salvaged the rows still readable")
        rows: list[Row] = []
        try:
            old = sqlite3.connect(f"file:{aside}?mode=ro", uri=True)
            last = old.execute("SELECT max(seq) FROM scenes").fetchone()[0] or 0
            for seq in range(1, last + 1):
                try:
                    row = old.execute(f"SELECT {ROW_COLUMNS} FROM scenes WHERE seq = ?", (seq,)).fetchone()
                except sqlite3.DatabaseError:
                    self.report.dropped.append(f"{scene_id(seq)}: unreadable row")
                    continue
                if row is not None:
                    rows.append(row)
            old.close()
        except sqlite3.DatabaseError as second:
            self.report.dropped.append(f"nothing could be salvaged: {second}")
        self._connection = self._connect()
        with self._lock:
            with _transaction(self._connection, immediate=True) as connection:
                connection.executemany("INSERT INTO scenes VALUES (?, ?, ?, ?, ?, ?, ?)", rows)
        return rows

    def close(self) -> None:
        with self._follow_lock, self._lock:
            self._closed = True
            self._drop_connections()
            if self._changes is not None:
                self._changes.close()
            if self._changes_fd is not None:
                os.close(self._changes_fd)
            self._changes = self._changes_fd = None

    def _drop_connections(self) -> None:
        for connection in (self._connection, self._reader):
            if connection is not None:
                try:
                    connection.close()
                except sqlite3.Error:
                    pass
        self._connection = self._reader = None

    def _unavailable(self, error: BaseException) -> StoreUnavailable:
        """What a failed use of the database raises; the next refresh opens the file again."""
        self._lost = True
        if isinstance(error, StoreUnavailable):
            return error
        return StoreUnavailable(f"the store {self.location} cannot be used: {error}")

    def _check_file(self) -> None:
        """The file the connections opened is still the one at the path (not moved away, deleted or replaced)."""
        try:
            identity = _identity(self.path)
        except FileNotFoundError:
            raise self._unavailable(StoreUnavailable(f"the database file {self.path} is gone")) from None
        except OSError as error:
            raise self._unavailable(StoreUnavailable(f"the database file {self.path} cannot be read: "
                                                     f"{error.strerror}")) from None
        if identity != self._identity:
            raise self._unavailable(StoreUnavailable(f"the database file {self.path} was replaced; opening it again"))

    def _reopen(self) -> list[str]:
        """Open the file at the path again (never creating it) and reload every row: the copy in memory becomes
        the file's; the ids whose scene went or changed.  Called holding both locks."""
        self._drop_connections()
        if not self.path.exists():
            raise StoreUnavailable(f"the database file {self.path} is gone")
        try:
            identity = _identity(self.path)
            uri = f"file:{self.path}?mode=rw"
            writer = sqlite3.connect(uri, uri=True, isolation_level=None, check_same_thread=False, timeout=30)
            self._connection = writer
            writer.execute("PRAGMA journal_mode=WAL")
            writer.execute("PRAGMA synchronous=FULL")
            writer.execute("PRAGMA journal_size_limit=0")
            writer.executescript(_SCHEMA)
            reader = sqlite3.connect(uri, uri=True, isolation_level=None, check_same_thread=False, timeout=30)
            self._reader = reader
            version = reader.execute("PRAGMA data_version").fetchone()[0]
            with _transaction(reader):
                rows = reader.execute(f"SELECT {ROW_COLUMNS} FROM scenes ORDER BY seq").fetchall()
                change = reader.execute("SELECT coalesce(max(change), 0) FROM deletions").fetchone()[0]
        except sqlite3.DatabaseError as error:
            self._drop_connections()
            raise StoreUnavailable(f"the store {self.location} cannot be opened: {error}") from None
        self._identity = identity
        self._data_version = version
        self._read_change = change
        self._lost = False
        return self._replace_all(rows)

    # -- following other processes -----------------------------------------------------------

    def refresh(self) -> list[str]:
        with self._follow_lock:
            if self._closed:
                return []
            # The counter first: a write that bumped it before this load has committed, so the look at
            # data_version below sees it.
            change = self._change_count()
            now = time.monotonic()
            due = now - self._checked_at >= FULL_CHECK_EVERY
            if change is not None and change == self._seen_change and not due and not self._lost:
                return []
            try:
                if self._lost or self._reader is None:
                    with self._lock:
                        deleted = self._reopen()
                else:
                    if due:
                        self._check_file()
                    deleted = self._follow_rows(self._reader)
            except sqlite3.DatabaseError as error:
                if isinstance(error, sqlite3.IntegrityError | sqlite3.ProgrammingError):
                    raise
                raise self._unavailable(error) from None
            self._seen_change = change
            if due:
                self._checked_at = now
            return deleted

    def _follow_rows(self, reader: sqlite3.Connection) -> list[str]:
        version = reader.execute("PRAGMA data_version").fetchone()[0]
        if version == self._data_version:
            return []
        with self._lock:        # no write of this process in between: one consistent snapshot
            with _transaction(reader):
                rows = reader.execute(f"SELECT {ROW_COLUMNS} FROM scenes WHERE seq > ? ORDER BY seq",
                                      (self._read_seq,)).fetchall()
                deletions = reader.execute("SELECT change, seq FROM deletions WHERE change > ? ORDER BY change",
                                           (self._read_change,)).fetchall()
            # The version seen before the snapshot: a commit after it shows as a change next time.
            self._data_version = version
            return self._follow(rows, deletions)

    # -- writing and reading (the bodies are SceneStore's: server/stored_scenes.py) ----------------------

    statements = Statements(
        insert_scene="INSERT INTO scenes (time, name, tags, params, objects, checksum) VALUES (?, ?, ?, ?, ?, ?)",
        insert_clusters="INSERT INTO clusters VALUES (?, ?, ?, ?)",
        delete_scene="DELETE FROM scenes WHERE seq = ?",
        delete_clusters="DELETE FROM clusters WHERE seq = ?",
        delete_labels="DELETE FROM cluster_labels WHERE seq = ?",
        select_clusters="SELECT model, clusters, checksum FROM clusters WHERE seq = ?",
        select_labels="SELECT n, label FROM cluster_labels WHERE seq = ?",
        select_for_label="SELECT clusters FROM clusters WHERE seq = ?",     # BEGIN IMMEDIATE holds the lock
        delete_label="DELETE FROM cluster_labels WHERE seq = ? AND n = ?",
        put_label="INSERT OR REPLACE INTO cluster_labels VALUES (?, ?, ?)",
        labelled_rows="SELECT c.seq, c.model, c.clusters, c.checksum FROM clusters c WHERE c.seq IN "
                      "(SELECT seq FROM cluster_labels) ORDER BY c.seq",
        all_labels="SELECT seq, n, label FROM cluster_labels ORDER BY seq, n")

    @contextmanager
    def _in_transaction(self, write: bool, snapshot: bool = False) -> Iterator[sqlite3.Connection]:
        # A SQLite read transaction is one snapshot already.
        with self._database() as connection, _transaction(connection, immediate=write):
            yield connection

    def _inserted_seq(self, cursor: sqlite3.Cursor) -> int:
        return int(cursor.lastrowid or 0)

    def _log_deletion(self, connection: sqlite3.Connection, seq: int) -> None:
        connection.execute("INSERT INTO deletions (seq) VALUES (?)", (seq,))

    def _added(self, token: Any, stored: list[StoredScene]) -> None:
        self._bump()

    def _deleted(self, token: Any) -> None:
        self._bump()

    def _require(self) -> sqlite3.Connection:
        if self._closed:
            raise StoreError("the store is closed")
        self._check_file()
        if self._connection is None or self._lost:
            raise StoreUnavailable(f"the store {self.location} is being opened again; try again")
        return self._connection

    @contextmanager
    def _database(self) -> Iterator[sqlite3.Connection]:
        """The writing connection; the database's own failures (I/O, a full disk, a damaged or vanished
        file, a lock held too long) raised as :class:`StoreUnavailable`."""
        connection = self._require()
        try:
            yield connection
        except sqlite3.DatabaseError as error:
            if isinstance(error, sqlite3.IntegrityError | sqlite3.ProgrammingError):
                raise
            raise self._unavailable(error) from None


def _identity(path: Path) -> tuple[int, int]:
    status = os.stat(path)
    return status.st_dev, status.st_ino


def back_end(location: str | os.PathLike[str]) -> type[SceneStore]:
    """The class of the store at ``location``: PostgreSQL for a ``postgresql://`` URL (imported
    only then: psycopg), else SQLite."""
    if is_postgres_url(location):
        from qsn3d.server.store_postgres import PostgresStore

        return PostgresStore
    return SQLiteStore


SceneStore.choose_back_end = staticmethod(back_end)
