"""Helpers shared by the tests: a real `qsn3d serve` on a free port, and random scenes."""

from __future__ import annotations

import math
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest
from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parent.parent
SHARED_REFERENCE = ROOT.parent / "shared" / "reference"  # reference material from outside the project (its README)


def needs_reference(path: Path) -> pytest.MarkDecorator:
    """Skip a test whose reference data (under ``../shared/reference``) is missing, except under CI.

    CI (``CI=true``) always has the reference copy beside the clone; there a missing copy is a broken
    set-up, so the test runs and fails on the missing file instead of being skipped in silence.
    """
    missing = not path.exists()
    if os.environ.get("CI", "").lower() == "true":
        # no skip: the test reads the file and fails saying which (a mark that never skips; an empty
        # usefixtures() would do the same with a warning per test)
        return pytest.mark.skipif(False, reason=f"CI: the reference data at {path} must be there")
    return pytest.mark.skipif(missing, reason=f"no reference data at {path}")

CATEGORIES = ["armChair", "officeChair", "stool", "rubbishBin", "white-table", "wooden-chair", "white-chair"]


@st.composite
def scenes(draw: st.DrawFn, max_objects: int = 8) -> dict:
    """A random scene of 1 to ``max_objects`` objects in front of the observer."""
    n = draw(st.integers(min_value=1, max_value=max_objects))
    objects = []
    for i in range(n):
        oriented = draw(st.booleans())
        yaw = draw(st.floats(min_value=-math.pi, max_value=math.pi))
        objects.append({
            "id": f"object_{i}",
            "category": draw(st.sampled_from(CATEGORIES)),
            "centre": [draw(st.floats(-3, 3)), draw(st.floats(0, 1)), draw(st.floats(0.5, 6))],
            "size": [draw(st.floats(0.2, 1)), draw(st.floats(0.2, 1.2)), draw(st.floats(0.2, 1))],
            "facing": [math.sin(yaw), 0.0, -math.cos(yaw)] if oriented else None,
        })
    return {"id": "random", "objects": objects}


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


class Server:
    """`qsn3d serve` on a free loopback port over the store in ``data`` (``host``: another loopback
    address, e.g. 127.0.0.2, which `serve` treats as any address but which stays on this machine)."""

    def __init__(self, data: Path, *args: str, host: str = "127.0.0.1", env: dict[str, str] | None = None) -> None:
        assert host.startswith("127."), "servers in tests listen on loopback only"
        self.data = data
        self.host = host
        self.port = free_port()
        self.url = f"http://{host}:{self.port}"
        self.log = data.parent / f"server-{self.port}.log"
        with open(self.log, "w") as log:
            self.process = subprocess.Popen(
                [sys.executable, "-m", "qsn3d.server.cli", "serve", "--host", host, "--port", str(self.port),
                 "--data", str(data), *args],
                cwd=ROOT, stdout=log, stderr=subprocess.STDOUT, env={**os.environ, **(env or {})})
        deadline = time.monotonic() + 60
        while True:
            try:
                if httpx.get(self.url + "/health", timeout=2).status_code == 200:
                    break
            except httpx.HTTPError:
                pass
            if self.process.poll() is not None or time.monotonic() > deadline:
                self.stop()
                raise RuntimeError(f"the server did not start: {self.log.read_text()}")
            time.sleep(0.1)

    def kill(self) -> None:
        self.process.send_signal(signal.SIGKILL)
        self.process.wait(timeout=10)

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.kill()
