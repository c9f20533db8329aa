"""A command line that starts at once (issue 14): each command imports what it uses, and the knowledge base
loads the modules a goal names.

Timings are not asserted here (the machine may be busy); what is checked is what makes them: the modules a
fresh ``qsn3d`` process imports, the command lists of server/cli.py, and that every Prolog module loads what
it calls, so that loading only the modules a goal names answers as loading them all.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "scenes" / "living-room.json"
CLOUD = ROOT / "scenes" / "living-room.pcd"
HEAVY = ("matplotlib", "fastapi", "pydantic", "sklearn", "open3d", "scipy")

# `python -c _PROBE "HEAVY NAMES" ARGS...` runs `qsn3d ARGS...` in a fresh process, then prints which of the
# heavy top-level packages it imported.
_PROBE = """
import contextlib, io, json, sys
from qsn3d.server.cli import main
out = io.StringIO()
with contextlib.redirect_stdout(out):
    status = main(sys.argv[2:])
imported = {name.split(".")[0] for name in sys.modules}
print(json.dumps({"status": status, "out": out.getvalue(), "imported": sorted(imported & set(sys.argv[1].split()))}))
"""


def probe(*args: str) -> dict[str, object]:
    completed = subprocess.run([sys.executable, "-c", _PROBE, " ".join(HEAVY), *args], capture_output=True,
                               text=True, cwd=ROOT, timeout=300, env={**os.environ, "PYTHONWARNINGS": "ignore"})
    assert completed.returncode == 0, completed.stderr
    return json.loads(completed.stdout.splitlines()[-1])


def test_every_command_is_listed_with_its_module() -> None:
    import argparse
    import importlib

    from qsn3d.server.cli import COMMAND_MODULES

    for entry in COMMAND_MODULES:
        assert isinstance(entry, tuple), f"{entry}: list the commands it registers"
        name, commands = entry
        subparsers = argparse.ArgumentParser().add_subparsers()
        importlib.import_module(name).add_parser(subparsers)
        assert sorted(subparsers.choices) == sorted(commands.split()), name


def test_facts_and_narrate_import_no_heavy_library_and_answer_as_with_the_whole_knowledge_base(
        capsys: pytest.CaptureFixture[str]) -> None:
    from qsn3d.kb import prolog
    from qsn3d.server.cli import main

    prolog.load()  # this process: every module of the knowledge base
    for command in (["facts", str(SCENE)], ["narrate", str(SCENE), "--format", "json"]):
        fresh = probe(*command)  # a fresh process: only the modules the command's goals name
        assert fresh["status"] == 0 and fresh["imported"] == [], command
        assert main(command) == 0
        assert fresh["out"] == capsys.readouterr().out, command


def test_describe_imports_no_learning_plotting_or_web_library() -> None:
    described = probe("describe", str(CLOUD), "--format", "json")
    assert described["status"] == 0 and json.loads(str(described["out"]))["narratives"]["A"]
    assert described["imported"] == ["scipy"]  # scipy's k-d tree and hull are used; not scikit-learn, not Open3D


@pytest.mark.parametrize("module", sorted(path.stem for path in (ROOT / "kb").glob("*.pl")))
def test_each_prolog_module_loads_what_it_calls(module: str) -> None:
    """A goal loads only the modules it names: each must use_module what it calls (no predicate left for
    another module, loaded by someone else, to define)."""
    from qsn3d.kb.prolog import swi_home

    swipl = (ROOT / ".local" / "swipl-path").read_text().strip() if (ROOT / ".local" / "swipl-path").is_file() \
        else "swipl"
    env = {**os.environ} | ({"SWI_HOME_DIR": swi_home()} if swi_home() else {})
    completed = subprocess.run([swipl, "-q", "-g", f"ensure_loaded('{ROOT / 'kb' / module}'), check:list_undefined",
                                "-t", "halt"], capture_output=True, text=True, timeout=120, env=env)
    assert completed.returncode == 0 and "undefined" not in completed.stderr.lower(), completed.stderr


def test_loading_named_modules_loads_them_and_what_they_use_only() -> None:
    # A fresh process: prolog.load(names) loads those files (describe's loading thread uses it), not the rest.
    # (The probe's goal names qsn3d_categories, so that it loads nothing more itself.)
    code = ("from qsn3d.kb import prolog; prolog.load(['categories']); "
            "print([m for m in ('qsn3d_categories', 'qsn3d_grammar', 'qsn3d_diff') "
            "if prolog.query_once('qsn3d_categories:true, atom_string(A, M), current_module(A)', M=m)])")
    completed = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert completed.returncode == 0, completed.stderr
    assert completed.stdout.strip() == "['qsn3d_categories']", completed.stdout
    from qsn3d.kb import prolog

    with pytest.raises(ValueError, match="no such knowledge-base module"):
        prolog.load(["categories", "no_such_module"])
