"""A real PostgreSQL server for the tests, from Debian's ``postgresql`` package (scripts/setup.sh
installs it): a fresh cluster in a temporary directory (``initdb``), started with ``pg_ctl`` on a
Unix socket only (``listen_addresses=''``), run as an unprivileged user when the tests run as root
(PostgreSQL refuses to run as root).  tests/conftest.py holds the session fixture ``postgres``."""

from __future__ import annotations

import glob
import os
import pwd
import shutil
import subprocess
import tempfile
from pathlib import Path

import psycopg
import pytest

SUPERUSER = "qsn3d"          # initdb -U: the role the tests connect as (trust over the socket)
UNPRIVILEGED = ("postgres", "nobody")


def binaries() -> Path | None:
    """The directory of initdb and pg_ctl: Debian's newest /usr/lib/postgresql/N/bin, else PATH's."""
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"), key=lambda p: int(Path(p).parent.parent.name)
                   if Path(p).parent.parent.name.isdigit() else 0)
    if found:
        return Path(found[-1]).parent
    initdb = shutil.which("initdb")
    return Path(initdb).parent if initdb and shutil.which("pg_ctl", path=str(Path(initdb).parent)) else None


def unprivileged_user() -> str | None:
    """Who runs the server: ourselves unless we are root, else the first of UNPRIVILEGED that exists."""
    if os.geteuid() != 0:
        return None
    for name in UNPRIVILEGED:
        try:
            pwd.getpwnam(name)
        except KeyError:
            continue
        return name
    raise RuntimeError(f"running as root and none of the users {', '.join(UNPRIVILEGED)} exists to run PostgreSQL")


class PostgresServer:
    """One throw-away cluster: :meth:`start`, :meth:`database` for a fresh database's URL, :meth:`stop`."""

    def __init__(self, bin_dir: Path) -> None:
        self.bin_dir = bin_dir
        self.user = unprivileged_user()
        # Not under pytest's tmp_path: its parents are root's, mode 0700, which the server's user cannot enter.
        self.directory = Path(tempfile.mkdtemp(prefix="qsn3d-pg-"))
        self.data = self.directory / "cluster"
        self.socket_dir = self.directory
        self.log = self.directory / "server.log"
        self._databases = 0

    def _run(self, *command: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
        prefix = ["runuser", "-u", self.user, "--"] if self.user is not None else []
        result = subprocess.run([*prefix, *command], capture_output=True, text=True, timeout=timeout,
                                cwd=self.directory)
        if result.returncode != 0:
            raise RuntimeError(f"{Path(command[0]).name} failed ({result.returncode}): "
                               f"{(result.stderr or result.stdout).strip()[-2000:]}")
        return result

    def start(self) -> PostgresServer:
        if self.user is not None:
            shutil.chown(self.directory, self.user)
        self._run(str(self.bin_dir / "initdb"), "-D", str(self.data), "-U", SUPERUSER, "--auth=trust",
                  "--encoding=UTF8", "--locale=C", "--no-instructions")
        with open(self.data / "postgresql.conf", "a") as conf:
            conf.write(f"listen_addresses = ''\nunix_socket_directories = '{self.socket_dir}'\n"
                       "max_connections = 60\nshared_buffers = 16MB\nfsync = on\nsynchronous_commit = on\n")
        self.resume()
        return self

    def resume(self) -> None:
        """Start the (stopped) server and wait until it accepts connections."""
        self._run(str(self.bin_dir / "pg_ctl"), "-D", str(self.data), "-l", str(self.log), "-w", "-t", "60", "start")

    def pause(self) -> None:
        """Stop the server cleanly (``pg_ctl stop``, fast mode: clients are disconnected) and keep the
        cluster, for :meth:`resume`."""
        self._run(str(self.bin_dir / "pg_ctl"), "-D", str(self.data), "-m", "fast", "-w", "stop")

    def crash(self) -> None:
        """Stop the server as a crash would (``-m immediate``: no checkpoint; the next start recovers)."""
        self._run(str(self.bin_dir / "pg_ctl"), "-D", str(self.data), "-m", "immediate", "-w", "stop")

    def stop(self) -> None:
        """Stop the server and remove the cluster (``-m immediate``: no shutdown checkpoint to wait
        for, the files are thrown away)."""
        try:
            if (self.data / "postmaster.pid").exists():
                self._run(str(self.bin_dir / "pg_ctl"), "-D", str(self.data), "-m", "immediate", "-w", "stop")
        finally:
            shutil.rmtree(self.directory, ignore_errors=True)

    def url(self, database: str = "postgres") -> str:
        return f"postgresql://{SUPERUSER}@/{database}?host={self.socket_dir}"

    def database(self) -> str:
        """The URL of a new, empty database."""
        self._databases += 1
        name = f"test_{os.getpid()}_{self._databases}"
        with psycopg.connect(self.url(), autocommit=True) as connection:
            connection.execute(f'CREATE DATABASE "{name}"')
        return self.url(name)


def start_or_skip() -> PostgresServer:
    """A running server, or the test is skipped saying why; under CI (``CI=true``) it fails instead,
    because there setup.sh has installed PostgreSQL and a server that cannot start is a broken set-up."""
    strict = os.environ.get("CI", "").lower() == "true"
    bin_dir = binaries()
    if bin_dir is None:
        reason = "PostgreSQL is not installed (no initdb; scripts/setup.sh installs Debian's postgresql as root)"
        pytest.fail(reason) if strict else pytest.skip(reason)
    server = None
    try:
        server = PostgresServer(bin_dir)
        return server.start()
    except (RuntimeError, OSError, subprocess.TimeoutExpired) as error:
        if server is not None:
            server.stop()
        reason = f"PostgreSQL could not be started: {error}"
        pytest.fail(reason) if strict else pytest.skip(reason)
    raise AssertionError("unreachable")
