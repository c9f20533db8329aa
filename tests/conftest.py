"""Fixtures shared by several test files (only those that ask for them start anything)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.postgres_support import PostgresServer, start_or_skip


@pytest.fixture(scope="session")
def postgres() -> Iterator[PostgresServer]:
    """A real PostgreSQL server for the whole session (tests/postgres_support.py); each test asks it
    for a database of its own (``postgres.database()``)."""
    server = start_or_skip()
    try:
        yield server
    finally:
        server.stop()
