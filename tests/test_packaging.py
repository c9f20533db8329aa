"""Packaging: the wheel installs one import namespace, ``qsn3d`` (issue 10), with the Prolog files and the page."""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

from tests.support import ROOT


def build_wheel(out: Path) -> Path:
    """The wheel of a copy of the project (setuptools writes build/ and *.egg-info beside the sources)."""
    source = out / "source"
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(".git", ".venv", ".local", "build", "*.egg-info",
                                                                  "__pycache__", "tests", "scenes", "docs"))
    done = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                           "-w", str(out), str(source)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    (wheel,) = out.glob("qsn3d-*.whl")
    return wheel


def test_wheel_installs_only_the_qsn3d_namespace(tmp_path: Path) -> None:
    wheel = zipfile.ZipFile(build_wheel(tmp_path))
    names = wheel.namelist()
    top = {name.split("/", 1)[0] for name in names if not name.split("/", 1)[0].endswith((".dist-info", ".data"))}
    assert top == {"qsn3d"}
    assert {"qsn3d/kb/prolog.py", "qsn3d/perception/pipeline.py", "qsn3d/server/cli.py"} <= set(names)
    # the knowledge base's Prolog and the web page travel with the code
    assert "qsn3d/kb/model.pl" in names and "qsn3d/server/static/index.html" in names
    # a namespace package: nothing at qsn3d/ itself that could shadow another distribution's modules
    assert not [name for name in names if name.count("/") == 1 and name.startswith("qsn3d/")]
    entry_points = next(name for name in names if name.endswith(".dist-info/entry_points.txt"))
    text = wheel.read(entry_points).decode()
    assert "qsn3d = qsn3d.server.cli:main" in text
